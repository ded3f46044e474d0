#pragma once
// Type-erased view of an options struct's field list, so that one `VisitFields` list drives both
// loading from TOML (config.cpp) and writing into results (OptionsToJson), with no second copy.
//
// An options struct lists each field once:
//   template <class V> void VisitFields(V&& v) {
//     v("scan_rate_hz", scan_rate_hz, "Hz", "scan rate s_r = 1/T_s, > 0");
//   }
#include <array>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <vector>

namespace spm::pipeline {

enum class FieldKind {
  kDouble, kInt, kBool, kString, kDoubleList, kIntList, kStringList, kComplexList, kDoublePair
};

/// One field of an options struct: its key, kind, address, unit and comment.
struct FieldRef {
  std::string name;
  FieldKind kind;
  void* ptr;
  std::string unit;
  std::string comment;
};

template <class T>
constexpr FieldKind KindOf() {
  if constexpr (std::is_same_v<T, double>) return FieldKind::kDouble;
  else if constexpr (std::is_same_v<T, int>) return FieldKind::kInt;
  else if constexpr (std::is_same_v<T, bool>) return FieldKind::kBool;
  else if constexpr (std::is_same_v<T, std::string>) return FieldKind::kString;
  else if constexpr (std::is_same_v<T, std::vector<double>>) return FieldKind::kDoubleList;
  else if constexpr (std::is_same_v<T, std::vector<int>>) return FieldKind::kIntList;
  else if constexpr (std::is_same_v<T, std::vector<std::string>>) return FieldKind::kStringList;
  else if constexpr (std::is_same_v<T, std::vector<std::complex<double>>>) return FieldKind::kComplexList;
  else if constexpr (std::is_same_v<T, std::array<double, 2>>) return FieldKind::kDoublePair;
  else static_assert(sizeof(T) == 0, "unsupported options field type");
}

/// Visitor that records the field list of an options struct.
struct FieldCollector {
  std::vector<FieldRef> fields;
  template <class T>
  void operator()(const char* name, T& field, const char* unit = "", const char* comment = "") {
    fields.push_back(FieldRef{name, KindOf<T>(), static_cast<void*>(&field), unit, comment});
  }
};

template <class Options>
std::vector<FieldRef> CollectFields(Options& options) {
  FieldCollector collector;
  options.VisitFields(collector);
  return collector.fields;
}

/// JSON value of one field (complex numbers as [re, im]).
nlohmann::ordered_json FieldToJson(const FieldRef& field);

/// The options struct as a JSON object keyed by its field names (the results' "config" part).
template <class Options>
nlohmann::ordered_json OptionsToJson(Options options) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const auto& f : CollectFields(options)) out[f.name] = FieldToJson(f);
  return out;
}

/// TOML text of one field's value (the JSON of FieldToJson, which TOML reads alike: numbers in
/// the shortest form that reads back to the same double, "nan" and "inf" as TOML spells them).
std::string FieldToTomlValue(const FieldRef& field);

/// The options struct as a TOML table `[section]`, one `key = value` line per field in VisitFields
/// order: what a stage writes for a user to paste into a study TOML (it reads back to the same
/// values).
template <class Options>
std::string OptionsToToml(const std::string& section, Options options) {
  std::string out = "[" + section + "]\n";
  for (const auto& f : CollectFields(options)) out += f.name + " = " + FieldToTomlValue(f) + "\n";
  return out;
}

}  // namespace spm::pipeline
