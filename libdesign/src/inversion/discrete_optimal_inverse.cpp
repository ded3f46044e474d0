#include "spm/design/inversion/discrete_optimal_inverse.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "spm/design/inversion/root_locus.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

// A is singular (a pole at z = 0) below this reciprocal condition number (as InverseSystem's D).
constexpr double kSingularRcond = 1e-12;
// Points and lowest frequency (times pi / h) of the grid on which the weights are compared.
constexpr int kWeightGridPoints = 2000;
constexpr double kWeightGridLowFraction = 1e-4;

std::string FormatZ(const sim::Complex& z) {
  return fmt::format("z = {}{:+}i (|z| = {})", z.real(), z.imag(), std::abs(z));
}

bool OnCircle(const sim::Complex& z, double tol) { return !(std::abs(std::abs(z) - 1.0) > tol); }

void RequireDiscreteSiso(const sim::StateSpace& sys, const std::string& where) {
  sim::Validate(sys, where);
  Require(sys.IsDiscrete(), where + ".ts_s", sys.ts_s, "a discrete model (ts_s > 0)");
  Require(sys.NumInputs() == 1 && sys.NumOutputs() == 1, where, fmt::format("{}x{}", sys.NumOutputs(), sys.NumInputs()),
          "SISO model");
}

/// max_w |d(w) - c(w)| / |c(w)| over `omega` of two SISO models (one discrete, one continuous).
double MaxRelativeDeviation(const sim::StateSpace& d, const sim::StateSpace& c, const Eigen::VectorXd& omega) {
  const Eigen::VectorXcd fd = sim::FrequencyResponseSiso(d, omega);
  const Eigen::VectorXcd fc = sim::FrequencyResponseSiso(c, omega);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < omega.size(); ++i) worst = std::max(worst, std::abs(fd(i) - fc(i)) / std::abs(fc(i)));
  return worst;
}

/// Largest distance of each point of P from its mirror images conj(p) and 1 / conj(p) in P (each
/// matched once), relative to max(1, |p|): 0 for the symmetric pole set of a discrete G_opt.
double CircleSymmetryResidual(const sim::ComplexVector& poles) {
  double res = 0.0;
  for (int mirror = 0; mirror < 2; ++mirror) {
    sim::ComplexVector image(poles.size());
    for (size_t i = 0; i < poles.size(); ++i) {
      image[i] = mirror == 0 ? std::conj(poles[i]) : 1.0 / std::conj(poles[i]);
    }
    const std::vector<int> match = MatchNearest(poles, image);
    for (size_t i = 0; i < poles.size(); ++i) {
      res = std::max(res, std::abs(poles[i] - image[match[i]]) / std::max(1.0, std::abs(poles[i])));
    }
  }
  return res;
}

/// G_1 of G = G_1 z^-n_d, checked: discrete SISO, A invertible, no zero on the unit circle.
sim::StateSpace DelayFreePart(const sim::StateSpace& g, double circle_tol) {
  RequireDiscreteSiso(g, "G");
  sim::StateSpace g1 = g;
  g1.input_delay_samples = 0;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(g1.A);
  const double rcond = g1.A.size() == 0 ? 1.0 : (lu.isInvertible() ? lu.rcond() : 0.0);
  if (!(rcond > kSingularRcond)) {
    throw InputError("G_1 has a pole at z = 0 (A singular): G~(z) = G^T(1/z) has no state-space form", "G.a",
                     fmt::format("reciprocal condition {}", rcond));
  }
  for (const auto& z : sim::TransmissionZeros(g1)) {
    if (OnCircle(z, circle_tol)) {
      throw InputError("Assumption 1 violated: G_1 has a zero on the unit circle", "G", FormatZ(z));
    }
  }
  return g1;
}

}  // namespace

