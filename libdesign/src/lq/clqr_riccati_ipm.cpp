#include "clqr_riccati_ipm.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

namespace spm::design::detail {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Inequality rows G u <= h, grouped: hi (u_k <= hi), lo (-u_k <= -lo), sp (u_k - u_{k-1} <= du),
// sm (-(u_k - u_{k-1}) <= du) for k = first..N-1 (stored at k - first; SlewPairs). At k = 0 the
// known u_{-1} sits in h (h_sp = du + u_{-1}, h_sm = du - u_{-1}): G's row is +-u_0 alone.
struct Rows {
  VectorXd hi, lo, sp, sm;
  int first = 1;  // k of the first slew row
  double Dot(const Rows& o) const { return hi.dot(o.hi) + lo.dot(o.lo) + sp.dot(o.sp) + sm.dot(o.sm); }
  double Max() const {
    double m = 0.0;
    for (const VectorXd* v : {&hi, &lo, &sp, &sm})
      if (v->size()) m = std::max(m, v->maxCoeff());
    return m;
  }
  int Size() const { return static_cast<int>(hi.size() + lo.size() + sp.size() + sm.size()); }
};

Rows Resize(int N, const SlewPairs& slew) {
  Rows r;
  r.first = slew.first;
  r.hi.resize(N);
  r.lo.resize(N);
  r.sp.resize(slew.Count(N));
  r.sm.resize(slew.Count(N));
  return r;
}

/// u_k - u_{k-1} of G's slew row k (u_{-1} is data, in h: the row at k = 0 is u_0).
double SlewRow(const VectorXd& u, int k) { return k > 0 ? u(k) - u(k - 1) : u(k); }

/// G u (row groups).
Rows ApplyG(const VectorXd& u, const SlewPairs& slew) {
  const int N = static_cast<int>(u.size());
  Rows g = Resize(N, slew);
  g.hi = u;
  g.lo = -u;
  for (int k = slew.first; k < N; ++k) {
    g.sp(k - slew.first) = SlewRow(u, k);
    g.sm(k - slew.first) = -SlewRow(u, k);
  }
  return g;
}

/// G^T v.
VectorXd ApplyGt(const Rows& v) {
  const int N = static_cast<int>(v.hi.size());
  VectorXd out = v.hi - v.lo;
  for (int k = v.first; k < N; ++k) {
    const double d = v.sp(k - v.first) - v.sm(k - v.first);
    out(k) += d;
    if (k > 0) out(k - 1) -= d;
  }
  return out;
}

/// Strictly feasible start for a k = 0 slew pair (u = 0 may be far from u_{-1}): u_0 the middle
/// of its admissible interval [max(lo, u_{-1} - du), min(hi, u_{-1} + du)] (an interior: SolveClqr
/// checks), then towards 0 by du / 2 per sample; every u_k lies between u_0 and 0, inside the box.
VectorXd InteriorStart(int N, double lo, double hi, double du, double u_before) {
  VectorXd u(N);
  double v = 0.5 * (std::max(lo, u_before - du) + std::min(hi, u_before + du));
  for (int k = 0; k < N; ++k) {
    u(k) = v;
    v -= std::clamp(v, -0.5 * du, 0.5 * du);
  }
  return u;
}

template <class F>
Rows Map(const Rows& a, const Rows& b, F f) {
  Rows r = a;
  for (int g = 0; g < 4; ++g) {
    const VectorXd& x = g == 0 ? a.hi : g == 1 ? a.lo : g == 2 ? a.sp : a.sm;
    const VectorXd& y = g == 0 ? b.hi : g == 1 ? b.lo : g == 2 ? b.sp : b.sm;
    VectorXd& z = g == 0 ? r.hi : g == 1 ? r.lo : g == 2 ? r.sp : r.sm;
    for (Eigen::Index i = 0; i < x.size(); ++i) z(i) = f(x(i), y(i));
  }
  return r;
}

Rows Plus(const Rows& a, const Rows& b) { return Map(a, b, [](double x, double y) { return x + y; }); }
Rows Minus(const Rows& a, const Rows& b) { return Map(a, b, [](double x, double y) { return x - y; }); }
Rows Times(const Rows& a, const Rows& b) { return Map(a, b, [](double x, double y) { return x * y; }); }
Rows Over(const Rows& a, const Rows& b) { return Map(a, b, [](double x, double y) { return x / y; }); }
/// a + alpha b.
Rows PlusScaled(const Rows& a, double alpha, const Rows& b) {
  return Map(a, b, [&](double x, double y) { return x + alpha * y; });
}

/// Largest alpha in (0, 1] with v + alpha dv >= 0 (v > 0).
double MaxStep(const Rows& v, const Rows& dv) {
  double a = 1.0;
  for (int g = 0; g < 4; ++g) {
    const VectorXd& x = g == 0 ? v.hi : g == 1 ? v.lo : g == 2 ? v.sp : v.sm;
    const VectorXd& d = g == 0 ? dv.hi : g == 1 ? dv.lo : g == 2 ? dv.sp : dv.sm;
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (d(i) < 0.0) a = std::min(a, -x(i) / d(i));
  }
  return a;
}

/// Multipliers of the rows active at (s, lambda) (s_i < lambda_i) by least squares,
///   min || g + G_A^T lambda_A ||_2  (normal equations G_A G_A^T, sparse LDL^T; G_A has entries
/// +-1 and full row rank unless the active rows are degenerate, e.g. a chain of active slews
/// between two active bounds with hi - lo a multiple of du), clamped to >= 0, the others zero.
/// Returns false when the factorisation fails (no certificate then: the caller keeps iterating). kkt = ||g + G^T lambda||_inf / gscale and
/// complementarity = max_i |h_i - (G u)_i| lambda_i with the slacks recomputed from u.
bool PolishedMultipliers(const VectorXd& u, const VectorXd& g, const Rows& h, const Rows& s, const Rows& lam,
                         const SlewPairs& slew, double gscale, double& kkt, double& complementarity) {
  const int N = static_cast<int>(u.size());
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> slack;  // h - G u of each active row
  const Rows Gu = ApplyG(u, slew);
  int rows = 0;
  auto add = [&](int k, double sign, bool difference, double h_i, double gu_i) {
    t.emplace_back(rows, k, sign);
    if (difference) t.emplace_back(rows, k - 1, -sign);
    slack.push_back(h_i - gu_i);
    ++rows;
  };
  for (int k = 0; k < N; ++k) {
    if (s.hi(k) < lam.hi(k)) add(k, 1.0, false, h.hi(k), Gu.hi(k));
    if (s.lo(k) < lam.lo(k)) add(k, -1.0, false, h.lo(k), Gu.lo(k));
    if (k < slew.first) continue;
    const int i = k - slew.first;
    if (s.sp(i) < lam.sp(i)) add(k, 1.0, k > 0, h.sp(i), Gu.sp(i));
    if (s.sm(i) < lam.sm(i)) add(k, -1.0, k > 0, h.sm(i), Gu.sm(i));
  }
  VectorXd rd = g;
  complementarity = 0.0;
  if (rows > 0) {
    Eigen::SparseMatrix<double> GA(rows, N);
    GA.setFromTriplets(t.begin(), t.end());
    const Eigen::SparseMatrix<double> normal = GA * GA.transpose();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(normal);
    if (ldlt.info() != Eigen::Success) return false;
    VectorXd lam_a = ldlt.solve(-(GA * g));
    if (ldlt.info() != Eigen::Success || !lam_a.allFinite()) return false;
    lam_a = lam_a.cwiseMax(0.0);
    rd += GA.transpose() * lam_a;
    for (int i = 0; i < rows; ++i) complementarity = std::max(complementarity, std::abs(slack[i]) * lam_a(i));
  }
  kkt = rd.lpNorm<Eigen::Infinity>() / gscale;
  return true;
}

// Iterations without a better merit, with complementarity already on target, before stopping.
constexpr int kMaxStalled = 3;
// Fraction of the step to the boundary of s, lambda >= 0 taken (Mehrotra's usual 0.995) ...
constexpr double kFractionToBoundary = 0.995;
// ... and the step length below which the iteration counts as collapsed (status 2).
constexpr double kMinStep = 1e-12;

// Starting multipliers: this times max(1, ||grad_u J(u_0)||_inf) (see the constructor). Scanned
// on the two stored study moves, the slew-limited test move and the synthetic bench problem:
// 12-15 / 13-18 iterations for any factor in [0.003, 1]; from 0.03 up the interior point can
// stop on its own multipliers with u up to 4e-6 V from Ipopt's (the complementarity target is
// relative to |J| ~ 2e5 there), so the factor sits inside [0.003, 0.02], where every move
// ends polished as before. Not a fitted value: iterations were counted, no output was matched.
constexpr double kStartMultiplierScale = 0.01;
// Largest cond_2(T) of the modal basis x = T z used for the Newton matrix; above it (nearly
// repeated or defective eigenvalues, e.g. a delay chain at z = 0) the Riccati factors use A as
// given. The neglected off-block part of T^-1 A T is ~eps cond(T) |A|: an inexact Newton step
// whose error (1e-10 relative at this bound) is far below the dual rounding the polish handles;
// the residuals, the objective and the iterates stay in the original coordinates.
constexpr double kMaxModalCondition = 1e6;
// Largest off-block entry of T^-1 A T relative to max |A_ij| accepted as rounding.
constexpr double kMaxOffBlockResidual = 1e-10;
// |Im lambda| above this times max(1, |lambda|): a complex pair (a 2 x 2 block).
constexpr double kPairImagTol = 1e-9;

/// y = M x + b beta for a small column-major M (rows x cols; y, x, b raw arrays, y distinct from
/// x): column by column, a loop the compiler vectorizes. Written by hand because Eigen's general
/// matrix-vector kernel spends ~1k instructions of set-up per 12 x 12 product (callgrind), 3-4x
/// the product itself, and these products are the per-stage work of the simulation, the adjoint
/// sweep and the Riccati recursion.
void SmallGemv(const MatrixXd& M, const double* x, const double* b, double beta, double* y) {
  const Eigen::Index rows = M.rows(), cols = M.cols();
  const double* m = M.data();
  for (Eigen::Index i = 0; i < rows; ++i) y[i] = b ? b[i] * beta : 0.0;
  for (Eigen::Index j = 0; j < cols; ++j) {
    const double xj = x[j];
    const double* mj = m + j * rows;
    for (Eigen::Index i = 0; i < rows; ++i) y[i] += mj[i] * xj;
  }
}

/// The realization in which the Newton matrix is factored: x = T z, A_z = T^-1 A T, B_z = T^-1 B,
/// Q2 = 2 T^T Q T, Qp2 = 2 T^T Q_p T. Modal (blocks non-empty): A_z is block diagonal with 2 x 2
/// blocks (a complex pair a +- jb: [[a, b], [-b, a]]; two real eigenvalues: a diagonal block; an
/// odd one out is paired with a padding state z = 0 that neither the dynamics nor the cost see,
/// so the Riccati factors keep it at 0), and only those blocks are used: a product with A_z costs
/// O(n) and A_z^T P A_z O(n^2) instead of O(n^3). Dense: T = I, A as given.
struct NewtonRealization {
  MatrixXd A;                          ///< n_z x n_z, A_z (n_z = n, or n + 1 padded)
  VectorXd B;                          ///< n_z, B_z
  MatrixXd Q2, Qp2;                    ///< n_z x n_z
  std::vector<Eigen::Matrix2d> block;  ///< modal: diagonal block i of A_z at rows/cols 2i, 2i+1
  double condition = 1.0;              ///< cond_2(T)
  bool Modal() const { return !block.empty(); }
};

/// The real modal basis T (n x n): first per pair with eigenvector p + jq the columns p, q, then
/// per real eigenvalue its eigenvector, each pair of columns / column scaled to unit norm. Eigen's
/// EigenSolver (real Schur, then back substitution) gives the eigenvectors; the real pairing into
/// 2 x 2 blocks is done here since no library offers the real block-diagonal form. False when
/// the eigensolver fails.
bool RealModalBasis(const MatrixXd& A, MatrixXd& T) {
  const Eigen::Index n = A.rows();
  const Eigen::EigenSolver<MatrixXd> es(A);
  if (es.info() != Eigen::Success) return false;
  const Eigen::VectorXcd lambda = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  T.resize(n, n);
  std::vector<Eigen::Index> reals;
  Eigen::Index col = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool pair = std::abs(lambda(i).imag()) > kPairImagTol * std::max(1.0, std::abs(lambda(i))) && i + 1 < n;
    if (!pair) {
      reals.push_back(i);
      continue;
    }
    T.col(col) = V.col(i).real();
    T.col(col + 1) = V.col(i).imag();
    T.middleCols(col, 2) /= T.middleCols(col, 2).norm();
    col += 2;
    ++i;  // the conjugate eigenvalue belongs to the same block
  }
  for (const Eigen::Index i : reals) T.col(col++) = V.col(i).real().normalized();
  return col == n;
}

