#include "spm/design/inversion/optimal_inverse_split.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::design {

namespace {

// A block swap is accepted when the block it zeroes is below this times ||T||_F (LAPACK dlaexc
// uses 10 eps ||T||; the direct method here is as accurate for well separated blocks, and a few
// hundred eps still certifies a backward-stable swap of a 16 x 16 matrix).
constexpr double kSwapTol = 1e3 * 2.220446049250313e-16;

struct Block {
  int start;
  int size;
};

std::vector<Block> Blocks(const Eigen::MatrixXd& T) {
  std::vector<Block> out;
  const int n = static_cast<int>(T.rows());
  for (int i = 0; i < n;) {
    if (i + 1 < n && T(i + 1, i) != 0.0) {
      out.push_back({i, 2});
      i += 2;
    } else {
      out.push_back({i, 1});
      i += 1;
    }
  }
  return out;
}

double BlockRealPart(const Eigen::MatrixXd& T, const Block& b) {
  if (b.size == 1) return T(b.start, b.start);
  return 0.5 * (T(b.start, b.start) + T(b.start + 1, b.start + 1));
}

std::complex<double> BlockEigenvalue(const Eigen::MatrixXd& T, const Block& b) {
  if (b.size == 1) return {T(b.start, b.start), 0.0};
  const double a = T(b.start, b.start), d = T(b.start + 1, b.start + 1);
  const double bc = T(b.start, b.start + 1) * T(b.start + 1, b.start);
  const double disc = 0.25 * (a - d) * (a - d) + bc;
  return {0.5 * (a + d), std::sqrt(std::max(0.0, -disc))};
}

// Solves A X - X B = C for small A (p x p), B (q x q) through the Kronecker system
// (I_q (x) A - B^T (x) I_p) vec(X) = vec(C). Returns false when singular.
bool SolveSmallSylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& C, Eigen::MatrixXd& X) {
  const int p = static_cast<int>(A.rows()), q = static_cast<int>(B.rows());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(p * q, p * q);
  for (int j = 0; j < q; ++j) {
    K.block(j * p, j * p, p, p) += A;
    for (int k = 0; k < q; ++k) {
      K.block(k * p, j * p, p, p).diagonal().array() -= B(j, k);
    }
  }
  // Column block k of vec: (A X - X B)_k = A X_k - sum_j B(j, k) X_j.
  Eigen::VectorXd rhs(p * q);
  for (int j = 0; j < q; ++j) rhs.segment(j * p, p) = C.col(j);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
  lu.setThreshold(1e-14);  // relative to the largest pivot
  if (!lu.isInvertible()) return false;
  const Eigen::VectorXd x = lu.solve(rhs);
  X.resize(p, q);
  for (int j = 0; j < q; ++j) X.col(j) = x.segment(j * p, p);
  return true;
}

