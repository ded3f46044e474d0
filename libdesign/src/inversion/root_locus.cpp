#include "spm/design/inversion/root_locus.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "spm/design/inversion/discrete_optimal_inverse.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/parallel.h"

namespace spm::design {

std::vector<int> MatchNearest(const sim::ComplexVector& a, const sim::ComplexVector& b) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n > m) {
    throw InputError("MatchNearest needs |a| <= |b|", "MatchNearest(a, b)", fmt::format("{} > {}", n, m));
  }
  std::vector<int> out(n, -1);
  if (n == 0) return out;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = std::abs(a[i0 - 1] - b[j - 1]) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m; ++j) {
    if (p[j] != 0) out[p[j] - 1] = j - 1;
  }
  return out;
}

void RootLocusOptions::Validate() const {
  Require(std::isfinite(rho_min) && rho_min > 0.0, "RootLocusOptions::rho_min", rho_min, "rho_min > 0");
  Require(std::isfinite(rho_max) && rho_max > rho_min, "RootLocusOptions::rho_max", rho_max, "rho_max > rho_min");
  Require(num_rho >= 2, "RootLocusOptions::num_rho", num_rho, "num_rho >= 2");
  Require(max_step_rel > 0.0 && max_step_rel <= 1.0, "RootLocusOptions::max_step_rel", max_step_rel,
          "0 < max_step_rel <= 1");
  Require(max_refine_depth >= 0 && max_refine_depth <= 30, "RootLocusOptions::max_refine_depth",
          max_refine_depth, "0 <= max_refine_depth <= 30");
  Require(max_points >= num_rho, "RootLocusOptions::max_points", max_points, "max_points >= num_rho");
  Require(lemma4_rho_small > 0.0 && lemma4_rho_small <= rho_min, "RootLocusOptions::lemma4_rho_small", lemma4_rho_small,
          "0 < lemma4_rho_small <= rho_min");
  Require(std::isfinite(lemma4_rho_large) && lemma4_rho_large >= rho_max, "RootLocusOptions::lemma4_rho_large",
          lemma4_rho_large, "lemma4_rho_large >= rho_max");
  Require(threads >= 0, "RootLocusOptions::threads", threads, "threads >= 0");
}