/// Copies M (n x n) into the top left of an n_z x n_z zero matrix (the padding state).
MatrixXd Padded(const MatrixXd& M, Eigen::Index nz) {
  MatrixXd P = MatrixXd::Zero(nz, nz);
  P.topLeftCorner(M.rows(), M.cols()) = M;
  return P;
}

/// The Newton realization of the problem: modal when cond_2(T) <= kMaxModalCondition and the
/// part of T^-1 A T outside the 2 x 2 diagonal blocks is rounding (<= kMaxOffBlockResidual
/// max|A_ij|), else dense.
NewtonRealization MakeNewtonRealization(const RiccatiIpmProblem& pb) {
  NewtonRealization r{pb.A, pb.B, 2.0 * pb.Q, 2.0 * pb.Q_p, {}, 1.0};
  const Eigen::Index n = pb.A.rows(), nz = n + n % 2;
  MatrixXd T;
  if (!RealModalBasis(pb.A, T) || !T.allFinite()) return r;
  const Eigen::JacobiSVD<MatrixXd> svd(T);
  const VectorXd sv = svd.singularValues();
  const double condition = sv(0) / sv(sv.size() - 1);
  if (!(condition <= kMaxModalCondition)) return r;
  const Eigen::PartialPivLU<MatrixXd> lu(T);
  const MatrixXd Az = Padded(lu.solve(pb.A * T), nz);
  MatrixXd off = Az;
  std::vector<Eigen::Matrix2d> block(nz / 2);
  for (Eigen::Index i = 0; i < nz / 2; ++i) {
    block[i] = Az.block<2, 2>(2 * i, 2 * i);
    off.block<2, 2>(2 * i, 2 * i).setZero();
  }
  if (!(off.cwiseAbs().maxCoeff() <= kMaxOffBlockResidual * pb.A.cwiseAbs().maxCoeff())) return r;
  r.A = Az - off;
  r.B = VectorXd::Zero(nz);
  r.B.head(n) = lu.solve(pb.B);
  const MatrixXd Q2 = 2.0 * T.transpose() * pb.Q * T, Qp2 = 2.0 * T.transpose() * pb.Q_p * T;
  r.Q2 = Padded(0.5 * (Q2 + Q2.transpose()), nz);
  r.Qp2 = Padded(0.5 * (Qp2 + Qp2.transpose()), nz);
  r.block = std::move(block);
  r.condition = condition;
  return r;
}

