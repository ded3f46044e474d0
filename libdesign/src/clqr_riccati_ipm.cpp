#include "clqr_riccati_ipm.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace spm::design::detail {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Inequality rows G u <= h, grouped: hi (u_k <= hi), lo (-u_k <= -lo), sp (u_k - u_{k-1} <= du),
// sm (-(u_k - u_{k-1}) <= du) for k = 1..N-1 (stored at k - 1).
struct Rows {
  VectorXd hi, lo, sp, sm;
  double Dot(const Rows& o) const { return hi.dot(o.hi) + lo.dot(o.lo) + sp.dot(o.sp) + sm.dot(o.sm); }
  double Max() const {
    double m = 0.0;
    for (const VectorXd* v : {&hi, &lo, &sp, &sm})
      if (v->size()) m = std::max(m, v->maxCoeff());
    return m;
  }
  int Size() const { return static_cast<int>(hi.size() + lo.size() + sp.size() + sm.size()); }
};

Rows Resize(int N) {
  Rows r;
  r.hi.resize(N);
  r.lo.resize(N);
  r.sp.resize(std::max(0, N - 1));
  r.sm.resize(std::max(0, N - 1));
  return r;
}

/// G u (row groups).
Rows ApplyG(const VectorXd& u) {
  const int N = static_cast<int>(u.size());
  Rows g = Resize(N);
  g.hi = u;
  g.lo = -u;
  for (int k = 1; k < N; ++k) {
    g.sp(k - 1) = u(k) - u(k - 1);
    g.sm(k - 1) = -(u(k) - u(k - 1));
  }
  return g;
}

/// G^T v.
VectorXd ApplyGt(const Rows& v) {
  const int N = static_cast<int>(v.hi.size());
  VectorXd out = v.hi - v.lo;
  for (int k = 1; k < N; ++k) {
    const double d = v.sp(k - 1) - v.sm(k - 1);
    out(k) += d;
    out(k - 1) -= d;
  }
  return out;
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

}  // namespace

