#include "spm/sim/state_space.h"

#include <cmath>
#include <fmt/format.h>

#include "spm/sim/errors.h"

namespace spm::sim {

namespace {
void RequireFinite(const Eigen::MatrixXd& M, const std::string& where, const char* name) {
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      if (!std::isfinite(M(i, j))) {
        throw InputError(fmt::format("non-finite entry in {}", name),
                         fmt::format("{}.{}[{}][{}]", where, name, i, j), ErrorValue(M(i, j)));
      }
    }
  }
}
}  // namespace

void Validate(const StateSpace& sys, const std::string& where) {
  const auto n = sys.A.rows();
  if (sys.A.cols() != n) {
    throw InputError("A is not square", where + ".a", fmt::format("{}x{}", n, sys.A.cols()));
  }
  if (sys.B.rows() != n) {
    throw InputError("B has a row count different from A", where + ".b",
                     fmt::format("{} rows, A has {}", sys.B.rows(), n));
  }
  if (sys.C.cols() != n) {
    throw InputError("C has a column count different from A", where + ".c",
                     fmt::format("{} columns, A has {}", sys.C.cols(), n));
  }
  if (sys.D.rows() != sys.C.rows() || sys.D.cols() != sys.B.cols()) {
    throw InputError("D is not outputs x inputs", where + ".d",
                     fmt::format("{}x{}, expected {}x{}", sys.D.rows(), sys.D.cols(), sys.C.rows(),
                                 sys.B.cols()));
  }
  RequireFinite(sys.A, where, "a");
  RequireFinite(sys.B, where, "b");
  RequireFinite(sys.C, where, "c");
  RequireFinite(sys.D, where, "d");
  if (!std::isfinite(sys.ts_s) || sys.ts_s < 0.0) {
    throw InputError("Violated constraint: ts_s >= 0 and finite", where + ".ts_s", ErrorValue(sys.ts_s));
  }
  if (sys.input_delay_samples < 0) {
    throw InputError("Violated constraint: input_delay_samples >= 0", where + ".input_delay_samples",
                     ErrorValue(sys.input_delay_samples));
  }
  if (sys.ts_s == 0.0 && sys.input_delay_samples != 0) {
    throw InputError("a continuous model cannot have an input delay in samples",
                     where + ".input_delay_samples", ErrorValue(sys.input_delay_samples));
  }
}

}  // namespace spm::sim