// Swaps the adjacent diagonal blocks starting at j (sizes p then q) of T, accumulating into U.
void SwapBlocks(Eigen::MatrixXd& T, Eigen::MatrixXd& U, int j, int p, int q) {
  const int n = static_cast<int>(T.rows());
  const int m = p + q;
  Eigen::MatrixXd Q;
  if (p == 1 && q == 1) {
    // Eigenvector of [[a, c], [0, b]] for b is (c, b - a): rotate it onto e_1.
    const double a = T(j, j), b = T(j + 1, j + 1), c = T(j, j + 1);
    const double r = std::hypot(c, b - a);
    Q.resize(2, 2);
    if (r == 0.0) {
      Q.setIdentity();
    } else {
      const double cs = c / r, sn = (b - a) / r;
      Q << cs, -sn, sn, cs;
    }
  } else {
    const Eigen::MatrixXd T11 = T.block(j, j, p, p);
    const Eigen::MatrixXd T22 = T.block(j + p, j + p, q, q);
    const Eigen::MatrixXd T12 = T.block(j, j + p, p, q);
    Eigen::MatrixXd X;
    if (!SolveSmallSylvester(T11, T22, -T12, X)) {
      throw NumericalError("Schur reordering: blocks with a common eigenvalue cannot be swapped",
                           "StableFirstSchur", fmt::format("block at row {}", j));
    }
    // The columns of [X; I_q] span the invariant subspace of T22's eigenvalues.
    Eigen::MatrixXd V(m, q);
    V.topRows(p) = X;
    V.bottomRows(q).setIdentity();
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(V);
    Q = qr.householderQ() * Eigen::MatrixXd::Identity(m, m);
  }
  // T <- Q^T T Q on the affected rows/columns; U <- U Q.
  T.block(j, j, m, n - j) = Q.transpose() * T.block(j, j, m, n - j);
  T.block(0, j, j + m, m) = T.block(0, j, j + m, m) * Q;
  U.middleCols(j, m) = U.middleCols(j, m) * Q;
  // The block now below the diagonal (p x q) must be negligible: zero it exactly.
  const double off = T.block(j + q, j, p, q).norm();
  const double tnorm = std::max(1.0, T.norm());
  if (!(off <= kSwapTol * tnorm)) {
    throw NumericalError("Schur reordering: block swap rejected (ill-conditioned swap)",
                         "StableFirstSchur", fmt::format("residual {} at row {}", off, j));
  }
  T.block(j + q, j, p, q).setZero();
}

// Makes sure rows below every block are exactly zero (Eigen leaves rounding-level values
// only within 2x2 blocks, but we enforce the structure we rely on).
void CleanBelowBlocks(Eigen::MatrixXd& T, const std::vector<int>& sizes) {
  int start = 0;
  for (int s : sizes) {
    for (int c = start; c < start + s; ++c) {
      for (int r = start + s; r < T.rows(); ++r) T(r, c) = 0.0;
    }
    start += s;
  }
}

// Real Schur form of A reordered so that the blocks `select(lambda, re)` accepts come first
// (`select` throws InputError for an eigenvalue on the boundary of the two regions).
template <class Select>
OrderedSchur SelectedFirstSchur(const Eigen::MatrixXd& A, Select&& select) {
  const int n = static_cast<int>(A.rows());
  if (A.cols() != n) {
    throw InputError("matrix is not square", "StableFirstSchur(A)", fmt::format("{}x{}", n, A.cols()));
  }
  if (!A.allFinite()) throw InputError("non-finite entry", "StableFirstSchur(A)", "NaN or Inf");
  OrderedSchur out;
  if (n == 0) {
    out.T = A;
    out.U = A;
    return out;
  }
  Eigen::RealSchur<Eigen::MatrixXd> rs(A, true);
  if (rs.info() != Eigen::Success) {
    throw NumericalError("real Schur iteration did not converge", "StableFirstSchur(A)",
                         fmt::format("{} x {}", n, n));
  }
  Eigen::MatrixXd T = rs.matrixT();
  Eigen::MatrixXd U = rs.matrixU();
  std::vector<Block> blocks = Blocks(T);
  std::vector<int> sizes;
  std::vector<char> stable;
  for (const auto& b : blocks) {
    sizes.push_back(b.size);
    stable.push_back(select(BlockEigenvalue(T, b), BlockRealPart(T, b)));
  }
  CleanBelowBlocks(T, sizes);
  // Bubble sort: move stable blocks up past unstable ones (stable order among themselves kept).
  bool swapped = true;
  while (swapped) {
    swapped = false;
    int start = 0;
    for (size_t k = 0; k + 1 < sizes.size(); ++k) {
      if (!stable[k] && stable[k + 1]) {
        SwapBlocks(T, U, start, sizes[k], sizes[k + 1]);
        std::swap(sizes[k], sizes[k + 1]);
        std::swap(stable[k], stable[k + 1]);
        swapped = true;
      }
      start += sizes[k];
    }
  }
  CleanBelowBlocks(T, sizes);
  for (size_t k = 0; k < sizes.size(); ++k) {
    if (stable[k]) out.num_selected += sizes[k];
  }
  out.reorder_residual = (U * T * U.transpose() - A).norm() / std::max(1.0, A.norm());
  out.T = std::move(T);
  out.U = std::move(U);
  return out;
}

