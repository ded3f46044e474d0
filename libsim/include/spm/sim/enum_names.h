#pragma once
// Name tables of option enums: one table per enum, beside the enum, gives the spelling used in
// the study TOML files, in results.json and in error messages (no second copy of the names).
//
// An enum declares its table as a constexpr function found by argument-dependent lookup:
//   enum class ClqrFormulation { kSparse, kDense, kRiccati };
//   constexpr std::array<EnumName<ClqrFormulation>, 3> EnumNames(ClqrFormulation) {
//     return {{{ClqrFormulation::kSparse, "sparse"}, ...}};
//   }
// and the pipelines bind such a field from a TOML string (VisitFields: `v("formulation", f, ...)`).
#include <cassert>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

namespace spm {

/// One entry of an enum's name table: the value and its spelling.
template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

/// An enum with a name table `EnumNames(E)` (found by argument-dependent lookup).
template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) { EnumNames(e).size(); };

/// The spelling of `value` in its name table. Precondition: `value` is in the table (an enum
/// value the table lacks is an internal error: assert, "?" in release builds).
template <NamedEnum E>
std::string_view NameOf(E value) {
  for (const auto& entry : EnumNames(E{})) {
    if (entry.value == value) return entry.name;
  }
  assert(false && "enum value without a name in its table");
  return "?";
}

/// The value spelled `name` (exact, case-sensitive), or nullopt when the table has no such name.
template <NamedEnum E>
std::optional<E> ParseEnum(std::string_view name) {
  for (const auto& entry : EnumNames(E{})) {
    if (entry.name == name) return entry.value;
  }
  return std::nullopt;
}

/// The valid spellings for a message, in table order: "a", "a or b", "a, b or c".
template <NamedEnum E>
std::string EnumNameList() {
  const auto table = EnumNames(E{});
  std::string out;
  for (size_t i = 0; i < table.size(); ++i) {
    if (i > 0) out += i + 1 == table.size() ? " or " : ", ";
    out += table[i].name;
  }
  return out;
}

}  // namespace spm
