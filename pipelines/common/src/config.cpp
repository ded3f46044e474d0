#include "spm/pipeline/config.h"

#include "spm/pipeline/toml_fields.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

// An override must be UTF-8 (TOML files are checked by toml++; a --set from a shell is not): the
// resolved config is written into results.json, whose serializer would fail on it. nlohmann's
// strict serializer is the check.
void RequireUtf8(const std::string& text) {
  try {
    (void)nlohmann::json(text).dump();
  } catch (const nlohmann::json::type_error&) {
    throw InputError("override is not valid UTF-8", "--set", nlohmann::json(text).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace));
  }
}

void ApplyOverride(toml::table& root, const std::string& text, std::set<std::string>& overridden) {
  RequireUtf8(text);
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
                       TomlNodeText(*next));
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
  return TomlToJson(*node);
}

bool Config::HasSection(const std::string& section) const {
  const toml::node* node = impl_->Find(section);
  return node && node->is_table();
}

bool Config::HasKey(const std::string& dotted_key) const { return impl_->Find(dotted_key) != nullptr; }

namespace {

}  // namespace

void Config::BindFields(const std::string& section, std::vector<FieldRef>& fields) {
  const toml::node* table_node = section.empty() ? &impl_->root : impl_->Find(section);
  if (table_node && !table_node->is_table()) {
    throw InputError("expected a table", Where(section), TomlNodeText(*table_node));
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
    if (f.kind == FieldKind::kOptions) {  // the sub-table [section.name], its keys consumed one by one
      BindFields(key, f.children);
      (*target)[f.name] = FieldToJson(f);
      continue;
    }
    if (table) {
      if (const toml::node* node = table->get(f.name)) {
        ReadTomlField(*node, f, Where(key));
        impl_->consumed.insert(key);
      }
    }
    (*target)[f.name] = FieldToJson(f);
  }
  impl_->consumed.insert(section);
}

void Config::ValidateNested(const std::string& section, const std::vector<FieldRef>& fields) const {
  for (const auto& f : fields) {
    if (f.kind != FieldKind::kOptions) continue;
    const std::string key = Join(section, f.name);
    ValidateNested(key, f.children);
    if (!f.validate) continue;
    try {
      f.validate(f.ptr);
    } catch (const InputError& e) {
      throw RenameWhere(key, e);
    }
  }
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
            throw InputError("unknown key", Where(key), TomlNodeText(v));
          }
        }
      };
  walk(impl_->root, "");
}

}  // namespace spm::pipeline