// G = G_s + G_u from the ordered Schur form `os` of sys.A (selected block first), see
// SplitStableUnstable.
StableUnstableSplit SplitFromOrderedSchur(const sim::StateSpace& sys, const OrderedSchur& os) {
  const int n = sys.NumStates();
  const int ns = os.num_selected, nu = n - ns;
  const Eigen::MatrixXd Bt = os.U.transpose() * sys.B;
  const Eigen::MatrixXd Ct = sys.C * os.U;
  const Eigen::MatrixXd T11 = os.T.topLeftCorner(ns, ns);
  const Eigen::MatrixXd T22 = os.T.bottomRightCorner(nu, nu);
  const Eigen::MatrixXd T12 = os.T.topRightCorner(ns, nu);
  const Eigen::MatrixXd X = SolveSylvesterQuasiTriangular(T11, T22, -T12);
  StableUnstableSplit out;
  out.reorder_residual = os.reorder_residual;
  out.sylvester_residual =
      (ns > 0 && nu > 0) ? (T11 * X - X * T22 + T12).norm() / std::max(1.0, T12.norm()) : 0.0;
  out.stable.A = T11;
  out.stable.B = Bt.topRows(ns) - X * Bt.bottomRows(nu);
  out.stable.C = Ct.leftCols(ns);
  out.stable.D = sys.D;
  out.unstable.A = T22;
  out.unstable.B = Bt.bottomRows(nu);
  out.unstable.C = Ct.leftCols(ns) * X + Ct.rightCols(nu);
  out.unstable.D = Eigen::MatrixXd::Zero(sys.D.rows(), sys.D.cols());
  out.stable.ts_s = out.unstable.ts_s = sys.ts_s;
  return out;
}

}  // namespace

OrderedSchur StableFirstSchur(const Eigen::MatrixXd& A, double axis_tol) {
  return SelectedFirstSchur(A, [&](std::complex<double> lambda, double re) {
    if (!(std::abs(re) > axis_tol * std::max(1.0, std::abs(lambda)))) {
      throw InputError("eigenvalue on the imaginary axis (model not hyperbolic)", "StableFirstSchur(A)",
                       fmt::format("{}{:+}i", lambda.real(), lambda.imag()));
    }
    return re < 0.0;
  });
}

OrderedSchur InsideUnitCircleFirstSchur(const Eigen::MatrixXd& A, double circle_tol) {
  return SelectedFirstSchur(A, [&](std::complex<double> lambda, double) {
    const double r = std::abs(lambda);
    if (!(std::abs(r - 1.0) > circle_tol)) {
      throw InputError("eigenvalue on the unit circle (model not hyperbolic about |z| = 1)",
                       "InsideUnitCircleFirstSchur(A)", fmt::format("{}{:+}i (|z| = {})", lambda.real(), lambda.imag(), r));
    }
    return r < 1.0;
  });
}

Eigen::MatrixXd SolveSylvesterQuasiTriangular(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                              const Eigen::MatrixXd& C) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(B.rows());
  assert(A.cols() == m && B.cols() == n && C.rows() == m && C.cols() == n);
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(m, n);
  if (m == 0 || n == 0) return X;
  const std::vector<Block> ab = Blocks(A), bb = Blocks(B);
  // Column blocks of X left to right (B upper: X B's column block J uses X's blocks K <= J),
  // row blocks bottom to top (A upper: A X's row block I uses X's blocks K >= I).
  for (const Block& J : bb) {
    for (auto it = ab.rbegin(); it != ab.rend(); ++it) {
      const Block& I = *it;
      Eigen::MatrixXd rhs = C.block(I.start, J.start, I.size, J.size);
      const int below = I.start + I.size;
      if (below < m) {
        rhs -= A.block(I.start, below, I.size, m - below) * X.block(below, J.start, m - below, J.size);
      }
      if (J.start > 0) {
        rhs += X.block(I.start, 0, I.size, J.start) * B.block(0, J.start, J.start, J.size);
      }
      Eigen::MatrixXd xij;
      if (!SolveSmallSylvester(A.block(I.start, I.start, I.size, I.size),
                               B.block(J.start, J.start, J.size, J.size), rhs, xij)) {
        throw NumericalError("Sylvester equation singular: A and B share an eigenvalue",
                             "SolveSylvesterQuasiTriangular",
                             fmt::format("blocks at {} and {}", I.start, J.start));
      }
      X.block(I.start, J.start, I.size, J.size) = xij;
    }
  }
  return X;
}