/// y = A_z z (modal: block by block; y and z distinct).
void MulA(const NewtonRealization& r, const VectorXd& z, VectorXd& y) {
  if (!r.Modal()) {
    y.noalias() = r.A * z;
    return;
  }
  for (size_t i = 0; i < r.block.size(); ++i) y.segment<2>(2 * i).noalias() = r.block[i] * z.segment<2>(2 * i);
}

/// y = A_z^T z (y and z distinct).
void MulAt(const NewtonRealization& r, const VectorXd& z, VectorXd& y) {
  if (!r.Modal()) {
    y.noalias() = r.A.transpose() * z;
    return;
  }
  for (size_t i = 0; i < r.block.size(); ++i)
    y.segment<2>(2 * i).noalias() = r.block[i].transpose() * z.segment<2>(2 * i);
}

/// The Riccati step of P11: out = Q2 + A_z^T P A_z - hx hx^T / huu (n_z x n_z, P symmetric;
/// work n_z x n_z). Modal: by 2 x 2 blocks, A_I^T P_IJ A_J for the upper block triangle, mirrored
/// (36 flops per block pair, ~4.5 n^2 in all); dense: two matrix products, 4 n^3.
void NextP11(const NewtonRealization& r, const MatrixXd& P, const VectorXd& hx, double huu, MatrixXd& work,
             MatrixXd& out) {
  if (!r.Modal()) {
    work.noalias() = P * r.A;
    out = r.Q2;
    out.noalias() += r.A.transpose() * work;
    for (Eigen::Index j = 0; j < out.cols(); ++j) out.col(j) -= (hx(j) / huu) * hx;
    return;
  }
  const Eigen::Index nb = static_cast<Eigen::Index>(r.block.size()), ld = P.rows();
  const double* p = P.data();
  const double* q = r.Q2.data();
  double* o = out.data();
  for (Eigen::Index J = 0; J < nb; ++J) {
    const Eigen::Matrix2d& b = r.block[J];
    const double hs0 = hx(2 * J) / huu, hs1 = hx(2 * J + 1) / huu;
    for (Eigen::Index I = 0; I <= J; ++I) {
      const Eigen::Matrix2d& a = r.block[I];
      const Eigen::Index c0 = 2 * J * ld + 2 * I, c1 = c0 + ld;  // (2I, 2J) and (2I, 2J + 1)
      // T = P_IJ A_J, then M = A_I^T T + Q2_IJ - hx_I hs_J^T, written out (2 x 2).
      const double t00 = p[c0] * b(0, 0) + p[c1] * b(1, 0), t01 = p[c0] * b(0, 1) + p[c1] * b(1, 1);
      const double t10 = p[c0 + 1] * b(0, 0) + p[c1 + 1] * b(1, 0), t11 = p[c0 + 1] * b(0, 1) + p[c1 + 1] * b(1, 1);
      const double h0 = hx(2 * I), h1 = hx(2 * I + 1);
      const double m00 = a(0, 0) * t00 + a(1, 0) * t10 + q[c0] - h0 * hs0;
      const double m10 = a(0, 1) * t00 + a(1, 1) * t10 + q[c0 + 1] - h1 * hs0;
      const double m01 = a(0, 0) * t01 + a(1, 0) * t11 + q[c1] - h0 * hs1;
      const double m11 = a(0, 1) * t01 + a(1, 1) * t11 + q[c1 + 1] - h1 * hs1;
      o[c0] = m00, o[c0 + 1] = m10, o[c1] = m01, o[c1 + 1] = m11;
      if (I != J) {  // the mirrored block (2J, 2I) = M^T
        const Eigen::Index d0 = 2 * I * ld + 2 * J, d1 = d0 + ld;
        o[d0] = m00, o[d0 + 1] = m01, o[d1] = m10, o[d1 + 1] = m11;
      }
    }
  }
}

