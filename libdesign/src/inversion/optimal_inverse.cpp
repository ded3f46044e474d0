#include "spm/design/inversion/optimal_inverse.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "spm/design/inversion/root_locus.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

std::string FormatComplex(const sim::Complex& z) { return fmt::format("{}{:+}i", z.real(), z.imag()); }

bool OnAxis(const sim::Complex& z, double axis_tol) {
  return !(std::abs(z.real()) > axis_tol * std::max(1.0, std::abs(z)));
}

// Orthogonal controllability staircase on (A, B, C) in place; returns the number of
// controllable states k: A = [[A_c, *], [0, A_uc]], B = [B_c; 0] in the new coordinates.
int ControllableStaircase(Eigen::MatrixXd& A, Eigen::MatrixXd& B, Eigen::MatrixXd& C, double abs_tol) {
  const int n = static_cast<int>(A.rows());
  int k = 0, prev = 0;
  while (k < n) {
    const Eigen::MatrixXd Mk = (k == 0) ? B : Eigen::MatrixXd(A.block(k, prev, n - k, k - prev));
    if (Mk.cols() == 0) break;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Mk, Eigen::ComputeFullU);
    const auto& sv = svd.singularValues();
    int r = 0;
    for (Eigen::Index i = 0; i < sv.size(); ++i) {
      if (sv(i) > abs_tol) ++r;
    }
    if (r == 0) break;
    const Eigen::MatrixXd U = svd.matrixU();  // (n-k) x (n-k)
    A.bottomRows(n - k) = U.transpose() * A.bottomRows(n - k);
    A.rightCols(n - k) = A.rightCols(n - k) * U;
    B.bottomRows(n - k) = U.transpose() * B.bottomRows(n - k);
    C.rightCols(n - k) = C.rightCols(n - k) * U;
    if (k == 0) {
      B.bottomRows(n - r).setZero();
    } else {
      A.block(k + r, prev, n - k - r, k - prev).setZero();
    }
    prev = k;
    k += r;
  }
  return k;
}

// Diagonal similarity balancing of (A, B, C) (Parlett-Reinsch with radix 2, row/column norms of
// [A B] and [A; C] as in SLICOT TB01ID): x = T x_b, returns T (diagonal) and scales in place.
Eigen::VectorXd BalanceSystem(Eigen::MatrixXd& A, Eigen::MatrixXd& B, Eigen::MatrixXd& C) {
  const int n = static_cast<int>(A.rows());
  Eigen::VectorXd t = Eigen::VectorXd::Ones(n);
  bool converged = false;
  for (int sweep = 0; sweep < 100 && !converged; ++sweep) {
    converged = true;
    for (int i = 0; i < n; ++i) {
      double c = A.col(i).cwiseAbs().sum() - std::abs(A(i, i)) + C.col(i).cwiseAbs().sum();
      double r = A.row(i).cwiseAbs().sum() - std::abs(A(i, i)) + B.row(i).cwiseAbs().sum();
      if (c == 0.0 || r == 0.0) continue;
      const double s0 = c + r;
      double f = 1.0;
      while (c < r / 2.0) {
        f *= 2.0;
        c *= 4.0;
      }
      while (c > r * 2.0) {
        f /= 2.0;
        c /= 4.0;
      }
      if ((c + r) / f < 0.95 * s0) {
        converged = false;
        t(i) *= f;
        A.row(i) /= f;
        B.row(i) /= f;
        A.col(i) *= f;
        C.col(i) *= f;
      }
    }
  }
  return t;
}

Eigen::MatrixXcd EvaluateAt(const sim::StateSpace& g, sim::Complex s) {
  const int n = g.NumStates();
  if (n == 0) return g.D.cast<sim::Complex>();
  Eigen::MatrixXcd M = -g.A.cast<sim::Complex>();
  M.diagonal().array() += s;
  return g.C.cast<sim::Complex>() * M.partialPivLu().solve(g.B.cast<sim::Complex>()) +
         g.D.cast<sim::Complex>();
}

