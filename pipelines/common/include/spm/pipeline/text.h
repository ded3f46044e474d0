#pragma once
// Small text helpers shared by the stages' hand-written readers (CSV, Markdown tables).
#include <string>

namespace spm::pipeline {

/// `s` without leading and trailing blanks, tabs and carriage returns.
inline std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace spm::pipeline
