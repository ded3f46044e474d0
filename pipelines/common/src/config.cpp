#include "spm/pipeline/config.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>
#include <toml++/toml.h>

namespace spm::pipeline {

namespace {

std::vector<std::string> SplitDotted(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream is(key);
  while (std::getline(is, part, '.')) parts.push_back(part);
  return parts;
}

std::string Join(const std::string& section, const std::string& key) {
  return section.empty() ? key : section + "." + key;
}

// TOML node -> JSON (for free-form sections and error values).
nlohmann::ordered_json NodeToJson(const toml::node& node) {
  if (auto* t = node.as_table()) {
    nlohmann::ordered_json out = nlohmann::ordered_json::object();
    for (auto&& [k, v] : *t) out[std::string(k.str())] = NodeToJson(v);
    return out;
  }
  if (auto* a = node.as_array()) {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (auto&& v : *a) out.push_back(NodeToJson(v));
    return out;
  }
  if (auto v = node.value_exact<int64_t>()) return *v;
  if (auto v = node.value_exact<double>()) return *v;
  if (auto v = node.value_exact<bool>()) return *v;
  if (auto v = node.value_exact<std::string>()) return *v;
  std::ostringstream os;
  node.visit([&](auto&& n) { os << n; });
  return os.str();
}

std::string NodeText(const toml::node& node) {
  std::ostringstream os;
  if (auto v = node.value_exact<std::string>()) return *v;
  node.visit([&](auto&& n) { os << n; });
  return os.str();
}

}  // namespace

struct Config::Impl {
  toml::table root;
  std::string file;                       // "" for Empty()
  std::set<std::string> overridden;       // dotted keys set with --set
  std::set<std::string> consumed;         // dotted keys bound
  std::set<std::string> freeform;         // dotted sections kept as is

  const toml::node* Find(const std::string& dotted) const {
    const toml::node* node = &root;
    for (const auto& part : SplitDotted(dotted)) {
      auto* t = node->as_table();
      if (!t) return nullptr;
      node = t->get(part);
      if (!node) return nullptr;
    }
    return node;
  }
};

Config::Config() : impl_(std::make_unique<Impl>()) {}
Config::Config(Config&&) noexcept = default;
Config& Config::operator=(Config&&) noexcept = default;
Config::~Config() = default;

namespace {

void ApplyOverride(toml::table& root, const std::string& text, std::set<std::string>& overridden) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InputError("malformed override, expected KEY=VALUE", "--set", text);
  }
  const std::string key = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  const auto parts = SplitDotted(key);
  for (const auto& p : parts) {
    if (p.empty()) throw InputError("malformed override key", "--set", key);
  }
  // VALUE as a TOML value (number, bool, array, quoted string); anything else is a bare string.
  toml::table parsed;
  bool as_toml = true;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    as_toml = false;
  }
  toml::table* table = &root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* next = table->get(parts[i]);
    if (!next) {
      table->insert_or_assign(parts[i], toml::table{});
      next = table->get(parts[i]);
    }
    table = next->as_table();
    if (!table) {
      throw InputError("override descends into a value that is not a table", "--set " + key,
                       NodeText(*next));
    }
  }
  if (as_toml) {
    table->insert_or_assign(parts.back(), *parsed.get("v"));
  } else {
    table->insert_or_assign(parts.back(), value);
  }
  overridden.insert(key);
}

}  // namespace

Config Config::Load(const std::string& path, const std::vector<std::string>& overrides) {
  Config config;
  config.impl_->file = path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError("cannot read config file", path, "no such file");
  }
  try {
    config.impl_->root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("malformed TOML ({})", e.description()),
                     fmt::format("{} line {}", path, e.source().begin.line),
                     fmt::format("column {}", e.source().begin.column));
  }
  config.dir_ = std::filesystem::absolute(std::filesystem::path(path)).parent_path();
  for (const auto& o : overrides) ApplyOverride(config.impl_->root, o, config.impl_->overridden);
  return config;
}

