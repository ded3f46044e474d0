#include "clqr_riccati_ipm.h"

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

RiccatiIpmResult SolveClqrRiccatiIpm(const MatrixXd& A, const VectorXd& B, const MatrixXd& Q, double r,
                                     const MatrixXd& Q_p, const VectorXd& x0, int N, double lo, double hi,
                                     double du, const SlewPairs& slew, double kkt_tol, double compl_tol,
                                     int max_iterations) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(A.rows());
  const MatrixXd Q2 = 2.0 * Q, Qp2 = 2.0 * Q_p, At = A.transpose();
  const double r2 = 2.0 * r;
  RiccatiIpmResult res;
  VectorXd u = slew.first == 0 ? InteriorStart(N, lo, hi, du, slew.u_bar_before) : VectorXd::Zero(N);
  MatrixXd x(N + 1, n);  // rows
  auto simulate = [&](const VectorXd& uu, MatrixXd& xx) {
    xx.row(0) = x0.transpose();
    for (int k = 0; k < N; ++k) xx.row(k + 1) = (A * xx.row(k).transpose() + B * uu(k)).transpose();
  };
  simulate(u, x);
  Rows h = Resize(N, slew);
  h.hi.setConstant(hi);
  h.lo.setConstant(-lo);
  h.sp.setConstant(du);
  h.sm.setConstant(du);
  if (slew.first == 0) {  // u_0 - u_{-1} <= du and -(u_0 - u_{-1}) <= du
    h.sp(0) += slew.u_bar_before;
    h.sm(0) -= slew.u_bar_before;
  }
  // The slacks are iterates of their own (s + alpha ds), not h - G u recomputed: at an active
  // slew row h - G u cancels to the rounding level of |u| (~1e-15 V) while the central path wants
  // s ~ mu / lambda, far below it near convergence; W = lambda / s then turned to noise (the
  // solver_failed cases of the afm_clqr real-zero scan). The primal residual r_p = G u + s - h
  // (zero at the start, rounding afterwards) enters the Newton step instead.
  Rows s = Map(h, ApplyG(u, slew), [](double a, double b) { return a - b; });
  const int m = s.Size();
  Rows lam = Map(s, s, [](double, double) { return 1.0; });

  auto objective = [&](const VectorXd& uu, const MatrixXd& xx) {
    double J = xx.row(N).dot(Q_p * xx.row(N).transpose());
    for (int k = 0; k < N; ++k) J += xx.row(k).dot(Q * xx.row(k).transpose()) + r * uu(k) * uu(k);
    return J;
  };
  // Reduced gradient of J (adjoint sweep) along the trajectory xx of uu.
  auto gradient = [&](const VectorXd& uu, const MatrixXd& xx, VectorXd& g) {
    g.resize(N);
    VectorXd mu = Qp2 * xx.row(N).transpose();
    for (int k = N - 1; k >= 0; --k) {
      g(k) = r2 * uu(k) + B.dot(mu);
      mu = Q2 * xx.row(k).transpose() + At * mu;
    }
  };

  // Riccati factors of the Newton matrix M = H + G^T W G (depend on W = lambda / s only).
  // Stage k decides u_k on the state (x_k, z = u_{k-1}); its own barrier weights are the box rows
  // of u_k and the slew rows of u_k - u_{k-1} (wsl(k)); the slew rows of u_{k+1} - u_k reach it
  // through the value function (P22). A k = 0 slew pair has the known u_{-1} (dz = 0): its
  // weight is one more of u_0's own (Wown(0)), and Wsl(0) stays 0. On a chain of active slews
  // wsl ~ 1e15: P22 = wsl - wsl^2 / huu is then computed as wsl rest / huu (rest = huu - wsl,
  // summed without wsl), since the difference form cancels to the rounding level of wsl and
  // leaves the next pivot with no correct digit.
  std::vector<MatrixXd> P11(N + 1);
  VectorXd Huu(N), Wown(N), Wsl(N);
  VectorXd p1(n), dx(n);
  std::vector<VectorXd> hxs(N);
  auto factor = [&](const Rows& W) {
    Wown = W.hi + W.lo;
    Wsl.setZero();
    for (int k = slew.first; k < N; ++k) {
      const double w = W.sp(k - slew.first) + W.sm(k - slew.first);
      (k > 0 ? Wsl(k) : Wown(0)) += w;
    }
    P11[N] = Qp2;
    VectorXd P12 = VectorXd::Zero(n);
    double P22 = 0.0;
    for (int k = N - 1; k >= 0; --k) {
      const MatrixXd& P = P11[k + 1];
      const VectorXd PB = P * B;
      const double rest = r2 + Wown(k) + B.dot(PB) + 2.0 * P12.dot(B) + P22;
      const double huu = rest + Wsl(k);
      const VectorXd hx = At * (PB + P12);  // (B^T P11 + P12^T) A, as a column
      Huu(k) = huu;
      hxs[k] = hx;
      MatrixXd Pn = (k == 0 ? MatrixXd::Zero(n, n) : Q2) + At * P * A;
      Pn.noalias() -= hx * hx.transpose() / huu;
      P11[k] = std::move(Pn);
      P12 = hx * (Wsl(k) / huu);
      P22 = Wsl(k) * (rest / huu);
    }
  };
  // Solves M dU = -q with the factors (the LQ problem with input-linear term q and no state-
  // linear terms: q already holds them, mapped through the adjoint).
  std::vector<double> kff(N);
  auto solve = [&](const VectorXd& q, VectorXd& dU) {
    p1.setZero();
    double p2 = 0.0;
    for (int k = N - 1; k >= 0; --k) {
      const double hu = q(k) + B.dot(p1) + p2;
      kff[k] = -hu / Huu(k);
      p1 = At * p1 - hxs[k] * hu / Huu(k);
      p2 = Wsl(k) * hu / Huu(k);
    }
    dU.resize(N);
    dx.setZero();
    double du_prev = 0.0;
    for (int k = 0; k < N; ++k) {
      dU(k) = kff[k] - (hxs[k].dot(dx) - Wsl(k) * du_prev) / Huu(k);
      dx = A * dx + B * dU(k);
      du_prev = dU(k);
    }
  };
  // Best iterate by the larger of the two stopping ratios: near the rounding level the dual
  // residual stops shrinking while mu still falls (W = lambda / s reaches ~1e14 and the Newton
  // solve loses the digits the dual update needs), and the last iterates can be worse than an
  // earlier one; a stall or a collapsed step then returns the best one seen.
  struct Best {
    double merit = std::numeric_limits<double>::infinity();
    VectorXd u;
    double kkt = 0.0, complementarity = 0.0;
  } best;
  int stalled = 0;  // iterations since the merit last improved, with complementarity on target
  VectorXd g, dU_aff, dU;
  int it = 0;
  for (; it < max_iterations; ++it) {
    gradient(u, x, g);
    const VectorXd rd = g + ApplyGt(lam);
    const Rows rp = Map(Map(ApplyG(u, slew), s, [](double a, double b) { return a + b; }), h,
                        [](double a, double b) { return a - b; });
    const double gscale = std::max(1.0, g.lpNorm<Eigen::Infinity>());
    res.kkt = rd.lpNorm<Eigen::Infinity>() / gscale;
    res.complementarity = Map(s, lam, [](double a, double b) { return a * b; }).Max();
    // Complementarity relative to the cost scale, as SolveClqr checks it (tighter targets only
    // drive s_i, lambda_i into the rounding level where W = lambda / s overflows).
    const double compl_target = compl_tol * std::max(1.0, std::abs(objective(u, x)));
    const double merit = std::max(res.kkt / kkt_tol, res.complementarity / compl_target);
    if (merit <= 1.0) break;
    if (res.complementarity <= compl_target) {
      // The primal iterate is accurate long before the dual one: once mu is small the dual update
      // dl = W G dU - ... multiplies the rounding of G dU by W = lambda / s (~1e15 on chains of
      // active slews). Least-squares multipliers on the active set certify u directly.
      double kkt_p = 0.0, compl_p = 0.0;
      if (PolishedMultipliers(u, g, h, s, lam, slew, gscale, kkt_p, compl_p) &&
          std::max(kkt_p / kkt_tol, compl_p / compl_target) <= 1.0) {
        res.kkt = kkt_p;
        res.complementarity = compl_p;
        res.polished = true;
        break;
      }
    }
    if (merit < best.merit) {
      best = {merit, u, res.kkt, res.complementarity};
      stalled = 0;
    } else if (res.complementarity <= compl_target && ++stalled >= kMaxStalled) {
      res.status = 3;
      break;
    }
    const double mu = s.Dot(lam) / m;
    const Rows W = Map(lam, s, [](double l, double ss) { return l / ss; });
    factor(W);
    // Newton step for a complementarity target rc: with ds = -r_p - G dU and
    // dl = -(rc + lambda ds) / s, the dual row H dU + G^T dl = -r_d becomes
    // M dU = -(g + G^T (lambda - (rc - lambda r_p) / s)).
    auto direction = [&](const Rows& rc, VectorXd& dUo, Rows& ds, Rows& dl) {
      const Rows rc_p = Map(rc, Map(lam, rp, [](double a, double b) { return a * b; }),
                            [](double a, double b) { return a - b; });
      const VectorXd q = g + ApplyGt(Map(lam, Map(rc_p, s, [](double a, double b) { return a / b; }),
                                         [](double a, double b) { return a - b; }));
      solve(q, dUo);
      ds = Map(rp, ApplyG(dUo, slew), [](double a, double b) { return -a - b; });
      // dl = -(rc + lam ds) / s
      dl = Map(Map(rc, Map(lam, ds, [](double a, double b) { return a * b; }), [](double a, double b) { return a + b; }),
               s, [](double a, double b) { return -a / b; });
    };
    Rows ds_a, dl_a, ds, dl;
    direction(Map(s, lam, [](double a, double b) { return a * b; }), dU_aff, ds_a, dl_a);
    const double a_aff = std::min(MaxStep(s, ds_a), MaxStep(lam, dl_a));
    const Rows s_a = Map(s, ds_a, [&](double a, double b) { return a + a_aff * b; });
    const Rows l_a = Map(lam, dl_a, [&](double a, double b) { return a + a_aff * b; });
    const double mu_aff = s_a.Dot(l_a) / m;
    const double sigma = std::pow(mu_aff / mu, 3);
    const Rows rc = Map(Map(s, lam, [](double a, double b) { return a * b; }),
                        Map(ds_a, dl_a, [](double a, double b) { return a * b; }),
                        [&](double a, double b) { return a + b - sigma * mu; });
    direction(rc, dU, ds, dl);
    // One step length for primal and dual (the dual residual then shrinks by 1 - alpha).
    const double alpha = std::min(1.0, kFractionToBoundary * std::min(MaxStep(s, ds), MaxStep(lam, dl)));
    if (!(alpha > kMinStep) || !dU.allFinite() || !std::isfinite(sigma)) {
      res.status = 2;
      break;
    }
    u += alpha * dU;
    lam = Map(lam, dl, [&](double a, double b) { return a + alpha * b; });
    s = Map(s, ds, [&](double a, double b) { return a + alpha * b; });
    simulate(u, x);
  }
  if (it == max_iterations && res.status == 0) res.status = 1;
  if (res.status != 0 && best.u.size() == N) {
    u = best.u;
    simulate(u, x);
    res.kkt = best.kkt;
    res.complementarity = best.complementarity;
  }
  res.iterations = it;
  res.u = u;
  res.x = x;
  res.objective = objective(u, x);
  res.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace spm::design::detail