namespace {

// LAPACK's QZ iteration on a pencil already in Hessenberg-triangular form (reference LAPACK,
// liblapack-dev): Eigen's RealQZ has no entry point for that form, and redoing the reduction at
// every rho is most of the cost of a locus. The trailing size_t are gfortran's hidden lengths of
// the three character arguments.
extern "C" void dhgeqz_(const char* job, const char* compq, const char* compz, const int* n, const int* ilo,
                        const int* ihi, double* h, const int* ldh, double* t, const int* ldt, double* alphar,
                        double* alphai, double* beta, double* q, const int* ldq, double* z, const int* ldz,
                        double* work, const int* lwork, int* info, size_t, size_t, size_t);

// LAPACK's QR iteration on an upper Hessenberg matrix (eigenvalues only; Eigen's RealSchur
// would redo the Hessenberg reduction). Trailing size_t: the hidden lengths of job and compz.
extern "C" void dhseqr_(const char* job, const char* compz, const int* n, const int* ilo, const int* ihi, double* h,
                        const int* ldh, double* wr, double* wi, double* z, const int* ldz, double* work,
                        const int* lwork, int* info, size_t, size_t);

// The infinite eigenvalue of the reduced pencil is deflated in closed form (below) only when the
// cosine of its rotation is at least this; below it (D -> 0, a zero running off to infinity)
// the QZ iteration on the whole pencil handles the scale.
constexpr double kMinDeflationCosine = 1e-6;

/// The n finite generalized eigenvalues of smallest modulus from (alpha, beta) of a pencil with p
/// infinite (or running off to infinity) ones: beta = 0 is reported as kInfinitePole.
sim::ComplexVector SmallestFinite(const Eigen::VectorXcd& alphas, const Eigen::VectorXd& betas, int n) {
  std::vector<std::pair<double, sim::Complex>> ev;  // (|alpha/beta|, value); beta = 0 -> inf
  for (Eigen::Index i = 0; i < alphas.size(); ++i) {
    const double ab = std::abs(betas(i));
    if (ab == 0.0) {  // a branch at infinity (only at extreme rho): reported as kInfinitePole
      ev.emplace_back(std::numeric_limits<double>::infinity(), sim::Complex(kInfinitePole, 0.0));
    } else {
      const sim::Complex v = alphas(i) / betas(i);
      ev.emplace_back(std::abs(v), v);
    }
  }
  std::sort(ev.begin(), ev.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  sim::ComplexVector out(n);
  for (int i = 0; i < n; ++i) out[i] = ev[i].second;
  return out;
}

// G_rq(rho) = rho R_o + G~ Q G as blocks: A = diag(A_R, A_gqg), B = [rho B_R; B_gqg],
// C = [C_R, C_gqg], D = rho D_R + D_gqg. Its zeros are eig(A - B D^-1 C).
class GrqFamily {
 public:
  // g_tilde: the para-conjugate of g (G^T(-s) or, in discrete time, G^T(1/z)).
  GrqFamily(const sim::StateSpace& g, const InverseWeights& w, const sim::StateSpace& g_tilde) {
    const sim::StateSpace gqg = sim::Series(sim::Series(g, w.Q), g_tilde);
    base_ = sim::Parallel(w.R_o, gqg);
    nr_ = w.R_o.NumStates();
    dr_ = w.R_o.D;
    dgqg_ = gqg.D;
    if (base_.NumInputs() == 1 && base_.NumStates() >= 1 && base_.C.norm() > 0.0) ReduceOnce();
  }
  // Zeros of G_rq(rho): the finite generalized eigenvalues of the Rosenbrock pencil
  // ([A B c; C D c], diag(I, 0)), with the input column scaled by c = 1/(1 + rho) so that
  // every entry stays O(1) for rho -> 0 (where A - B D^-1 C would need D^-1 ~ 1/rho) and
  // rho -> inf. The p generalized eigenvalues with the largest |alpha/beta| (infinite or
  // running off to infinity) are dropped: n finite zeros remain. SISO: the infinite eigenvalue
  // of ReduceOnce's Hessenberg-triangular form deflated by one rotation and the QR iteration on
  // the n x n Hessenberg rest (ZerosReduced; QZ where that deflation would be ill-scaled);
  // otherwise Eigen's QZ on the pencil itself. The same zeros as ZerosByQz to ~1e-11 relative
  // over rho = 1e-8..1e4 on the STM models (tests/design/inversion/test_root_locus.cpp).
  sim::ComplexVector Zeros(double rho) const { return reduced_ ? ZerosReduced(rho) : ZerosGeneral(rho); }
  // Zeros by the QZ iteration on the whole pencil (SISO or not), in its order of increasing
  // modulus: the first row of a locus, whose order numbers the branches.
  sim::ComplexVector ZerosByQz(double rho) const { return reduced_ ? ZerosReducedQz(rho) : ZerosGeneral(rho); }

 private:
  // SISO: an orthogonal Q1 (n x n) with Q1^T A Q1 = H upper Hessenberg and C Q1 = gamma e_n^T
  // (a Householder reflection taking C^T to e_n, then the Hessenberg reduction of the flipped
  // transpose, which keeps e_n). With diag(Q1, 1) on both sides the pencil becomes
  // ([H, Q1^T B c; gamma e_n^T, D c], diag(I, 0)): Hessenberg-triangular for every rho, only the
  // last column depends on rho. Orthogonal: the same eigenvalues, the same backward error.
  void ReduceOnce() {
    const int n = base_.NumStates();
    const Eigen::MatrixXd J = Eigen::MatrixXd::Identity(n, n).rowwise().reverse();  // reversal
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(base_.C.transpose());
    const Eigen::MatrixXd P0 = Eigen::MatrixXd(qr.householderQ()) * J;  // last column +-C^T/|C|
    const Eigen::MatrixXd A0 = P0.transpose() * base_.A * P0;
    const Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(Eigen::MatrixXd(J * A0.transpose() * J));
    const Eigen::MatrixXd W = hd.matrixQ();
    const Eigen::MatrixXd Q1 = P0 * (J * W * J);
    h_ = J * Eigen::MatrixXd(hd.matrixH()).transpose() * J;  // (upper Hessenberg)^T flipped: upper Hessenberg
    gamma_ = (base_.C * Q1)(0, n - 1);
    Eigen::MatrixXd B1 = Eigen::MatrixXd::Zero(n, 1);
    B1.topRows(nr_) = base_.B.topRows(nr_);
    Eigen::MatrixXd B0 = base_.B;
    B0.topRows(nr_).setZero();
    qb0_ = Q1.transpose() * B0.col(0);
    qb1_ = Q1.transpose() * B1.col(0);
    reduced_ = true;
  }

  sim::ComplexVector ZerosReduced(double rho) const {
    const int n = base_.NumStates();
    const double c = 1.0 / (1.0 + rho);
    const Eigen::VectorXd m = (qb0_ + rho * qb1_) * c;  // the rho-dependent column
    const double d = (rho * dr_(0, 0) + dgqg_(0, 0)) * c;
    const double r = std::hypot(gamma_, d), cs = d / r, sn = gamma_ / r;
    if (!(std::abs(cs) >= kMinDeflationCosine)) return ZerosReducedQz(rho);
    // A rotation of the last two columns, [col_{n-1}, col_n] [cs, sn; -sn, cs], zeroes the last
    // row's gamma against d: the pencil becomes block upper triangular with the 1 x 1 block
    // (r, 0) (the infinite eigenvalue) and the n x n block (H', E') below, H' = H with its last
    // column cs h_{n-1} - sn m, E' = diag(1, ..., 1, cs). Its eigenvalues are those of
    // E'^-1 H' (last row / cs), upper Hessenberg: the same finite eigenvalues as the QZ of the
    // whole pencil, by one orthogonal rotation and a diagonal scaling (the last row and column
    // balanced by a diagonal similarity), at about a third of the QZ's cost (issue 17).
    Eigen::MatrixXd S = h_;
    S.col(n - 1) = cs * h_.col(n - 1) - sn * m;
    S.row(n - 1) /= cs;
    const double row = S.row(n - 1).head(n - 1).norm(), col = S.col(n - 1).head(n - 1).norm();
    if (row > 0.0 && col > 0.0) {
      const double s_bal = std::sqrt(col / row);
      S.row(n - 1) *= s_bal;
      S.col(n - 1) /= s_bal;
    }
    Eigen::VectorXd wr(n), wi(n), work(n);
    const int one = 1, lwork = n;
    int info = 0;
    double dummy = 0.0;
    dhseqr_("E", "N", &n, &one, &n, S.data(), &n, wr.data(), wi.data(), &dummy, &one, work.data(), &lwork, &info, 1, 1);
    if (info != 0) return ZerosReducedQz(rho);
    sim::ComplexVector out(n);
    for (int i = 0; i < n; ++i) out[i] = sim::Complex(wr(i), wi(i));
    std::sort(out.begin(), out.end(), [](const sim::Complex& x, const sim::Complex& y) { return std::abs(x) < std::abs(y); });
    return out;
  }

  // The QZ iteration on the whole (n + 1) x (n + 1) Hessenberg-triangular pencil
  // ([H, m; gamma e_n^T, d], diag(I, 0)).
  sim::ComplexVector ZerosReducedQz(double rho) const {
    const int n = base_.NumStates(), N = n + 1;
    const double c = 1.0 / (1.0 + rho);
    const Eigen::VectorXd m = (qb0_ + rho * qb1_) * c;
    const double d = (rho * dr_(0, 0) + dgqg_(0, 0)) * c;
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(N, N), E = Eigen::MatrixXd::Zero(N, N);
    M.topLeftCorner(n, n) = h_;
    M.col(n).head(n) = m;
    M(n, n - 1) = gamma_;
    M(n, n) = d;
    E.topLeftCorner(n, n).setIdentity();
    Eigen::VectorXd ar(N), ai(N), beta(N), work(N);
    const int one = 1, lwork = N;
    int info = 0;
    double dummy = 0.0;
    dhgeqz_("E", "N", "N", &N, &one, &N, M.data(), &N, E.data(), &N, ar.data(), ai.data(), beta.data(), &dummy,
            &one, &dummy, &one, work.data(), &lwork, &info, 1, 1, 1);
    if (info != 0) {
      throw NumericalError("QZ iteration did not converge", "ComputeRootLocus",
                           fmt::format("rho = {} (LAPACK dhgeqz info {})", rho, info));
    }
    Eigen::VectorXcd alphas(N);
    for (int i = 0; i < N; ++i) alphas(i) = sim::Complex(ar(i), ai(i));
    return SmallestFinite(alphas, beta, n);
  }

  sim::ComplexVector ZerosGeneral(double rho) const {
    const int n = base_.NumStates(), p = base_.NumInputs();
    const double c = 1.0 / (1.0 + rho);
    Eigen::MatrixXd M(n + p, n + p), E = Eigen::MatrixXd::Zero(n + p, n + p);
    Eigen::MatrixXd B = base_.B;
    B.topRows(nr_) *= rho;
    M.topLeftCorner(n, n) = base_.A;
    M.topRightCorner(n, p) = B * c;
    M.bottomLeftCorner(p, n) = base_.C;
    M.bottomRightCorner(p, p) = (rho * dr_ + dgqg_) * c;
    E.topLeftCorner(n, n).setIdentity();
    Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> ges(M, E, false);
    if (ges.info() != Eigen::Success) {
      throw NumericalError("QZ iteration did not converge", "ComputeRootLocus", fmt::format("rho = {}", rho));
    }
    return SmallestFinite(ges.alphas(), ges.betas(), n);
  }

  sim::StateSpace base_;
  int nr_ = 0;
  Eigen::MatrixXd dr_, dgqg_;
  bool reduced_ = false;     // SISO: the Hessenberg-triangular form below is set
  Eigen::MatrixXd h_;        // Q1^T A Q1, upper Hessenberg
  Eigen::VectorXd qb0_, qb1_;  // Q1^T B_0 (the G~QG rows) and Q1^T B_1 (the R_o rows, times rho)
  double gamma_ = 0.0;       // C Q1 = gamma e_n^T
};

sim::ComplexVector Reorder(const sim::ComplexVector& prev, const sim::ComplexVector& next) {
  const std::vector<int> match = MatchNearest(prev, next);
  sim::ComplexVector out(prev.size());
  for (size_t i = 0; i < prev.size(); ++i) out[i] = next[match[i]];
  return out;
}

double MaxStep(const sim::ComplexVector& a, const sim::ComplexVector& b) {
  double s = 0.0;
  for (size_t i = 0; i < a.size(); ++i) s = std::max(s, std::abs(a[i] - b[i]) / std::max(1.0, std::abs(a[i])));
  return s;
}

struct Refiner {
  const GrqFamily& fam;
  const RootLocusOptions& opt;
  std::vector<double>& rho;
  std::vector<sim::ComplexVector>& poles;
  int refined = 0;
  int budget = 0;  // points we may still insert

  // Appends the points of (rho_a, rho_b] given the ordered poles at rho_a (the last appended)
  // and the unordered poles at rho_b.
  void Interval(double rho_a, const sim::ComplexVector& pa, double rho_b, const sim::ComplexVector& pb_raw,
                int depth) {
    const sim::ComplexVector pb = Reorder(pa, pb_raw);
    if (MaxStep(pa, pb) > opt.max_step_rel && depth < opt.max_refine_depth && budget > 0) {
      const double rho_m = std::sqrt(rho_a * rho_b);
      --budget;
      ++refined;
      Interval(rho_a, pa, rho_m, fam.Zeros(rho_m), depth + 1);
      const sim::ComplexVector pm = poles.back();
      Interval(rho_m, pm, rho_b, pb_raw, depth + 1);
      return;
    }
    rho.push_back(rho_b);
    poles.push_back(pb);
  }
};

Lemma4Limit CheckLimit(double rho, const sim::ComplexVector& ends, const sim::ComplexVector& expected) {
  Lemma4Limit lim;
  lim.rho = rho;
  lim.expected = expected;
  if (expected.size() <= ends.size()) {
    const std::vector<int> match = MatchNearest(expected, ends);
    std::vector<char> used(ends.size(), 0);
    for (size_t i = 0; i < expected.size(); ++i) {
      const sim::Complex e = ends[match[i]];
      used[match[i]] = 1;
      lim.matched.push_back(e);
      const double d = std::abs(e - expected[i]) / std::max(1.0, std::abs(expected[i]));
      lim.distance.push_back(d);
      lim.max_distance = std::max(lim.max_distance, d);
    }
    for (size_t j = 0; j < ends.size(); ++j) {
      if (!used[j]) lim.unmatched.push_back(ends[j]);
    }
  } else {
    // More predicted points than branches (should not happen for minimal weights): match the
    // branch ends to the predictions instead.
    const std::vector<int> match = MatchNearest(ends, expected);
    for (size_t i = 0; i < ends.size(); ++i) {
      const sim::Complex e = expected[match[i]];
      lim.matched.push_back(ends[i]);
      const double d = std::abs(ends[i] - e) / std::max(1.0, std::abs(e));
      lim.distance.push_back(d);
      lim.max_distance = std::max(lim.max_distance, d);
    }
    lim.expected.clear();
    for (size_t i = 0; i < ends.size(); ++i) lim.expected.push_back(expected[match[i]]);
  }
  return lim;
}

void Append(sim::ComplexVector& to, const sim::ComplexVector& from, double sign = 1.0) {
  for (const auto& z : from) to.push_back(sign * z);
}

/// The branch points over the refined log grid of rho (Refiner), branches tracked by MatchNearest.
RootLocus TraceLocus(const GrqFamily& fam, const RootLocusOptions& options) {
  RootLocus out;
  std::vector<sim::ComplexVector> poles;
  const double lmin = std::log(options.rho_min), lmax = std::log(options.rho_max);
  std::vector<double> base(options.num_rho);
  for (int k = 0; k < options.num_rho; ++k) {
    base[k] = std::exp(lmin + (lmax - lmin) * k / (options.num_rho - 1));
  }
  base.front() = options.rho_min;
  base.back() = options.rho_max;
  // The base rows are independent eigenvalue problems: each computed into its own slot on the
  // workers (the same values for any thread count), then walked in order below. The grid ends
  // by QZ (the rows the Lemma 4 checks read), the points between by the deflated QR of
  // GrqFamily::Zeros.
  std::vector<sim::ComplexVector> rows(base.size());
  sim::ParallelFor(options.num_rho, options.threads, [&](long k) {
    const bool end = k == 0 || k == options.num_rho - 1;
    rows[k] = end ? fam.ZerosByQz(base[k]) : fam.Zeros(base[k]);
  });
  out.rho.push_back(base[0]);
  poles.push_back(rows[0]);
  Refiner ref{fam, options, out.rho, poles, 0, options.max_points - options.num_rho};
  for (int k = 1; k < options.num_rho; ++k) {
    const sim::ComplexVector pa = poles.back();
    ref.Interval(base[k - 1], pa, base[k], rows[k], 0);
  }
  out.num_refined = ref.refined;
  const int nb = static_cast<int>(poles.front().size());
  out.poles.resize(static_cast<Eigen::Index>(out.rho.size()), nb);
  for (size_t k = 0; k < poles.size(); ++k) {
    for (int b = 0; b < nb; ++b) out.poles(static_cast<Eigen::Index>(k), b) = poles[k][b];
  }
  return out;
}

/// Throws InputError(what) at the first branch point p (in rho order) with on_boundary(p): a zero
/// of G_rq on the imaginary axis (s) or the unit circle (z).
template <class OnBoundary>
void RequireNoBranchPointOn(const RootLocus& out, OnBoundary on_boundary, const char* what) {
  for (size_t k = 0; k < out.rho.size(); ++k) {
    for (Eigen::Index b = 0; b < out.poles.cols(); ++b) {
      const sim::Complex p = out.poles(static_cast<Eigen::Index>(k), b);
      if (on_boundary(p)) {
        throw InputError(what, fmt::format("root locus at rho = {}", out.rho[k]),
                         fmt::format("zero of G_rq at {}{:+}i", p.real(), p.imag()));
      }
    }
  }
}

/// The branch points at one grid row of the locus.
sim::ComplexVector LocusRow(const RootLocus& locus, Eigen::Index k) {
  sim::ComplexVector row(static_cast<size_t>(locus.poles.cols()));
  for (Eigen::Index b = 0; b < locus.poles.cols(); ++b) row[static_cast<size_t>(b)] = locus.poles(k, b);
  return row;
}

/// Lemma 4 (the same in s and z): rho -> 0: zeros of G, G~, Q and poles of R_o; rho -> inf: poles
/// of G, G~, Q and zeros of R_o; at the grid ends and at lemma4_rho_small / _large.
void SetLemma4Limits(const GrqFamily& fam, const RootLocusOptions& options, const sim::StateSpace& g,
                     const sim::StateSpace& g_tilde, const InverseWeights& weights, RootLocus& out) {
  sim::ComplexVector start, end;
  Append(start, sim::TransmissionZerosQz(g));
  Append(start, sim::TransmissionZerosQz(g_tilde));
  Append(start, sim::TransmissionZerosQz(weights.Q));
  Append(start, sim::Poles(weights.R_o));
  Append(end, sim::Poles(g));
  Append(end, sim::Poles(g_tilde));
  Append(end, sim::Poles(weights.Q));
  Append(end, sim::TransmissionZerosQz(weights.R_o));
  out.start = CheckLimit(out.rho.front(), LocusRow(out, 0), start);
  out.end = CheckLimit(out.rho.back(), LocusRow(out, out.poles.rows() - 1), end);
  out.start_limit = CheckLimit(options.lemma4_rho_small, fam.ZerosByQz(options.lemma4_rho_small), start);
  out.end_limit = CheckLimit(options.lemma4_rho_large, fam.ZerosByQz(options.lemma4_rho_large), end);
}

}  // namespace

sim::ComplexVector OptimalInversePolesAt(const sim::StateSpace& g, const InverseWeights& weights, double rho) {
  Require(std::isfinite(rho) && rho > 0.0, "weights.rho", rho, "rho > 0");
  return GrqFamily(g, weights, sim::ParaConjugate(g)).ZerosByQz(rho);
}

RootLocus ComputeRootLocus(const sim::StateSpace& g, const InverseWeights& weights,
                           const RootLocusOptions& options, const OptimalInverseOptions& inverse_options) {
  options.Validate();
  // Assumptions 1-3 at both ends (throws with the assumption's name); Assumption 2 on the finite
  // axis (no zero of G_rq there) is checked on every branch point below.
  CheckOptimalInverseAssumptions(g, weights, options.rho_min, inverse_options);
  CheckOptimalInverseAssumptions(g, weights, options.rho_max, inverse_options);

  const sim::StateSpace g_tilde = sim::ParaConjugate(g);
  const GrqFamily fam(g, weights, g_tilde);
  RootLocus out = TraceLocus(fam, options);
  const double tol = inverse_options.axis_tol;
  RequireNoBranchPointOn(out, [tol](sim::Complex p) { return !(std::abs(p.real()) > tol * std::max(1.0, std::abs(p))); },
                         "Assumption 2 violated: G_rq(jw) is singular on the imaginary axis");
  SetLemma4Limits(fam, options, g, g_tilde, weights, out);
  return out;
}

RootLocus ComputeDiscreteRootLocus(const sim::StateSpace& g, const InverseWeights& weights,
                                   const RootLocusOptions& options, const OptimalInverseOptions& inverse_options) {
  options.Validate();
  // The assumptions at both ends (no pole at z = 0, no zero of G_1 on the circle, G_rq(inf) > 0):
  // DesignDiscreteOptimalInverse throws naming the one violated.
  DesignDiscreteOptimalInverse(g, weights, options.rho_min, inverse_options);
  DesignDiscreteOptimalInverse(g, weights, options.rho_max, inverse_options);
  sim::StateSpace g1 = g;
  g1.input_delay_samples = 0;  // |G| = |G_1| on the circle: the delay moves no branch
  const sim::StateSpace g1_tilde = DiscreteParaConjugate(g1);
  const GrqFamily fam(g1, weights, g1_tilde);
  RootLocus out = TraceLocus(fam, options);
  const double tol = inverse_options.axis_tol;
  RequireNoBranchPointOn(out, [tol](sim::Complex p) { return !(std::abs(std::abs(p) - 1.0) > tol); },
                         "Assumption 2 violated: G_rq(e^{jwh}) is singular on the unit circle");
  SetLemma4Limits(fam, options, g1, g1_tilde, weights, out);
  return out;
}

double MatchedRelativeDistance(const sim::ComplexVector& a, const sim::ComplexVector& b) {
  if (a.size() != b.size()) return 1e300;
  double worst = 0.0;
  const std::vector<int> match = MatchNearest(a, b);
  for (size_t i = 0; i < match.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - b[match[i]]) / std::max(1.0, std::abs(a[i])));
  }
  return worst;
}

PoleCrosscheck CrosscheckPolesByQz(const sim::StateSpace& g, const InverseWeights& weights, double rho,
                                   const sim::ComplexVector& poles) {
  const sim::ComplexVector qz = OptimalInversePolesAt(g, weights, rho);
  return PoleCrosscheck{MatchedRelativeDistance(poles, qz), qz.size()};
}

std::vector<LocusPoint> FiniteLocusPoints(const RootLocus& locus) {
  std::vector<LocusPoint> out;
  for (Eigen::Index b = 0; b < locus.poles.cols(); ++b) {
    for (size_t k = 0; k < locus.rho.size(); ++k) {
      const sim::Complex p = locus.poles(static_cast<Eigen::Index>(k), b);
      if (std::abs(p.real()) >= kInfinitePole || std::abs(p.imag()) >= kInfinitePole) continue;
      out.push_back(LocusPoint{locus.rho[k], static_cast<int>(b), p});
    }
  }
  return out;
}

}  // namespace spm::design
