#pragma once
// Type-erased view of an options struct's field list, so that one `VisitFields` list drives both
// loading from TOML (config.cpp) and writing into results (OptionsToJson), with no second copy.
//
// An options struct lists each field once:
//   template <class V> void VisitFields(V&& v) {
//     v("scan_rate_hz", scan_rate_hz, "Hz", "scan rate s_r = 1/T_s, > 0");
//   }
// Besides numbers, strings and lists, a field may be an enum with a name table (spm/sim/enum_names.h:
// bound from its TOML string, written as that string) or an options struct with its own VisitFields
// (bound from the sub-table `outer.inner`, written as a sub-table, validated before the outer one).
#include <array>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "spm/sim/enum_names.h"

namespace spm::pipeline {

enum class FieldKind {
  kDouble, kInt, kBool, kString, kDoubleList, kIntList, kStringList, kComplexList, kDoublePair,
  kEnum,     ///< an enum with a name table, spelled as a string
  kOptions,  ///< a nested options struct (its fields in FieldRef::children)
};

/// Type-erased access to an enum field through its name table.
struct EnumAccess {
  std::string_view (*get)(const void* field);             ///< the field's spelling
  bool (*set)(void* field, std::string_view name);        ///< false: no such name
  std::string (*valid_names)();                           ///< "a, b or c" for messages
  std::vector<std::string_view> (*names)();               ///< the table's names in order
};

template <NamedEnum E>
const EnumAccess* EnumAccessOf() {
  static constexpr EnumAccess access{
      [](const void* p) { return NameOf(*static_cast<const E*>(p)); },
      [](void* p, std::string_view name) {
        const auto value = ParseEnum<E>(name);
        if (value) *static_cast<E*>(p) = *value;
        return value.has_value();
      },
      [] { return EnumNameList<E>(); },
      [] {
        std::vector<std::string_view> out;
        for (const auto& entry : EnumNames(E{})) out.push_back(entry.name);
        return out;
      }};
  return &access;
}

struct FieldRef;
template <class Options>
std::vector<FieldRef> CollectFields(Options& options);

/// One field of an options struct: its key, kind, address, unit and comment.
struct FieldRef {
  std::string name;
  FieldKind kind = FieldKind::kDouble;
  void* ptr = nullptr;
  std::string unit;
  std::string comment;
  const EnumAccess* enum_access = nullptr;  ///< kEnum: the name table
  std::vector<FieldRef> children;           ///< kOptions: the nested struct's fields
  void (*validate)(const void* options) = nullptr;  ///< kOptions: its Validate(), if it has one
};

/// An options struct: a type with a VisitFields list.
template <class T>
concept VisitableOptions = requires(T& t) { t.VisitFields([](const char*, auto&, const char*, const char*) {}); };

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
    FieldRef ref;
    ref.name = name;
    ref.ptr = static_cast<void*>(&field);
    ref.unit = unit;
    ref.comment = comment;
    if constexpr (NamedEnum<T>) {
      ref.kind = FieldKind::kEnum;
      ref.enum_access = EnumAccessOf<T>();
    } else if constexpr (VisitableOptions<T>) {
      ref.kind = FieldKind::kOptions;
      ref.children = CollectFields(field);
      if constexpr (requires(const T& t) { t.Validate(); }) {
        ref.validate = [](const void* p) { static_cast<const T*>(p)->Validate(); };
      }
    } else {
      ref.kind = KindOf<T>();
    }
    fields.push_back(std::move(ref));
  }
};

template <class Options>
std::vector<FieldRef> CollectFields(Options& options) {
  FieldCollector collector;
  options.VisitFields(collector);
  return collector.fields;
}

/// JSON value of one field (complex numbers as [re, im], enums by name, nested options as objects).
nlohmann::ordered_json FieldToJson(const FieldRef& field);

/// The options struct as a JSON object keyed by its field names (the results' "config" part).
template <class Options>
nlohmann::ordered_json OptionsToJson(Options options) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const auto& f : CollectFields(options)) out[f.name] = FieldToJson(f);
  return out;
}

/// TOML text of one field's value (the JSON of FieldToJson, which TOML reads alike: numbers in
/// the shortest form that reads back to the same double, "nan" and "inf" as TOML spells them;
/// nested options as an inline table).
std::string FieldToTomlValue(const FieldRef& field);

/// TOML text of a field list as table `[section]`: one `key = value` line per field in
/// VisitFields order, then each nested options field as its sub-table `[section.name]`.
std::string FieldsToToml(const std::string& section, const std::vector<FieldRef>& fields);

/// The options struct as a TOML table `[section]` (FieldsToToml): what a stage writes for a user
/// to paste into a study TOML (it reads back to the same values).
template <class Options>
std::string OptionsToToml(const std::string& section, Options options) {
  return FieldsToToml(section, CollectFields(options));
}

}  // namespace spm::pipeline