RiccatiIpmResult SolveClqrRiccatiIpm(const MatrixXd& A, const VectorXd& B, const MatrixXd& Q, double r,
                                     const MatrixXd& Q_p, const VectorXd& x0, int N, double lo, double hi,
                                     double du, double kkt_tol, double compl_tol, int max_iterations) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(A.rows());
  const MatrixXd Q2 = 2.0 * Q, Qp2 = 2.0 * Q_p, At = A.transpose();
  const double r2 = 2.0 * r;
  RiccatiIpmResult res;
  VectorXd u = VectorXd::Zero(N);
  MatrixXd x(N + 1, n);  // rows
  auto simulate = [&](const VectorXd& uu, MatrixXd& xx) {
    xx.row(0) = x0.transpose();
    for (int k = 0; k < N; ++k) xx.row(k + 1) = (A * xx.row(k).transpose() + B * uu(k)).transpose();
  };
  simulate(u, x);
  Rows h = Resize(N);
  h.hi.setConstant(hi);
  h.lo.setConstant(-lo);
  h.sp.setConstant(du);
  h.sm.setConstant(du);
  Rows s = Map(h, ApplyG(u), [](double a, double b) { return a - b; });
  const int m = s.Size();
  Rows lam = Map(s, s, [](double, double) { return 1.0; });

  auto objective = [&](const VectorXd& uu, const MatrixXd& xx) {
    double J = xx.row(N).dot(Q_p * xx.row(N).transpose());
    for (int k = 0; k < N; ++k) J += xx.row(k).dot(Q * xx.row(k).transpose()) + r * uu(k) * uu(k);
    return J;
  };
  // Reduced gradient of J (adjoint sweep) and the dual residual grad J + G^T lambda.
  auto gradient = [&](const VectorXd& uu, const MatrixXd& xx, VectorXd& g) {
    g.resize(N);
    VectorXd mu = Qp2 * xx.row(N).transpose();
    for (int k = N - 1; k >= 0; --k) {
      g(k) = r2 * uu(k) + B.dot(mu);
      mu = Q2 * xx.row(k).transpose() + At * mu;
    }
  };

  // Riccati factors of the Newton system (depend on W = lambda / s only).
  std::vector<MatrixXd> P11(N + 1);
  std::vector<VectorXd> Kx(N);  // feedback on dx_k
  VectorXd Ku(N), Huu(N), Tdiag(N), Toff(N);
  VectorXd p1(n), dx(n);
  std::vector<VectorXd> hxs(N);
  VectorXd cs(N);
  auto factor = [&](const Rows& W) {
    // T = G^T W G: diagonal and sub-diagonal (u_k, u_{k-1}).
    Tdiag = W.hi + W.lo;
    Toff.setZero();
    for (int k = 1; k < N; ++k) {
      const double w = W.sp(k - 1) + W.sm(k - 1);
      Tdiag(k) += w;
      Tdiag(k - 1) += w;
      Toff(k) = -w;
    }
    P11[N] = Qp2;
    VectorXd P12 = VectorXd::Zero(n);
    double P22 = 0.0;
    for (int k = N - 1; k >= 0; --k) {
      const MatrixXd& P = P11[k + 1];
      const VectorXd PB = P * B;
      const double huu = r2 + Tdiag(k) + B.dot(PB) + 2.0 * P12.dot(B) + P22;
      const VectorXd hx = At * (PB + P12);  // (B^T P11 + P12^T) A, as a column
      const double c = Toff(k);
      Huu(k) = huu;
      hxs[k] = hx;
      cs(k) = c;
      MatrixXd Pn = (k == 0 ? MatrixXd::Zero(n, n) : Q2) + At * P * A;
      Pn.noalias() -= hx * hx.transpose() / huu;
      P11[k] = std::move(Pn);
      P12 = -hx * c / huu;
      P22 = -c * c / huu;
    }
  };
  // Solves the Newton LQ problem for the input-linear term qu (x-linear terms 2 Q x_k from the
  // current iterate): returns du (and dx implicitly via simulation of the linear dynamics).
  std::vector<double> kff(N);
  auto solve = [&](const VectorXd& qu, VectorXd& dU) {
    p1 = Qp2 * x.row(N).transpose();
    double p2 = 0.0;
    for (int k = N - 1; k >= 0; --k) {
      const double hu = qu(k) + B.dot(p1) + p2;
      kff[k] = -hu / Huu(k);
      const VectorXd qx = (k == 0) ? VectorXd::Zero(n) : VectorXd(Q2 * x.row(k).transpose());
      p1 = qx + At * p1 - hxs[k] * hu / Huu(k);
      p2 = -cs(k) * hu / Huu(k);
    }
    dU.resize(N);
    dx.setZero();
    double du_prev = 0.0;
    for (int k = 0; k < N; ++k) {
      dU(k) = kff[k] - (hxs[k].dot(dx) + cs(k) * du_prev) / Huu(k);
      dx = A * dx + B * dU(k);
      du_prev = dU(k);
    }
  };

  VectorXd g, dU_aff, dU;
  int it = 0;
  for (; it < max_iterations; ++it) {
    gradient(u, x, g);
    const VectorXd rd = g + ApplyGt(lam);
    const double gscale = std::max(1.0, g.lpNorm<Eigen::Infinity>());
    res.kkt = rd.lpNorm<Eigen::Infinity>() / gscale;
    res.complementarity = Map(s, lam, [](double a, double b) { return a * b; }).Max();
    // Complementarity relative to the cost scale, as SolveClqr checks it (tighter targets only
    // drive s_i, lambda_i into the rounding level where W = lambda / s overflows).
    if (res.kkt <= kkt_tol && res.complementarity <= compl_tol * std::max(1.0, std::abs(objective(u, x)))) break;
    const double mu = s.Dot(lam) / m;
    const Rows W = Map(lam, s, [](double l, double ss) { return l / ss; });
    factor(W);
    // Newton step for a complementarity target rc: q_u = 2 r u + G^T (lambda - rc / s) (the
    // 2 r u part and the state terms are the gradient of J: the LQ solve adds them).
    auto direction = [&](const Rows& rc, VectorXd& dUo, Rows& ds, Rows& dl) {
      const VectorXd qu = r2 * u + ApplyGt(Map(lam, Map(rc, s, [](double a, double b) { return a / b; }),
                                               [](double a, double b) { return a - b; }));
      solve(qu, dUo);
      const Rows Gd = ApplyG(dUo);
      ds = Map(Gd, Gd, [](double a, double) { return -a; });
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
    const double alpha = std::min(1.0, 0.995 * std::min(MaxStep(s, ds), MaxStep(lam, dl)));
    if (!(alpha > 1e-12) || !dU.allFinite()) {
      res.status = 2;
      break;
    }
    u += alpha * dU;
    lam = Map(lam, dl, [&](double a, double b) { return a + alpha * b; });
    // s + alpha ds = h - G u exactly in exact arithmetic (ds = -G dU); recomputing it from u keeps
    // the slacks consistent with the inputs, and the floor guards a rounding to <= 0.
    s = Map(h, ApplyG(u), [](double a, double b) { return std::max(a - b, 1e-300); });
    simulate(u, x);
  }
  if (it == max_iterations && res.status == 0) res.status = 1;
  res.iterations = it;
  res.u = u;
  res.x = x;
  res.objective = objective(u, x);
  res.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace spm::design::detail