void RequireContinuousSquare(const sim::StateSpace& sys, const std::string& where) {
  sim::Validate(sys, where);
  if (sys.IsDiscrete()) {
    throw InputError("the optimal inverse is defined for continuous models", where + ".ts_s",
                     ErrorValue(sys.ts_s));
  }
  if (sys.NumInputs() != sys.NumOutputs() || sys.NumInputs() < 1) {
    throw InputError("model must be square (as many inputs as outputs)", where,
                     fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()));
  }
}

void RequireNoAxisPoles(const sim::StateSpace& sys, double axis_tol, const std::string& what,
                        const std::string& where) {
  for (const auto& p : sim::Poles(sys)) {
    if (OnAxis(p, axis_tol)) throw InputError(what, where, FormatComplex(p));
  }
}

}  // namespace

void WeightOptions::Validate() const {
  Require(std::isfinite(rho) && rho > 0.0, "WeightOptions::rho", rho, "rho > 0");
  Require(std::isfinite(r_zero_rad_per_ms) && r_zero_rad_per_ms > 0.0, "WeightOptions::r_zero_rad_per_ms",
          r_zero_rad_per_ms, "r_zero_rad_per_ms > 0");
  Require(std::isfinite(r_pole_rad_per_ms) && r_pole_rad_per_ms > 0.0, "WeightOptions::r_pole_rad_per_ms",
          r_pole_rad_per_ms, "r_pole_rad_per_ms > 0");
  Require(r_zero_rad_per_ms != r_pole_rad_per_ms, "WeightOptions::r_pole_rad_per_ms", r_pole_rad_per_ms,
          "r_pole_rad_per_ms != r_zero_rad_per_ms");
}

void OptimalInverseOptions::Validate() const {
  Require(axis_tol > 0.0 && axis_tol <= 1e-2, "OptimalInverseOptions::axis_tol", axis_tol, "0 < axis_tol <= 1e-2");
  Require(minreal_tol > 0.0 && minreal_tol <= 1e-3, "OptimalInverseOptions::minreal_tol", minreal_tol,
          "0 < minreal_tol <= 1e-3");
}

InverseWeights ZouDevasiaWeights(const WeightOptions& options, int p) {
  options.Validate();
  Require(p >= 1, "ZouDevasiaWeights(p)", p, "p >= 1");
  const double a = options.r_zero_rad_per_ms, b = options.r_pole_rad_per_ms;
  // r_o = (1 - s^2/a^2)/(1 - s^2/b^2) = (b/a)^2 (s - a)(s + a)/((s - b)(s + b)).
  sim::Zpk r_o;
  r_o.zeros = {sim::Complex(-a, 0.0), sim::Complex(a, 0.0)};
  r_o.poles = {sim::Complex(-b, 0.0), sim::Complex(b, 0.0)};
  r_o.gain = (b / a) * (b / a);
  sim::Zpk q;
  q.zeros = r_o.poles;
  q.poles = r_o.zeros;
  q.gain = 1.0 / r_o.gain;
  const sim::StateSpace r1 = sim::ZpkToStateSpace(r_o), q1 = sim::ZpkToStateSpace(q);
  InverseWeights w;
  if (p == 1) {
    w.R_o = r1;
    w.Q = q1;
    return w;
  }
  auto replicate = [p](const sim::StateSpace& s) {
    const int n = s.NumStates();
    sim::StateSpace out;
    out.A = Eigen::MatrixXd::Zero(n * p, n * p);
    out.B = Eigen::MatrixXd::Zero(n * p, p);
    out.C = Eigen::MatrixXd::Zero(p, n * p);
    out.D = Eigen::MatrixXd::Zero(p, p);
    for (int i = 0; i < p; ++i) {
      out.A.block(i * n, i * n, n, n) = s.A;
      out.B.block(i * n, i, n, 1) = s.B;
      out.C.block(i, i * n, 1, n) = s.C;
      out.D(i, i) = s.D(0, 0);
    }
    return out;
  };
  w.R_o = replicate(r1);
  w.Q = replicate(q1);
  return w;
}

