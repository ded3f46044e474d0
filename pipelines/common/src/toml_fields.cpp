#include "spm/pipeline/toml_fields.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "spm/sim/errors.h"

namespace spm::pipeline {

nlohmann::ordered_json TomlToJson(const toml::node& node) {
  if (auto* t = node.as_table()) {
    nlohmann::ordered_json out = nlohmann::ordered_json::object();
    for (auto&& [k, v] : *t) out[std::string(k.str())] = TomlToJson(v);
    return out;
  }
  if (auto* a = node.as_array()) {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (auto&& v : *a) out.push_back(TomlToJson(v));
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

std::string TomlNodeText(const toml::node& node) {
  if (auto v = node.value_exact<std::string>()) return *v;
  std::ostringstream os;
  node.visit([&](auto&& n) { os << n; });
  std::string s = os.str();
  for (auto& c : s) {
    if (c == '\n') c = ' ';  // error messages are one line
  }
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}


namespace {

double AsDouble(const toml::node& node, const std::string& where, const char* expected) {
  if (auto v = node.value_exact<double>()) return *v;
  if (auto v = node.value_exact<int64_t>()) return static_cast<double>(*v);
  throw InputError(fmt::format("wrong type, expected {}", expected), where, TomlNodeText(node));
}

int AsInt(const toml::node& node, const std::string& where) {
  if (auto v = node.value_exact<int64_t>()) {
    if (*v < std::numeric_limits<int>::min() || *v > std::numeric_limits<int>::max()) {
      throw InputError("integer out of range", where, TomlNodeText(node));
    }
    return static_cast<int>(*v);
  }
  if (auto v = node.value_exact<double>(); v && std::floor(*v) == *v && std::abs(*v) < 2e9) {
    return static_cast<int>(*v);
  }
  throw InputError("wrong type, expected an integer", where, TomlNodeText(node));
}

const toml::array& AsArray(const toml::node& node, const std::string& where, const char* expected) {
  if (auto* a = node.as_array()) return *a;
  throw InputError(fmt::format("wrong type, expected {}", expected), where, TomlNodeText(node));
}

// The array kinds of ReadTomlField: double, int, string, [re, im] lists and the number pair.
void ReadTomlArrayField(const toml::node& node, const FieldRef& f, const std::string& where) {
  switch (f.kind) {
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
        if (!v) throw InputError("wrong type, expected an array of strings", where, TomlNodeText(e));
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
          throw InputError("wrong type, expected an array of [re, im] pairs", where, TomlNodeText(e));
        }
        out.emplace_back(AsDouble(*pair.get(0), where, "a number"),
                         AsDouble(*pair.get(1), where, "a number"));
      }
      break;
    }
    case FieldKind::kDoublePair: {
      const auto& a = AsArray(node, where, "a two-element array of numbers");
      if (a.size() != 2) {
        throw InputError("wrong type, expected a two-element array of numbers", where, TomlNodeText(node));
      }
      auto& out = *static_cast<std::array<double, 2>*>(f.ptr);
      out = {AsDouble(*a.get(0), where, "a number"), AsDouble(*a.get(1), where, "a number")};
      break;
    }
    default:
      break;
  }
}

// NaN is never valid configuration (TOML allows the nan literal); +-inf is kept where an option
// means it (e.g. snr_db = inf: noise-free) and rejected by the options' Validate().
void RejectNan(const toml::node& node, const FieldRef& f, const std::string& where) {
  auto check = [&](double x) {
    if (std::isnan(x)) throw InputError("NaN is not a valid value", where, TomlNodeText(node));
  };
  if (f.kind == FieldKind::kDouble) check(*static_cast<double*>(f.ptr));
  if (f.kind == FieldKind::kDoubleList) for (double x : *static_cast<std::vector<double>*>(f.ptr)) check(x);
  if (f.kind == FieldKind::kDoublePair) for (double x : *static_cast<std::array<double, 2>*>(f.ptr)) check(x);
  if (f.kind == FieldKind::kComplexList) {
    for (auto z : *static_cast<std::vector<std::complex<double>>*>(f.ptr)) { check(z.real()); check(z.imag()); }
  }
}

}  // namespace

void ReadTomlField(const toml::node& node, const FieldRef& f, const std::string& where) {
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
        throw InputError("wrong type, expected true or false", where, TomlNodeText(node));
      }
      break;
    case FieldKind::kString:
      if (auto v = node.value_exact<std::string>()) {
        *static_cast<std::string*>(f.ptr) = *v;
      } else {
        throw InputError("wrong type, expected a string", where, TomlNodeText(node));
      }
      break;
    case FieldKind::kDoubleList:
    case FieldKind::kIntList:
    case FieldKind::kStringList:
    case FieldKind::kComplexList:
    case FieldKind::kDoublePair:
      ReadTomlArrayField(node, f, where);
      break;
    case FieldKind::kEnum: {
      const auto v = node.value_exact<std::string>();
      if (!v) {
        throw InputError("wrong type, expected a string (" + f.enum_access->valid_names() + ")", where,
                         TomlNodeText(node));
      }
      if (!f.enum_access->set(f.ptr, *v)) {
        throw InputError("unknown value, expected " + f.enum_access->valid_names(), where, *v);
      }
      break;
    }
    case FieldKind::kOptions: {
      const auto* table = node.as_table();
      if (!table) throw InputError("wrong type, expected a table", where, TomlNodeText(node));
      for (auto&& [k, v] : *table) {
        const std::string key(k.str());
        auto it = std::find_if(f.children.begin(), f.children.end(), [&](const FieldRef& c) { return c.name == key; });
        if (it == f.children.end()) throw InputError("unknown key", where + "." + key, TomlNodeText(v));
        ReadTomlField(v, *it, where + "." + key);
      }
      break;
    }
  }
  RejectNan(node, f, where);
}


}  // namespace spm::pipeline