sim::StateSpace DiscreteParaConjugate(const sim::StateSpace& sys) {
  sim::Validate(sys, "DiscreteParaConjugate(sys)");
  Require(sys.IsDiscrete(), "DiscreteParaConjugate(sys).ts_s", sys.ts_s, "a discrete model (ts_s > 0)");
  Require(sys.input_delay_samples == 0, "DiscreteParaConjugate(sys).input_delay_samples", sys.input_delay_samples,
          "no input delay (split it off first)");
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(sys.A);
  if (sys.A.size() > 0 && !(lu.isInvertible() && lu.rcond() > kSingularRcond)) {
    throw InputError("A is singular (a pole at z = 0): G^T(1/z) has no state-space form",
                     "DiscreteParaConjugate(sys).a", fmt::format("reciprocal condition {}", lu.rcond()));
  }
  const Eigen::MatrixXd a_inv_t = sys.A.size() > 0 ? Eigen::MatrixXd(lu.inverse().transpose()) : sys.A;
  sim::StateSpace out;
  out.A = a_inv_t;
  out.B = -a_inv_t * sys.C.transpose();
  out.C = sys.B.transpose() * a_inv_t;
  out.D = sys.D.transpose() - sys.B.transpose() * a_inv_t * sys.C.transpose();
  out.ts_s = sys.ts_s;
  return out;
}

DiscreteWeights DiscreteZouDevasiaWeights(const WeightOptions& options, double h) {
  options.Validate();
  Require(std::isfinite(h) && h > 0.0, "DiscreteZouDevasiaWeights(h)", h, "sample time h > 0");
  const double a = options.r_zero_rad_per_ms, b = options.r_pole_rad_per_ms;
  // K = (cosh bh - 1) / (cosh ah - 1) as sinh^2(bh / 2) / sinh^2(ah / 2): no cancellation for small h.
  const double k = std::pow(std::sinh(0.5 * b * h) / std::sinh(0.5 * a * h), 2);
  const std::vector<sim::Complex> zeros = {std::exp(a * h), std::exp(-a * h)};
  const std::vector<sim::Complex> poles = {std::exp(b * h), std::exp(-b * h)};
  DiscreteWeights out;
  out.weights.R_o = sim::ZpkToStateSpace(sim::Zpk{zeros, poles, k, h});
  out.weights.Q = sim::ZpkToStateSpace(sim::Zpk{poles, zeros, 1.0 / k, h});
  const InverseWeights continuous = ZouDevasiaWeights(options);
  out.nyquist_rad_per_ms = std::numbers::pi / h;
  const Eigen::VectorXd omega =
      sim::LogSpace(kWeightGridLowFraction * out.nyquist_rad_per_ms, out.nyquist_rad_per_ms, kWeightGridPoints);
  out.max_r_o_deviation = MaxRelativeDeviation(out.weights.R_o, continuous.R_o, omega);
  out.max_q_deviation = MaxRelativeDeviation(out.weights.Q, continuous.Q, omega);
  return out;
}

