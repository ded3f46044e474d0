#include "spm/design/lq/pole_placement.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <fmt/format.h>
#include <numbers>

#include "conjugate_pairs.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/observability.h"

namespace spm::design {

namespace {

using detail::ConjugateBlock;
using detail::Fmt;
using detail::LessComplex;
using detail::PairUp;

// Relative rank tolerance of the controllability (PBH) check on the balanced pair, as
// sim::UnobservableModes reads it: sigma_min([A - lambda I, b]) <= tol max(1, ||[A b]||_F).
constexpr double kPlacementPbhTol = 1e-11;

using Complex = std::complex<double>;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Full orthogonal matrix whose first columns span the columns of X (n x k, full column rank),
// and R (k x k) with X = Z(:, 0:k-1) R.
void OrthogonalCompletion(const MatrixXd& X, MatrixXd& Z, MatrixXd& R) {
  const auto n = X.rows(), k = X.cols();
  Eigen::HouseholderQR<MatrixXd> qr(X);
  Z = qr.householderQ() * MatrixXd::Identity(n, n);
  R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
}

// Recursive deflation (see the header). Returns the gain f (1 x n) with eig(A - b f) = blocks.
Eigen::RowVectorXd Deflate(const MatrixXd& A, const VectorXd& b, const std::vector<ConjugateBlock>& blocks, size_t first) {
  const auto n = A.rows();
  if (n == 0) return Eigen::RowVectorXd(0);
  assert(first < blocks.size());
  // Householder H with H b = beta e_1 (H symmetric orthogonal).
  Eigen::HouseholderQR<MatrixXd> qb(b);
  const MatrixXd H = qb.householderQ() * MatrixXd::Identity(n, n);  // H^T b = beta e_1
  const double beta = qb.matrixQR()(0, 0);
  const MatrixXd Ab = H.transpose() * A * H;  // A_bar; f_bar = f H
  const ConjugateBlock& blk = blocks[first];
  const int k = blk.pair ? 2 : 1;
  // Null vector x of rows 1..n-1 of (A_bar - lambda I): the last column of the Q of QR(M^H).
  Eigen::MatrixXcd M = Ab.bottomRows(n - 1).cast<Complex>();
  for (Eigen::Index i = 1; i < n; ++i) M(i - 1, i) -= blk.lambda;
  Eigen::VectorXcd x;
  if (n == 1) {
    x = Eigen::VectorXcd::Ones(1);
  } else {
    Eigen::HouseholderQR<Eigen::MatrixXcd> qr(M.adjoint());
    x = (qr.householderQ() * Eigen::MatrixXcd::Identity(n, n)).col(n - 1);
  }
  // c = f_bar x from row 0: (A_bar x)_0 - beta c = lambda x_0.
  const Eigen::VectorXcd Ax = Ab.cast<Complex>() * x;
  const Complex c = (Ax(0) - blk.lambda * x(0)) / beta;
  MatrixXd X(n, k);
  Eigen::RowVectorXd fx(k);
  if (blk.pair) {
    X.col(0) = x.real();
    X.col(1) = x.imag();
    fx << c.real(), c.imag();
  } else {
    // x is real up to a unimodular factor: rotate it onto the real axis.
    Eigen::Index imax;
    x.cwiseAbs().maxCoeff(&imax);
    const Complex phase = x(imax) / std::abs(x(imax));
    X.col(0) = (x / phase).real();
    fx << (c / phase).real();
  }
  MatrixXd Z, R;
  OrthogonalCompletion(X, Z, R);
  // f_bar Z(:, 0:k-1) = fx R^-1.
  const Eigen::RowVectorXd g = R.transpose().triangularView<Eigen::Lower>().solve(fx.transpose()).transpose();
  const MatrixXd Ap = Z.transpose() * Ab * Z;
  const VectorXd bp = Z.transpose() * (beta * VectorXd::Unit(n, 0));
  Eigen::RowVectorXd fz(n);
  fz.head(k) = g;
  if (n > k) fz.tail(n - k) = Deflate(Ap.bottomRightCorner(n - k, n - k), bp.tail(n - k), blocks, first + 1);
  const Eigen::RowVectorXd f_bar = fz * Z.transpose();
  return f_bar * H.transpose();
}

// Diagonal balancing (Parlett & Reinsch / EISPACK balanc, radix 2, no permutations) of the
// pair (A, b): A <- D^-1 A D, b <- D^-1 b, with the row norms including b. Returns D.
Eigen::VectorXd Balance(MatrixXd& A, VectorXd& b) {
  const auto n = A.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  constexpr double kRadix = 2.0, kRadix2 = 4.0;
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool converged = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = A.col(i).cwiseAbs().sum() - std::abs(A(i, i));
      double r = A.row(i).cwiseAbs().sum() - std::abs(A(i, i)) + std::abs(b(i));
      if (c == 0.0 || r == 0.0) continue;
      double g = r / kRadix, f = 1.0;
      const double s = c + r;
      while (c < g) { f *= kRadix; c *= kRadix2; }
      g = r * kRadix;
      while (c >= g) { f /= kRadix; c /= kRadix2; }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        d(i) *= f;
        A.row(i) /= f;
        b(i) /= f;
        A.col(i) *= f;
      }
    }
    if (converged) break;
  }
  return d;
}

}  // namespace

