#pragma once
// Error types shared by every library and stage (the three tiers of the project's style):
//  - InputError: bad input, thrown on entry with the offending value; a stage prints it as the
//    one-line message of ../shared/conventions.md and exits 2.
//  - NumericalError: a numerical or feasibility failure the input did not announce (no stabilizing
//    Riccati solution, infeasible QP when strictness was asked); a stage exits 1.
//  - internal invariants use assert().
// Routines whose numerical outcome may be "not converged" return a status in their result struct
// instead of throwing.
#include <sstream>
#include <stdexcept>
#include <string>

namespace spm {

/// Formats a value for an error message (numbers with full precision, strings quoted as is).
template <class T>
std::string ErrorValue(const T& value) {
  std::ostringstream os;
  os.precision(17);
  os << value;
  return os.str();
}

/// Bad input. `what` says what is wrong (e.g. "Violated constraint: horizon > 0" or "NaN in
/// frequency column"), `where` names the place (a config key, "file.csv line 12", or
/// "Options::horizon"), `value` is the offending value as text.
class InputError : public std::invalid_argument {
 public:
  InputError(std::string what, std::string where, std::string value)
      : std::invalid_argument(what + ", " + where + ", " + value),
        what_(std::move(what)), where_(std::move(where)), value_(std::move(value)) {}
  const std::string& What() const { return what_; }
  const std::string& Where() const { return where_; }
  const std::string& Value() const { return value_; }
  /// The same error with `where` replaced (a stage names the config key of a library option).
  InputError WithWhere(std::string where) const { return InputError(what_, std::move(where), value_); }

 private:
  std::string what_, where_, value_;
};

/// A numerical or feasibility failure that the input did not announce (exit 1 in a stage).
class NumericalError : public std::runtime_error {
 public:
  NumericalError(std::string what, std::string where, std::string value)
      : std::runtime_error(what + ", " + where + ", " + value),
        what_(std::move(what)), where_(std::move(where)), value_(std::move(value)) {}
  const std::string& What() const { return what_; }
  const std::string& Where() const { return where_; }
  const std::string& Value() const { return value_; }

 private:
  std::string what_, where_, value_;
};

/// Checks an option on entry: throws InputError("Violated constraint: <constraint>", where, value)
/// when `ok` is false. Example: Require(horizon > 0, "Options::horizon", horizon, "horizon > 0").
template <class T>
void Require(bool ok, const std::string& where, const T& value, const std::string& constraint) {
  if (!ok) throw InputError("Violated constraint: " + constraint, where, ErrorValue(value));
}

}  // namespace spm