/// The interior point's state (primal u with its trajectory x, slacks s, multipliers lambda, the
/// Riccati factors of the current Newton matrix, the best iterate) and its steps. Every buffer of
/// the per-stage loops is allocated once here; the loops use noalias products into them.
class RiccatiIpm {
 public:
  RiccatiIpm(const RiccatiIpmProblem& problem, const RiccatiIpmSettings& settings);
  RiccatiIpmResult Solve();

 private:
  /// A Newton direction (inputs, slacks, multipliers).
  struct Direction {
    VectorXd dU;
    Rows ds, dl;
  };
  /// Residuals and stopping ratios at the current iterate.
  struct Measures {
    double gscale = 1.0;        ///< max(1, ||g||_inf)
    double compl_target = 0.0;  ///< compl_tol max(1, |J|)
    double merit = 0.0;         ///< max(kkt / kkt_tol, complementarity / compl_target)
  };

  void Simulate();
  double ObjectiveAndGradient();
  Measures Measure();
  bool Polish(const Measures& m);
  bool Stalled(const Measures& m);
  void FactorNewtonMatrix(const Rows& W);
  void SolveNewton(const VectorXd& q, VectorXd& dU);
  Direction NewtonDirection(const Rows& rc);
  Direction Predictor(double mu, double& sigma);
  double StepLength(const Direction& d) const;
  void TakeStep(const Direction& d, double alpha);
  double FlopsPerIteration() const;
  RiccatiIpmResult Finish(int it);