DiscreteOptimalInverse DesignDiscreteOptimalInverse(const sim::StateSpace& g, const InverseWeights& weights,
                                                    double rho, const OptimalInverseOptions& options) {
  options.Validate();
  Require(std::isfinite(rho) && rho > 0.0, "weights.rho", rho, "rho > 0");
  DiscreteOptimalInverse out;
  out.rho = rho;
  out.delay_samples = g.input_delay_samples;
  out.g1 = DelayFreePart(g, options.axis_tol);
  RequireDiscreteSiso(weights.R_o, "weights.R_o");
  RequireDiscreteSiso(weights.Q, "weights.Q");
  Require(weights.R_o.ts_s == g.ts_s && weights.Q.ts_s == g.ts_s, "weights.ts_s", weights.R_o.ts_s,
          "the weights at the model's sample time");
  const sim::StateSpace g1_t = DiscreteParaConjugate(out.g1);
  sim::StateSpace r = weights.R_o;
  r.B *= rho;
  r.D *= rho;
  out.g_rq = sim::Parallel(r, sim::Series(sim::Series(out.g1, weights.Q), g1_t));  // rho R_o + G~ Q G
  Require(out.g_rq.D(0, 0) > 0.0, "weights", out.g_rq.D(0, 0), "G_rq(z = inf) > 0 (Assumption 2 at z = inf)");
  const sim::StateSpace full = sim::Series(sim::Series(weights.Q, g1_t), InverseSystem(out.g_rq));
  out.states_before_reduction = full.NumStates();
  out.g1_opt = MinimalRealization(full, options.minreal_tol);
  out.poles = sim::Poles(out.g1_opt);
  out.min_circle_distance = out.poles.empty() ? 0.0 : 1e300;
  for (const auto& p : out.poles) {
    out.min_circle_distance = std::min(out.min_circle_distance, std::abs(std::abs(p) - 1.0));
    if (OnCircle(p, options.axis_tol)) {
      throw InputError("Lemma 3 violated: G_opt has a pole on the unit circle", "G_opt", FormatZ(p));
    }
    if (std::abs(p) > 1.0) out.unstable_poles.push_back(p);
  }
  out.symmetry_residual = CircleSymmetryResidual(out.poles);
  return out;
}

DiscretePreviewFilter MakeDiscretePreviewFilter(const StableUnstableSplit& split, int delay_samples,
                                                int preview_samples) {
  Require(split.stable.NumInputs() == 1 && split.stable.NumOutputs() == 1, "split", split.stable.NumInputs(),
          "SISO split");
  Require(delay_samples >= 0, "delay_samples", delay_samples, "n_d >= 0");
  Require(preview_samples >= delay_samples, "preview_samples", preview_samples,
          "preview_samples >= n_d = " + std::to_string(delay_samples));
  DiscretePreviewFilter out;
  out.causal = split.stable;
  out.delay_samples = delay_samples;
  out.preview_samples = preview_samples;
  const int n_u = split.unstable.NumStates();
  if (n_u == 0) {
    out.taps.assign(preview_samples - delay_samples + 1, 0.0);
    return out;
  }
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(split.unstable.A);
  Eigen::MatrixXd v = lu.solve(split.unstable.B);  // A_u^-1 B_u
  for (int j = 0; j <= preview_samples - delay_samples; ++j) {
    out.taps.push_back(-(split.unstable.C * v)(0, 0));
    v = lu.solve(v);
  }
  return out;
}

DiscretePreviewFir FoldDelayIntoTaps(const DiscretePreviewFilter& filter) {
  const sim::StateSpace& gs = filter.causal;
  Require(gs.NumInputs() == 1 && gs.NumOutputs() == 1, "DiscretePreviewFilter::causal", gs.NumInputs(),
          "SISO causal part");
  const int n_d = filter.delay_samples;
  Require(n_d >= 0 && filter.taps.size() == static_cast<size_t>(filter.preview_samples - n_d + 1),
          "DiscretePreviewFilter::taps", filter.taps.size(), "preview_samples - delay_samples + 1 taps");
  DiscretePreviewFir out;
  out.causal = gs;
  out.causal.input_delay_samples = 0;
  out.taps.assign(filter.preview_samples + 1, 0.0);
  for (size_t j = 0; j < filter.taps.size(); ++j) out.taps[n_d + j] = filter.taps[j];
  if (n_d == 0) return out;
  out.taps[n_d] += gs.D(0, 0);
  Eigen::MatrixXd c_pow = gs.C;  // C A^{n_d-1-i}, from i = n_d - 1 down to 0
  for (int i = n_d - 1; i >= 0; --i) {
    const double markov = (c_pow * gs.B)(0, 0);
    if (i == 0) {
      out.causal.D(0, 0) = markov;
    } else {
      out.taps[i] += markov;
    }
    c_pow = c_pow * gs.A;
  }
  out.causal.C = c_pow;  // C A^{n_d}
  return out;
}

}  // namespace spm::design