Eigen::MatrixXd SolveSylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& C) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(B.rows());
  if (A.cols() != m || B.cols() != n || C.rows() != m || C.cols() != n) {
    throw InputError("size mismatch in A X - X B = C", "SolveSylvester",
                     fmt::format("A {}x{}, B {}x{}, C {}x{}", A.rows(), A.cols(), B.rows(), B.cols(),
                                 C.rows(), C.cols()));
  }
  if (m == 0 || n == 0) return Eigen::MatrixXd::Zero(m, n);
  Eigen::RealSchur<Eigen::MatrixXd> sa(A, true), sb(B, true);
  if (sa.info() != Eigen::Success || sb.info() != Eigen::Success) {
    throw NumericalError("real Schur iteration did not converge", "SolveSylvester", "");
  }
  const Eigen::MatrixXd& Ua = sa.matrixU();
  const Eigen::MatrixXd& Ub = sb.matrixU();
  const Eigen::MatrixXd Y =
      SolveSylvesterQuasiTriangular(sa.matrixT(), sb.matrixT(), Ua.transpose() * C * Ub);
  return Ua * Y * Ub.transpose();
}

StableUnstableSplit SplitStableUnstable(const sim::StateSpace& sys, double axis_tol) {
  sim::Validate(sys, "SplitStableUnstable(sys)");
  if (sys.IsDiscrete()) {
    throw InputError("the stable/unstable split is for continuous models", "SplitStableUnstable(sys).ts_s",
                     ErrorValue(sys.ts_s));
  }
  return SplitFromOrderedSchur(sys, StableFirstSchur(sys.A, axis_tol));
}

StableUnstableSplit SplitInsideOutsideUnitCircle(const sim::StateSpace& sys, double circle_tol) {
  sim::Validate(sys, "SplitInsideOutsideUnitCircle(sys)");
  if (!sys.IsDiscrete()) {
    throw InputError("the split about the unit circle is for discrete models",
                     "SplitInsideOutsideUnitCircle(sys).ts_s", ErrorValue(sys.ts_s));
  }
  if (sys.input_delay_samples != 0) {
    throw InputError("split the delay-free part (input_delay_samples = 0)",
                     "SplitInsideOutsideUnitCircle(sys).input_delay_samples", ErrorValue(sys.input_delay_samples));
  }
  return SplitFromOrderedSchur(sys, InsideUnitCircleFirstSchur(sys.A, circle_tol));
}

double SplitResidual(const sim::StateSpace& sys, const StableUnstableSplit& split,
                     const Eigen::VectorXd& omega) {
  const auto g = sim::FrequencyResponse(sys, omega);
  const auto gs = sim::FrequencyResponse(split.stable, omega);
  const auto gu = sim::FrequencyResponse(split.unstable, omega);
  double err = 0.0, scale = 1e-300;
  for (size_t k = 0; k < g.size(); ++k) {
    const Eigen::JacobiSVD<Eigen::MatrixXcd> sv_g(g[k]);
    const Eigen::JacobiSVD<Eigen::MatrixXcd> sv_e(gs[k] + gu[k] - g[k]);
    scale = std::max(scale, sv_g.singularValues()(0));
    err = std::max(err, sv_e.singularValues()(0));
  }
  return err / scale;
}

}  // namespace spm::design