  const RiccatiIpmProblem& pb_;
  const RiccatiIpmSettings& set_;
  const int N_, n_;
  const MatrixXd Q2_, Qp2_, At_;
  const double r2_;
  const NewtonRealization nr_;  // the coordinates of the Riccati factors (modal or as given)
  const int nz_;                // their dimension
  std::chrono::steady_clock::time_point t0_;
  RiccatiIpmResult res_;
  VectorXd u_;
  MatrixXd x_;   // n x (N + 1): x(k) in column k, original coordinates
  MatrixXd Qx_;  // n x N: 2 Q x(k)
  VectorXd mu_, mu_next_;  // adjoint sweep
  Rows h_, s_, lam_;
  int m_ = 0;   // number of inequality rows
  VectorXd g_;  // reduced gradient at u_
  Rows rp_;     // primal residual G u + s - h at u_
  // Riccati factors of the Newton matrix M = H + G^T W G (FactorNewtonMatrix), in nr_'s
  // coordinates: hx(k) in column k of Hx_; P11 of the stage and of the next in P_, P_next_.
  MatrixXd P_, P_next_, work_, Hx_;
  VectorXd PB_, P12_, v_;
  VectorXd Huu_, Wown_, Wsl_, kff_;
  VectorXd p1_, p1_next_, dx_, dx_next_;
  // Best iterate by the larger of the two stopping ratios: near the rounding level the dual
  // residual stops shrinking while mu still falls (W = lambda / s reaches ~1e14 and the Newton
  // solve loses the digits the dual update needs), and the last iterates can be worse than an
  // earlier one; a stall or a collapsed step then returns the best one seen.
  struct Best {
    double merit = std::numeric_limits<double>::infinity();
    VectorXd u;
    double kkt = 0.0, complementarity = 0.0;
  } best_;
  int stalled_ = 0;  // iterations since the merit last improved, with complementarity on target
};

RiccatiIpm::RiccatiIpm(const RiccatiIpmProblem& problem, const RiccatiIpmSettings& settings)
    : pb_(problem),
      set_(settings),
      N_(problem.N),
      n_(static_cast<int>(problem.A.rows())),
      Q2_(2.0 * problem.Q),
      Qp2_(2.0 * problem.Q_p),
      At_(problem.A.transpose()),
      r2_(2.0 * problem.r),
      nr_(MakeNewtonRealization(problem)),
      nz_(static_cast<int>(nr_.A.rows())),
      t0_(std::chrono::steady_clock::now()),
      x_(n_, N_ + 1),
      Qx_(n_, N_),
      mu_(n_),
      mu_next_(n_),
      P_(nz_, nz_),
      P_next_(nz_, nz_),
      work_(nz_, nz_),
      Hx_(nz_, N_),
      PB_(nz_),
      P12_(nz_),
      v_(nz_),
      Huu_(N_),
      Wown_(N_),
      Wsl_(N_),
      kff_(N_),
      p1_(nz_),
      p1_next_(nz_),
      dx_(nz_),
      dx_next_(nz_) {
  const SlewPairs& slew = pb_.slew;
  u_ = slew.first == 0 ? InteriorStart(N_, pb_.lo, pb_.hi, pb_.du, slew.u_bar_before) : VectorXd::Zero(N_);
  Simulate();
  h_ = Resize(N_, slew);
  h_.hi.setConstant(pb_.hi);
  h_.lo.setConstant(-pb_.lo);
  h_.sp.setConstant(pb_.du);
  h_.sm.setConstant(pb_.du);
  if (slew.first == 0) {  // u_0 - u_{-1} <= du and -(u_0 - u_{-1}) <= du
    h_.sp(0) += slew.u_bar_before;
    h_.sm(0) -= slew.u_bar_before;
  }
  // The slacks are iterates of their own (s + alpha ds), not h - G u recomputed: at an active
  // slew row h - G u cancels to the rounding level of |u| (~1e-15 V) while the central path wants
  // s ~ mu / lambda, far below it near convergence; W = lambda / s then turned to noise (the
  // solver_failed cases of the afm_clqr real-zero scan). The primal residual r_p = G u + s - h
  // (zero at the start, rounding afterwards) enters the Newton step instead.
  s_ = Minus(h_, ApplyG(u_, slew));
  m_ = s_.Size();
  // Starting multipliers on the scale of the cost's gradient at the start (the duals balance it
  // at the optimum), not 1: the synthetic bench problem (|g| ~ 1e4) took 35 iterations from
  // lambda = 1 and 15 from this start (the stored study moves 14 / 13, from 13 / 12).
  ObjectiveAndGradient();
  const double lambda0 = kStartMultiplierScale * std::max(1.0, g_.lpNorm<Eigen::Infinity>());
  lam_ = Map(s_, s_, [&](double, double) { return lambda0; });
}

