#include "spm/ident/balanced_truncation.h"

#include <cmath>
#include <fmt/format.h>

#include "spm/sim/errors.h"

namespace spm::ident {

Eigen::MatrixXd DiscreteLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q) {
  if (A.rows() != A.cols() || Q.rows() != A.rows() || Q.cols() != A.cols()) {
    throw InputError("DiscreteLyapunov needs square A and Q of equal size", "A, Q",
                     fmt::format("{}x{}, {}x{}", A.rows(), A.cols(), Q.rows(), Q.cols()));
  }
  if (A.rows() == 0) return Q;
  const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
  if (!(rho < 1.0)) {
    throw NumericalError("model not stable, no finite gramian", "DiscreteLyapunov spectral radius",
                         ErrorValue(rho));
  }
  Eigen::MatrixXd X = Q, Ak = A;
  for (int k = 0; k < 80; ++k) {
    X += Ak * X * Ak.transpose();
    Ak = Ak * Ak;
    if (Ak.norm() < 1e-18) break;
  }
  return 0.5 * (X + X.transpose());
}

namespace {
Eigen::MatrixXd PsdSqrt(const Eigen::MatrixXd& P) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}
}  // namespace

BalancedTruncationResult BalancedTruncation(const spm::sim::StateSpace& sys, int order) {
  spm::sim::Validate(sys, "BalancedTruncation model");
  if (!sys.IsDiscrete()) throw InputError("BalancedTruncation needs a discrete model", "model.ts_s", ErrorValue(sys.ts_s));
  const int n = sys.NumStates();
  Require(order >= 1 && order <= n, "BalancedTruncation order", order, fmt::format("1 <= order <= {}", n));
  const Eigen::MatrixXd P = DiscreteLyapunov(sys.A, sys.B * sys.B.transpose());
  const Eigen::MatrixXd Q = DiscreteLyapunov(sys.A.transpose(), sys.C.transpose() * sys.C);
  const Eigen::MatrixXd Lc = PsdSqrt(P), Lo = PsdSqrt(Q);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Lo.transpose() * Lc, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  if (!(s(order - 1) > 1e-14 * s(0))) {
    throw InputError("order above the numerical rank of the model (Hankel singular value ~ 0)",
                     "BalancedTruncation order", fmt::format("{} (sigma_{} = {})", order, order, s(order - 1)));
  }
  const Eigen::VectorXd si = s.head(order).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd T = Lc * svd.matrixV().leftCols(order) * si.asDiagonal();
  const Eigen::MatrixXd Ti = si.asDiagonal() * svd.matrixU().leftCols(order).transpose() * Lo.transpose();
  BalancedTruncationResult out;
  out.reduced = sys;
  out.reduced.A = Ti * sys.A * T;
  out.reduced.B = Ti * sys.B;
  out.reduced.C = sys.C * T;
  out.hankel_singular_values = s;
  out.error_bound = 2.0 * s.tail(n - order).sum();
  return out;
}

}  // namespace spm::ident