void CheckAssumption1(const sim::StateSpace& g, double axis_tol, const std::string& where) {
  RequireContinuousSquare(g, where);
  RequireNoAxisPoles(g, axis_tol, "Assumption 1 violated: G has a pole on the imaginary axis", where);
  const sim::ComplexVector zeros = sim::TransmissionZerosQz(g);
  for (const auto& z : zeros) {
    if (OnAxis(z, axis_tol)) {
      throw InputError("Assumption 1 violated: G has a zero on the imaginary axis", where, FormatComplex(z));
    }
  }
  // Invertibility (normal rank p): G(s0) nonsingular at one of two points away from the axis.
  double radius = 1.0;
  if (g.NumStates() > 0) radius += g.A.cwiseAbs().rowwise().sum().maxCoeff();
  const sim::Complex s1(0.7137 * radius, 0.9311 * radius), s2(-0.4219 * radius, 1.3571 * radius);
  bool invertible = false;
  double rcond_best = 0.0;
  for (const auto& s : {s1, s2}) {
    const Eigen::MatrixXcd gs = EvaluateAt(g, s);
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(gs);
    const auto& sv = svd.singularValues();
    const double rc = sv(0) > 0.0 ? sv(sv.size() - 1) / sv(0) : 0.0;
    rcond_best = std::max(rcond_best, rc);
    if (rc > 1e-12) invertible = true;
  }
  if (!invertible) {
    throw InputError("Assumption 1 violated: G is not invertible (normal rank < number of outputs)",
                     where, fmt::format("reciprocal condition {}", rcond_best));
  }
}

sim::StateSpace MinimalRealization(const sim::StateSpace& sys, double tol) {
  sim::Validate(sys, "MinimalRealization(sys)");
  Require(tol > 0.0 && tol < 1.0, "MinimalRealization(tol)", tol, "0 < tol < 1");
  const int n = sys.NumStates();
  if (n == 0) return sys;
  // Scaling: a diagonal state balancing, then B and C to unit norm (the transfer function is
  // G = (c_C c_B) C_s (sI - A_s)^-1 B_s + D), so that the rank decisions compare with ||A||.
  Eigen::MatrixXd A = sys.A, B = sys.B, C = sys.C;
  BalanceSystem(A, B, C);
  const double nb = B.norm(), nc = C.norm();
  if (nb == 0.0 || nc == 0.0) {
    sim::StateSpace out;
    out.A.resize(0, 0);
    out.B.resize(0, sys.NumInputs());
    out.C.resize(sys.NumOutputs(), 0);
    out.D = sys.D;
    out.ts_s = sys.ts_s;
    out.input_delay_samples = sys.input_delay_samples;
    return out;
  }
  B /= nb;
  C /= nc;
  const double abs_tol = tol * std::max(1.0, A.norm());
  const int kc = ControllableStaircase(A, B, C, abs_tol);
  Eigen::MatrixXd Ac = A.topLeftCorner(kc, kc), Bc = B.topRows(kc), Cc = C.leftCols(kc);
  // Observability: staircase of the dual (A^T, C^T, B^T).
  Eigen::MatrixXd Ad = Ac.transpose(), Bd = Cc.transpose(), Cd = Bc.transpose();
  const int ko = ControllableStaircase(Ad, Bd, Cd, abs_tol);
  sim::StateSpace out;
  out.A = Ad.topLeftCorner(ko, ko).transpose();
  out.B = Cd.leftCols(ko).transpose() * nb;
  out.C = Bd.topRows(ko).transpose() * nc;
  out.D = sys.D;
  out.ts_s = sys.ts_s;
  out.input_delay_samples = sys.input_delay_samples;
  return out;
}