/// x_ = the trajectory of u_ from x0 (original coordinates).
void RiccatiIpm::Simulate() {
  x_.col(0) = pb_.x0;
  for (int k = 0; k < N_; ++k) {
    SmallGemv(pb_.A, x_.col(k).data(), pb_.B.data(), u_(k), x_.col(k + 1).data());
  }
}

/// (28a) of u_ along x_, and the reduced gradient g_ of it (adjoint sweep
/// mu_k = 2 Q x_k + A^T mu_{k+1}, g_k = 2 r u_k + B^T mu_{k+1}); 2 Q x_k for all k by one
/// matrix product.
double RiccatiIpm::ObjectiveAndGradient() {
  Qx_.noalias() = Q2_ * x_.leftCols(N_);
  double J = 0.5 * (x_.leftCols(N_).cwiseProduct(Qx_)).sum() + pb_.r * u_.squaredNorm();
  mu_.noalias() = Qp2_ * x_.col(N_);
  J += 0.5 * x_.col(N_).dot(mu_);
  g_.resize(N_);
  for (int k = N_ - 1; k >= 0; --k) {
    g_(k) = r2_ * u_(k) + pb_.B.dot(mu_);
    SmallGemv(At_, mu_.data(), Qx_.col(k).data(), 1.0, mu_next_.data());
    mu_.swap(mu_next_);
  }
  return J;
}

/// Gradient, primal residual, KKT residual and complementarity of the current iterate (into
/// res_), and the stopping ratios.
RiccatiIpm::Measures RiccatiIpm::Measure() {
  const double J = ObjectiveAndGradient();
  const VectorXd rd = g_ + ApplyGt(lam_);
  rp_ = Minus(Plus(ApplyG(u_, pb_.slew), s_), h_);
  Measures m;
  m.gscale = std::max(1.0, g_.lpNorm<Eigen::Infinity>());
  res_.kkt = rd.lpNorm<Eigen::Infinity>() / m.gscale;
  res_.complementarity = Times(s_, lam_).Max();
  // Complementarity relative to the cost scale, as SolveClqr checks it (tighter targets only
  // drive s_i, lambda_i into the rounding level where W = lambda / s overflows).
  m.compl_target = set_.compl_tol * std::max(1.0, std::abs(J));
  m.merit = std::max(res_.kkt / set_.kkt_tol, res_.complementarity / m.compl_target);
  return m;
}
/// Once complementarity is on target: the primal iterate is accurate long before the dual one
/// (once mu is small the dual update dl = W G dU - ... multiplies the rounding of G dU by
/// W = lambda / s, ~1e15 on chains of active slews). Least-squares multipliers on the active set
/// certify u directly: true (res_ polished) when they meet both targets.
bool RiccatiIpm::Polish(const Measures& m) {
  if (!(res_.complementarity <= m.compl_target)) return false;
  double kkt_p = 0.0, compl_p = 0.0;
  if (!PolishedMultipliers(u_, g_, h_, s_, lam_, pb_.slew, m.gscale, kkt_p, compl_p) ||
      !(std::max(kkt_p / set_.kkt_tol, compl_p / m.compl_target) <= 1.0)) {
    return false;
  }
  res_.kkt = kkt_p;
  res_.complementarity = compl_p;
  res_.polished = true;
  return true;
}

/// Keeps the best iterate; true when complementarity is on target and the merit has not improved
/// for kMaxStalled iterations.
bool RiccatiIpm::Stalled(const Measures& m) {
  if (m.merit < best_.merit) {
    best_ = {m.merit, u_, res_.kkt, res_.complementarity};
    stalled_ = 0;
    return false;
  }
  return res_.complementarity <= m.compl_target && ++stalled_ >= kMaxStalled;
}