Config Config::Empty(const std::vector<std::string>& overrides) {
  Config config;
  config.dir_ = std::filesystem::current_path();
  for (const auto& o : overrides) ApplyOverride(config.impl_->root, o, config.impl_->overridden);
  return config;
}

std::string Config::Where(const std::string& key) const {
  if (impl_->overridden.count(key)) return "--set " + key;
  const toml::node* node = impl_->Find(key);
  if (node && node->source().begin.line > 0 && !impl_->file.empty()) {
    return fmt::format("{} line {}, {}", impl_->file, node->source().begin.line, key);
  }
  return impl_->file.empty() ? key : fmt::format("{}, {}", impl_->file, key);
}

std::filesystem::path Config::ResolvePath(const std::string& value) const {
  std::filesystem::path p(value);
  if (p.is_absolute()) return p;
  return dir_ / p;
}

void Config::AllowFreeform(const std::string& section) {
  impl_->freeform.insert(section);
  resolved_[section] = Freeform(section);
}

nlohmann::ordered_json Config::Freeform(const std::string& section) const {
  const toml::node* node = impl_->Find(section);
  if (!node) return nlohmann::ordered_json::object();
  return NodeToJson(*node);
}

bool Config::HasSection(const std::string& section) const {
  const toml::node* node = impl_->Find(section);
  return node && node->is_table();
}

namespace {

double AsDouble(const toml::node& node, const std::string& where, const char* expected) {
  if (auto v = node.value_exact<double>()) return *v;
  if (auto v = node.value_exact<int64_t>()) return static_cast<double>(*v);
  throw InputError(fmt::format("wrong type, expected {}", expected), where, NodeText(node));
}

int AsInt(const toml::node& node, const std::string& where) {
  if (auto v = node.value_exact<int64_t>()) {
    if (*v < std::numeric_limits<int>::min() || *v > std::numeric_limits<int>::max()) {
      throw InputError("integer out of range", where, NodeText(node));
    }
    return static_cast<int>(*v);
  }
  if (auto v = node.value_exact<double>(); v && std::floor(*v) == *v && std::abs(*v) < 2e9) {
    return static_cast<int>(*v);
  }
  throw InputError("wrong type, expected an integer", where, NodeText(node));
}

const toml::array& AsArray(const toml::node& node, const std::string& where, const char* expected) {
  if (auto* a = node.as_array()) return *a;
  throw InputError(fmt::format("wrong type, expected {}", expected), where, NodeText(node));
}

void ReadField(const toml::node& node, const FieldRef& f, const std::string& where) {
  switch (f.kind) {
    case FieldKind::kDouble:
      *static_cast<double*>(f.ptr) = AsDouble(node, where, "a number");
      break;
    case FieldKind::kInt:
      *static_cast<int*>(f.ptr) = AsInt(node, where);
      break;
    case FieldKind::kBool:
      if (auto v = node.value_exact<bool>()) {
        *static_cast<bool*>(f.ptr) = *v;
      } else {
        throw InputError("wrong type, expected true or false", where, NodeText(node));
      }
      break;
    case FieldKind::kString:
      if (auto v = node.value_exact<std::string>()) {
        *static_cast<std::string*>(f.ptr) = *v;
      } else {
        throw InputError("wrong type, expected a string", where, NodeText(node));
      }
      break;
    case FieldKind::kDoubleList: {
      auto& out = *static_cast<std::vector<double>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of numbers")) {
        out.push_back(AsDouble(e, where, "an array of numbers"));
      }
      break;
    }
    case FieldKind::kIntList: {
      auto& out = *static_cast<std::vector<int>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of integers")) out.push_back(AsInt(e, where));
      break;
    }
    case FieldKind::kStringList: {
      auto& out = *static_cast<std::vector<std::string>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of strings")) {
        auto v = e.value_exact<std::string>();
        if (!v) throw InputError("wrong type, expected an array of strings", where, NodeText(e));
        out.push_back(*v);
      }
      break;
    }
    case FieldKind::kComplexList: {
      auto& out = *static_cast<std::vector<std::complex<double>>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of [re, im] pairs")) {
        const auto& pair = AsArray(e, where, "an array of [re, im] pairs");
        if (pair.size() != 2) {
          throw InputError("wrong type, expected an array of [re, im] pairs", where, NodeText(e));
        }
        out.emplace_back(AsDouble(*pair.get(0), where, "a number"),
                         AsDouble(*pair.get(1), where, "a number"));
      }
      break;
    }
    case FieldKind::kDoublePair: {
      const auto& a = AsArray(node, where, "a two-element array of numbers");
      if (a.size() != 2) {
        throw InputError("wrong type, expected a two-element array of numbers", where, NodeText(node));
      }
      auto& out = *static_cast<std::array<double, 2>*>(f.ptr);
      out = {AsDouble(*a.get(0), where, "a number"), AsDouble(*a.get(1), where, "a number")};
      break;
    }
  }
  // NaN is never valid configuration (TOML allows the nan literal); +-inf is kept where an
  // option means it (e.g. snr_db = inf: noise-free) and rejected by the options' Validate().
  auto check = [&](double x) {
    if (std::isnan(x)) throw InputError("NaN is not a valid value", where, NodeText(node));
  };
  if (f.kind == FieldKind::kDouble) check(*static_cast<double*>(f.ptr));
  if (f.kind == FieldKind::kDoubleList) for (double x : *static_cast<std::vector<double>*>(f.ptr)) check(x);
  if (f.kind == FieldKind::kDoublePair) for (double x : *static_cast<std::array<double, 2>*>(f.ptr)) check(x);
  if (f.kind == FieldKind::kComplexList) {
    for (auto z : *static_cast<std::vector<std::complex<double>>*>(f.ptr)) { check(z.real()); check(z.imag()); }
  }
}

}  // namespace

