#include "spm/sim/observability.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "spm/sim/errors.h"

namespace spm::sim {

std::vector<UnobservableMode> UnobservableModes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, double rel_tol) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || C.cols() != n) {
    throw InputError("inconsistent sizes", "UnobservableModes(A, C)",
                     fmt::format("A {}x{}, C {}x{}", A.rows(), A.cols(), C.rows(), C.cols()));
  }
  if (!A.allFinite() || !C.allFinite()) throw InputError("non-finite entry", "UnobservableModes(A, C)", "NaN or Inf");
  Require(rel_tol > 0.0 && rel_tol <= 1e-3, "UnobservableModes(rel_tol)", rel_tol, "0 < rel_tol <= 1e-3");
  std::vector<UnobservableMode> modes;
  if (n == 0) return modes;
  const double scale = std::max(1.0, std::sqrt(A.squaredNorm() + C.squaredNorm()));
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  const Eigen::MatrixXcd AC = (Eigen::MatrixXd(n + C.rows(), n) << A, C).finished().cast<Complex>();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Complex lambda = es.eigenvalues()(i);
    if (lambda.imag() < 0.0) continue;  // the conjugate has the same singular values
    Eigen::MatrixXcd M = AC;
    M.topRows(n).diagonal().array() -= lambda;
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M);
    const double smin = svd.singularValues()(n - 1);
    if (smin <= rel_tol * scale) modes.push_back({lambda, smin});
  }
  std::stable_sort(modes.begin(), modes.end(),
                   [](const UnobservableMode& a, const UnobservableMode& b) { return std::abs(a.lambda) > std::abs(b.lambda); });
  return modes;
}

std::vector<UnobservableMode> UncontrollableModes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double rel_tol) {
  if (A.cols() != A.rows() || B.rows() != A.rows()) {
    throw InputError("inconsistent sizes", "UncontrollableModes(A, B)",
                     fmt::format("A {}x{}, B {}x{}", A.rows(), A.cols(), B.rows(), B.cols()));
  }
  if (!A.allFinite() || !B.allFinite()) throw InputError("non-finite entry", "UncontrollableModes(A, B)", "NaN or Inf");
  return UnobservableModes(A.transpose(), B.transpose(), rel_tol);
}

}  // namespace spm::sim