sim::StateSpace InverseSystem(const sim::StateSpace& sys) {
  sim::Validate(sys, "InverseSystem(sys)");
  if (sys.NumInputs() != sys.NumOutputs()) {
    throw InputError("inverse needs a square model", "InverseSystem(sys)",
                     fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()));
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(sys.D);
  const auto& sv = svd.singularValues();
  const double rcond = (sv.size() > 0 && sv(0) > 0.0) ? sv(sv.size() - 1) / sv(0) : 0.0;
  if (!(rcond > 1e-12)) {
    throw InputError("state-space inverse needs an invertible D", "InverseSystem(sys).d",
                     fmt::format("reciprocal condition {}", rcond));
  }
  const Eigen::MatrixXd Dinv = sys.D.inverse();
  sim::StateSpace out;
  out.A = sys.A - sys.B * Dinv * sys.C;
  out.B = sys.B * Dinv;
  out.C = -Dinv * sys.C;
  out.D = Dinv;
  out.ts_s = sys.ts_s;
  return out;
}

double FourFoldSymmetryResidual(const sim::ComplexVector& poles) {
  if (poles.empty()) return 0.0;
  double res = 0.0;
  for (int mirror = 0; mirror < 2; ++mirror) {
    sim::ComplexVector image(poles.size());
    for (size_t i = 0; i < poles.size(); ++i) image[i] = mirror == 0 ? -poles[i] : std::conj(poles[i]);
    const std::vector<int> match = MatchNearest(poles, image);
    for (size_t i = 0; i < poles.size(); ++i) {
      res = std::max(res, std::abs(poles[i] - image[match[i]]) / std::max(1.0, std::abs(poles[i])));
    }
  }
  return res;
}