/// Riccati factors of the Newton matrix M = H + G^T W G (depend on W = lambda / s only), in the
/// coordinates of nr_ (M itself does not depend on them).
/// Stage k decides u_k on the state (x_k, z = u_{k-1}); its own barrier weights are the box rows
/// of u_k and the slew rows of u_k - u_{k-1} (wsl(k)); the slew rows of u_{k+1} - u_k reach it
/// through the value function (P22). A k = 0 slew pair has the known u_{-1} (dz = 0): its
/// weight is one more of u_0's own (Wown(0)), and Wsl(0) stays 0. On a chain of active slews
/// wsl ~ 1e15: P22 = wsl - wsl^2 / huu is then computed as wsl rest / huu (rest = huu - wsl,
/// summed without wsl), since the difference form cancels to the rounding level of wsl and
/// leaves the next pivot with no correct digit. The input is scalar: huu is the 1 x 1 pivot.
void RiccatiIpm::FactorNewtonMatrix(const Rows& W) {
  const SlewPairs& slew = pb_.slew;
  const VectorXd& B = nr_.B;
  Wown_ = W.hi + W.lo;
  Wsl_.setZero();
  for (int k = slew.first; k < N_; ++k) {
    const double w = W.sp(k - slew.first) + W.sm(k - slew.first);
    (k > 0 ? Wsl_(k) : Wown_(0)) += w;
  }
  P_ = nr_.Qp2;
  P12_.setZero();
  double P22 = 0.0;
  for (int k = N_ - 1; k >= 0; --k) {
    SmallGemv(P_, B.data(), nullptr, 0.0, PB_.data());
    const double rest = r2_ + Wown_(k) + B.dot(PB_) + 2.0 * P12_.dot(B) + P22;
    const double huu = rest + Wsl_(k);
    v_ = PB_ + P12_;
    auto hx = Hx_.col(k);
    MulAt(nr_, v_, PB_);  // hx = A^T (P11 B + P12): (B^T P11 + P12^T) A as a column
    hx = PB_;
    Huu_(k) = huu;
    if (k > 0) {  // P11 of stage 0 is not used
      NextP11(nr_, P_, PB_, huu, work_, P_next_);
      P_.swap(P_next_);
    }
    P12_ = hx * (Wsl_(k) / huu);
    P22 = Wsl_(k) * (rest / huu);
  }
}

/// Solves M dU = -q with the factors (the LQ problem with input-linear term q and no state-
/// linear terms: q already holds them, mapped through the adjoint).
void RiccatiIpm::SolveNewton(const VectorXd& q, VectorXd& dU) {
  const VectorXd& B = nr_.B;
  p1_.setZero();
  double p2 = 0.0;
  for (int k = N_ - 1; k >= 0; --k) {
    const double hu = q(k) + B.dot(p1_) + p2;
    kff_(k) = -hu / Huu_(k);
    MulAt(nr_, p1_, p1_next_);
    p1_next_ -= Hx_.col(k) * (hu / Huu_(k));
    p1_.swap(p1_next_);
    p2 = Wsl_(k) * hu / Huu_(k);
  }
  dU.resize(N_);
  dx_.setZero();
  double du_prev = 0.0;
  for (int k = 0; k < N_; ++k) {
    dU(k) = kff_(k) - (Hx_.col(k).dot(dx_) - Wsl_(k) * du_prev) / Huu_(k);
    MulA(nr_, dx_, dx_next_);
    dx_next_ += B * dU(k);
    dx_.swap(dx_next_);
    du_prev = dU(k);
  }
}
/// Newton step for a complementarity target rc: with ds = -r_p - G dU and
/// dl = -(rc + lambda ds) / s, the dual row H dU + G^T dl = -r_d becomes
/// M dU = -(g + G^T (lambda - (rc - lambda r_p) / s)).
RiccatiIpm::Direction RiccatiIpm::NewtonDirection(const Rows& rc) {
  Direction d;
  const Rows rc_p = Minus(rc, Times(lam_, rp_));
  const VectorXd q = g_ + ApplyGt(Minus(lam_, Over(rc_p, s_)));
  SolveNewton(q, d.dU);
  d.ds = Map(rp_, ApplyG(d.dU, pb_.slew), [](double a, double b) { return -a - b; });
  d.dl = Map(Plus(rc, Times(lam_, d.ds)), s_, [](double a, double b) { return -a / b; });
  return d;
}

/// Mehrotra's predictor: the affine direction (target s lambda), its step to the boundary and
/// the centering sigma = (mu_aff / mu)^3 (mu = s^T lambda / m). Returns the affine direction.
RiccatiIpm::Direction RiccatiIpm::Predictor(double mu, double& sigma) {
  Direction aff = NewtonDirection(Times(s_, lam_));
  const double a_aff = std::min(MaxStep(s_, aff.ds), MaxStep(lam_, aff.dl));
  const Rows s_a = PlusScaled(s_, a_aff, aff.ds);
  const Rows l_a = PlusScaled(lam_, a_aff, aff.dl);
  const double mu_aff = s_a.Dot(l_a) / m_;
  sigma = std::pow(mu_aff / mu, 3);
  return aff;
}