PolePlacementResult PlacePoles(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const sim::ComplexVector& poles) {
  const auto n = A.rows();
  if (A.cols() != n || B.rows() != n || n == 0) {
    throw InputError("inconsistent sizes", "PlacePoles(A, B)", fmt::format("A {}x{}, B {}x{}", A.rows(), A.cols(), B.rows(), B.cols()));
  }
  Require(B.cols() == 1, "PlacePoles(B)", B.cols(), "single input (B has one column)");
  if (!A.allFinite() || !B.allFinite()) throw InputError("non-finite entry", "PlacePoles(A, B)", "NaN or Inf");
  Require(static_cast<Eigen::Index>(poles.size()) == n, "PlacePoles(poles)", poles.size(), "one pole per state");
  const auto blocks = PairUp(poles, 1e-12, "PlacePoles(poles)");
  // Balance first (placement and PBH on D^-1 A D, D^-1 b; K = K_bal D^-1): models whose gain
  // sits in C (ZPK cascades in rad/s) have entries spanning many decades.
  MatrixXd Ab = A;
  VectorXd bb = B.col(0);
  const VectorXd dbal = Balance(Ab, bb);
  // Controllability (PBH) at every eigenvalue of A.
  if (const auto modes = sim::UncontrollableModes(Ab, bb, kPlacementPbhTol); !modes.empty()) {
    throw InputError("(A, B) not controllable (PBH test)", "PlacePoles(A, B)", "mode " + Fmt(modes.front().lambda));
  }
  PolePlacementResult res;
  const Eigen::RowVectorXd K_bal = Deflate(Ab, bb, blocks, 0);
  res.K = K_bal * dbal.cwiseInverse().asDiagonal();
  res.gain_norm = res.K.norm();
  res.requested = poles;
  std::sort(res.requested.begin(), res.requested.end(), LessComplex);
  // eig(A - B K) computed on the balanced similar matrix D^-1 (A - B K) D = A_bal - b_bal K_bal
  // (what a balancing eigensolver does; Eigen's EigenSolver does not balance).
  const MatrixXd Acl = Ab - bb * K_bal;
  Eigen::EigenSolver<MatrixXd> es(Acl, true);
  sim::ComplexVector ach(es.eigenvalues().data(), es.eigenvalues().data() + n);
  // Match achieved to requested (greedy nearest, each once), in requested order.
  std::vector<bool> used(n, false);
  res.achieved.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best = -1;
    double dist = 1e300;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!used[j] && std::abs(ach[j] - res.requested[i]) < dist) {
        dist = std::abs(ach[j] - res.requested[i]);
        best = j;
      }
    }
    used[best] = true;
    res.achieved[i] = ach[best];
    res.max_relative_error = std::max(res.max_relative_error, dist / std::max(1.0, std::abs(res.requested[i])));
  }
  Eigen::MatrixXcd V = es.eigenvectors();
  for (Eigen::Index j = 0; j < n; ++j) V.col(j).normalize();
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(V);
  const auto& sv = svd.singularValues();
  res.eigenvector_condition = sv(n - 1) > 0 ? sv(0) / sv(n - 1) : std::numeric_limits<double>::infinity();
  return res;
}

}  // namespace spm::design