sim::StateSpace CheckOptimalInverseAssumptions(const sim::StateSpace& g, const InverseWeights& weights,
                                               double rho, const OptimalInverseOptions& options) {
  options.Validate();
  Require(std::isfinite(rho) && rho > 0.0, "weights.rho", rho, "rho > 0");
  CheckAssumption1(g, options.axis_tol, "G");
  const int p = g.NumOutputs();
  RequireContinuousSquare(weights.R_o, "weights.R_o");
  RequireContinuousSquare(weights.Q, "weights.Q");
  if (weights.R_o.NumOutputs() != p || weights.Q.NumOutputs() != p) {
    throw InputError("weights must be p x p with p the number of outputs of G", "weights",
                     fmt::format("p = {}, R_o {}x{}, Q {}x{}", p, weights.R_o.NumOutputs(),
                                 weights.R_o.NumInputs(), weights.Q.NumOutputs(), weights.Q.NumInputs()));
  }
  RequireNoAxisPoles(weights.R_o, options.axis_tol,
                     "Assumption 3 violated: R_o has a pole on the imaginary axis", "weights.R_o");
  RequireNoAxisPoles(weights.Q, options.axis_tol,
                     "Assumption 3 violated: Q has a pole on the imaginary axis", "weights.Q");
  const sim::StateSpace gqg = sim::Series(sim::Series(g, weights.Q), sim::ParaConjugate(g));  // G~ Q G
  sim::StateSpace r = weights.R_o;
  r.B *= rho;
  r.D *= rho;
  const sim::StateSpace g_rq = sim::Parallel(r, gqg);
  // Assumption 2 at w -> inf: G_rq(j inf) = D_rq must be symmetric positive definite (this is
  // also what makes G_opt proper and the state-space inverse exist, Remark 9).
  const Eigen::MatrixXd& D = g_rq.D;
  const double asym = (D - D.transpose()).norm() / std::max(1e-300, D.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> dsym(0.5 * (D + D.transpose()));
  const double dmin = dsym.eigenvalues()(0), dmax = dsym.eigenvalues()(p - 1);
  if (!(asym <= 1e-9) || !(dmin > 1e-12 * std::max(1.0, std::abs(dmax)))) {
    throw InputError(
        "Assumption 2 violated: G_rq(j inf) = D_R + D_G^T D_Q D_G is not symmetric positive definite "
        "(G_opt improper or G_rq singular at high frequency)",
        "weights", fmt::format("min eigenvalue {}, asymmetry {}", dmin, asym));
  }
  return g_rq;
}

OptimalInverse DesignOptimalInverse(const sim::StateSpace& g, const InverseWeights& weights,
                                    double rho, const OptimalInverseOptions& options) {
  OptimalInverse out;
  out.rho = rho;
  out.g_rq = CheckOptimalInverseAssumptions(g, weights, rho, options);
  const sim::StateSpace gq = sim::Series(weights.Q, sim::ParaConjugate(g));  // G~ Q
  const sim::StateSpace g_rq_inv = InverseSystem(out.g_rq);
  // Assumption 2 on the finite axis: no zero of G_rq (eigenvalue of the inverse's A) on it.
  for (const auto& z : sim::Poles(g_rq_inv)) {
    if (OnAxis(z, options.axis_tol)) {
      throw InputError("Assumption 2 violated: G_rq(jw) is singular on the imaginary axis", "weights",
                       fmt::format("zero of G_rq at {}", FormatComplex(z)));
    }
  }
  const sim::StateSpace full = sim::Series(gq, g_rq_inv);
  out.states_before_reduction = full.NumStates();
  out.g_opt = MinimalRealization(full, options.minreal_tol);
  out.poles = sim::Poles(out.g_opt);
  out.min_axis_distance = 1e300;
  for (const auto& pl : out.poles) {
    const double d = std::abs(pl.real()) / std::max(1.0, std::abs(pl));
    out.min_axis_distance = std::min(out.min_axis_distance, d);
    if (OnAxis(pl, options.axis_tol)) {
      throw InputError("Lemma 3 violated (Assumptions 1-3 do not hold): G_opt has a pole on the imaginary axis",
                       "G_opt", FormatComplex(pl));
    }
    if (pl.real() > 0.0) out.unstable_poles.push_back(pl);
  }
  if (out.poles.empty()) out.min_axis_distance = 0.0;
  out.symmetry_residual = FourFoldSymmetryResidual(out.poles);
  return out;
}

WeightDominance CompareWeights(const InverseWeights& weights, double rho, double low_rad_per_ms,
                               double high_rad_per_ms, double ratio) {
  sim::StateSpace r = weights.R_o;
  r.C *= rho;
  r.D *= rho;
  const Eigen::VectorXd grid = sim::LogSpace(1e-2, 1e4, 2000);  // rad/ms: 1.6 Hz .. 1.6 MHz
  auto ratio_at = [](const sim::StateSpace& num, const sim::StateSpace& den, double w_rad_per_ms) {
    const Eigen::VectorXd wv = Eigen::VectorXd::Constant(1, w_rad_per_ms);
    return std::abs(sim::FrequencyResponseSiso(num, wv)(0)) / std::abs(sim::FrequencyResponseSiso(den, wv)(0));
  };
  auto edge = [&](const sim::StateSpace& num, const sim::StateSpace& den) -> std::optional<double> {
    const std::vector<double> c = sim::MagnitudeCrossings(num, grid, ratio, &den);
    if (c.empty()) return std::nullopt;
    return c.front();
  };
  WeightDominance out;
  out.q_over_r_at_low = ratio_at(weights.Q, r, low_rad_per_ms);
  out.r_over_q_at_high = ratio_at(r, weights.Q, high_rad_per_ms);
  out.q_over_r_edge_rad_per_ms = edge(weights.Q, r);
  out.r_over_q_edge_rad_per_ms = edge(r, weights.Q);
  return out;
}

}  // namespace spm::design