/// One step length for primal and dual (the dual residual then shrinks by 1 - alpha).
double RiccatiIpm::StepLength(const Direction& d) const {
  return std::min(1.0, kFractionToBoundary * std::min(MaxStep(s_, d.ds), MaxStep(lam_, d.dl)));
}

void RiccatiIpm::TakeStep(const Direction& d, double alpha) {
  u_ += alpha * d.dU;
  lam_ = PlusScaled(lam_, alpha, d.dl);
  s_ = PlusScaled(s_, alpha, d.ds);
  Simulate();
}

/// Floating-point operations of one iteration, counted from the operation sizes (a multiply-add
/// is 2): Measure (2 Q x by one product, the adjoint sweep), the factorization, two Newton
/// solves, the simulation of the step; the O(N) work on the inequality rows is left out.
double RiccatiIpm::FlopsPerIteration() const {
  const double n = n_, n2 = n * n, nz = nz_, nb = 0.5 * nz;
  const double mul_a = nr_.Modal() ? 3.0 * nz : 2.0 * nz * nz;  // A_z z or A_z^T z
  // Q2 + A_z^T P A_z - hx hx^T / huu
  const double next_p = nr_.Modal() ? 36.0 * nb * (nb + 1.0) / 2.0 + nz : 4.0 * nz * nz * nz + 3.0 * nz * nz;
  const double measure = 2.0 * n2 + 2.0 * n + 2.0 * n2 + 2.0 * n + n;  // Q x, x^T Q x, A^T mu, B^T mu
  const double factor = 2.0 * nz * nz + 8.0 * nz + mul_a + next_p;   // P B, dots, hx, P11
  const double solve = 2.0 * (2.0 * nz + mul_a + 2.0 * nz) + 2.0 * nz;  // backward and forward sweeps
  const double simulate = 2.0 * n2 + 2.0 * n;
  return N_ * (measure + factor + 2.0 * solve + simulate);
}

RiccatiIpmResult RiccatiIpm::Finish(int it) {
  if (it == set_.max_iterations && res_.status == kIpmConverged) res_.status = kIpmIterationLimit;
  if (res_.status != kIpmConverged && best_.u.size() == N_) {
    u_ = best_.u;
    Simulate();
    res_.kkt = best_.kkt;
    res_.complementarity = best_.complementarity;
  }
  res_.iterations = it;
  res_.u = u_;
  res_.x = x_.transpose();
  res_.objective = ObjectiveAndGradient();
  res_.modal = nr_.Modal();
  res_.modal_condition = nr_.condition;
  res_.flops_per_iteration = FlopsPerIteration();
  res_.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
  return res_;
}

RiccatiIpmResult RiccatiIpm::Solve() {
  int it = 0;
  for (; it < set_.max_iterations; ++it) {
    const Measures m = Measure();
    if (m.merit <= 1.0 || Polish(m)) break;
    if (Stalled(m)) {
      res_.status = kIpmStalled;
      break;
    }
    const double mu = s_.Dot(lam_) / m_;
    FactorNewtonMatrix(Over(lam_, s_));
    double sigma = 0.0;
    const Direction aff = Predictor(mu, sigma);
    // Corrector: complementarity target s lambda + ds_aff dl_aff - sigma mu.
    const Rows rc = Map(Times(s_, lam_), Times(aff.ds, aff.dl), [&](double a, double b) { return a + b - sigma * mu; });
    const Direction d = NewtonDirection(rc);
    const double alpha = StepLength(d);
    if (!(alpha > kMinStep) || !d.dU.allFinite() || !std::isfinite(sigma)) {
      res_.status = kIpmStepCollapsed;
      break;
    }
    TakeStep(d, alpha);
  }
  return Finish(it);
}

}  // namespace

sim::SolverReport RiccatiIpmReport(int code, int iterations) {
  sim::SolverReport r;
  r.native_code = code;
  r.iterations = iterations;
  switch (code) {
    case kIpmConverged: r.status = sim::SolverStatus::kConverged, r.native_name = "converged"; break;
    case kIpmIterationLimit: r.status = sim::SolverStatus::kMaxIterations, r.native_name = "iteration_limit"; break;
    case kIpmStepCollapsed: r.status = sim::SolverStatus::kNumericalFailure, r.native_name = "step_collapsed"; break;
    case kIpmStalled: r.status = sim::SolverStatus::kAcceptable, r.native_name = "stalled"; break;
    default: r.status = sim::SolverStatus::kFailed, r.native_name = "unknown"; break;
  }
  return r;
}

RiccatiIpmResult SolveClqrRiccatiIpm(const RiccatiIpmProblem& problem, const RiccatiIpmSettings& settings) {
  return RiccatiIpm(problem, settings).Solve();
}

}  // namespace spm::design::detail
