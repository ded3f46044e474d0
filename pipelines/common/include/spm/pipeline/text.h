#pragma once
// Small text helpers shared by the stages' hand-written readers (CSV, Markdown tables).
#include <string>
#include <string_view>

namespace spm::pipeline {

/// `s` without leading and trailing blanks, tabs and carriage returns, as a view into `s`
/// (for readers that walk a large file without copying its lines).
inline std::string_view TrimView(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

/// `s` without leading and trailing blanks, tabs and carriage returns.
inline std::string Trim(const std::string& s) { return std::string(TrimView(s)); }

}  // namespace spm::pipeline
