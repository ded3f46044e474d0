#include "spm/pipeline/value_kind.h"

#include <array>
#include <utility>

namespace spm::pipeline {

namespace {

constexpr std::array<std::pair<ValueKind, std::string_view>, 5> kNames{{
    {ValueKind::kPredicted, "predicted"},
    {ValueKind::kFitted, "fitted"},
    {ValueKind::kDerived, "derived"},
    {ValueKind::kAssumed, "assumed"},
    {ValueKind::kCheck, "check"},
}};

}  // namespace

std::string_view ToString(ValueKind kind) {
  for (const auto& [k, name] : kNames) {
    if (k == kind) return name;
  }
  return "unknown";
}

std::optional<ValueKind> ParseValueKind(std::string_view name) {
  for (const auto& [k, n] : kNames) {
    if (n == name) return k;
  }
  return std::nullopt;
}

std::string ValueKindNames() {
  std::string s;
  for (size_t i = 0; i < kNames.size(); ++i) {
    s += i == 0 ? "" : i + 1 == kNames.size() ? " or " : ", ";
    s += kNames[i].second;
  }
  return s;
}

Json& SetKind(Json& row, ValueKind kind, const std::string& fitted_key) {
  row["kind"] = std::string(ToString(kind));
  if (kind == ValueKind::kFitted && !fitted_key.empty()) row["fitted_key"] = fitted_key;
  return row;
}

}  // namespace spm::pipeline