void Config::BindFields(const std::string& section, std::vector<FieldRef>& fields) {
  const toml::node* table_node = section.empty() ? &impl_->root : impl_->Find(section);
  if (table_node && !table_node->is_table()) {
    throw InputError("expected a table", Where(section), NodeText(*table_node));
  }
  const toml::table* table = table_node ? table_node->as_table() : nullptr;
  nlohmann::ordered_json* target = &resolved_;
  if (!section.empty()) {
    for (const auto& part : SplitDotted(section)) {
      if (!target->contains(part)) (*target)[part] = nlohmann::ordered_json::object();
      target = &(*target)[part];
    }
  }
  for (auto& f : fields) {
    const std::string key = Join(section, f.name);
    if (table) {
      if (const toml::node* node = table->get(f.name)) {
        ReadField(*node, f, Where(key));
        impl_->consumed.insert(key);
      }
    }
    (*target)[f.name] = FieldToJson(f);
  }
  impl_->consumed.insert(section);
}

InputError Config::RenameWhere(const std::string& section, const InputError& e) const {
  const auto pos = e.Where().rfind("::");
  if (pos == std::string::npos) return e;
  const std::string field = e.Where().substr(pos + 2);
  return e.WithWhere(Where(Join(section, field)));
}

void Config::CheckAllConsumed() const {
  // Depth-first over the tree; a table is fine when it is free-form or when every key in it is.
  std::function<void(const toml::table&, const std::string&)> walk =
      [&](const toml::table& t, const std::string& prefix) {
        for (auto&& [k, v] : t) {
          const std::string key = Join(prefix, std::string(k.str()));
          if (impl_->freeform.count(key)) continue;
          if (auto* sub = v.as_table()) {
            if (sub->empty() && !impl_->consumed.count(key)) {
              throw InputError("unknown section", Where(key), "{}");
            }
            walk(*sub, key);
            continue;
          }
          if (!impl_->consumed.count(key)) {
            throw InputError("unknown key", Where(key), NodeText(v));
          }
        }
      };
  walk(impl_->root, "");
}

}  // namespace spm::pipeline
