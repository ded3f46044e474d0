#include "spm/design/feedback/rc_predicted_radius.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spm/design/repetitive/rc_newton_step.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

using sim::Complex;

constexpr double kPi = std::numbers::pi;
// Fewest points of the prediction grid on [0, pi] (short periods: a coarse grid would miss
// the maximum of |F| between its points; the walk of step 2 corrects a near miss).
constexpr int kMinPredictionGrid = 2048;
// Newton on Phi: at most kMaxNewtonIterations steps, each by TakeRcNewtonStep (the step and
// stop rule of ExactStability's refinement).
constexpr int kMaxNewtonIterations = 50;
// The walk along the roots stops after kMaxWalkSteps moves; a neighbour's Newton root is the
// same root when it lies within kSameRootSpacing root spacings (2 pi |z| / D) of it.
constexpr int kMaxWalkSteps = 1000;
constexpr double kSameRootSpacing = 0.25;
// Newton next to a pole lambda of T starts at lambda (1 + kPoleStartOffset) (Phi is infinite at
// lambda itself).
constexpr double kPoleStartOffset = 1e-9;

// T discrete SISO with its input delay appended as states (the form ExactStability counts).
sim::StateSpace DelayFreeT(const sim::StateSpace& T) {
  return T.input_delay_samples > 0 ? sim::AppendDelayStates(T) : T;
}

// Phi(z) = z^D (z + b) - a (1 - k z^m2 T(z)) and Phi'(z), T and T' from a dense LU of zI - A.
class CharacteristicAt {
 public:
  CharacteristicAt(const sim::StateSpace& T, const RcParameters& rc)
      : A_(T.A.cast<Complex>()), B_(T.B.col(0).cast<Complex>()), C_(T.C.row(0).cast<Complex>()), d_t_(T.D(0, 0)),
        a_(rc.q.a), b_(rc.q.b), k_(rc.krc), m2_(rc.m2), d_(rc.samples_per_period - rc.m1) {}

  int D() const { return d_; }
  long evaluations = 0;

  // Returns Phi(z); *dphi = Phi'(z).
  Complex At(Complex z, Complex* dphi) {
    ++evaluations;
    Complex t = d_t_, tp = 0.0;
    const Eigen::Index n = A_.rows();
    if (n > 0) {
      const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(z * Eigen::MatrixXcd::Identity(n, n) - A_);
      const Eigen::VectorXcd x = lu.solve(B_);
      t += (C_ * x).value();
      tp = -(C_ * lu.solve(x)).value();
    }
    const Complex zd = std::polar(std::pow(std::abs(z), d_), d_ * std::arg(z));
    const Complex zm2 = std::polar(std::pow(std::abs(z), m2_), m2_ * std::arg(z));
    const Complex lead = 1.0 - k_ * zm2 * t;                            // 1 - k z^m2 T
    const Complex dlead = -k_ * (m2_ > 0 ? double(m2_) * zm2 / z * t : Complex(0.0)) - k_ * zm2 * tp;
    *dphi = double(d_) * zd / z * (z + b_) + zd - a_ * dlead;
    return zd * (z + b_) - a_ * lead;
  }

 private:
  Eigen::MatrixXcd A_;
  Eigen::VectorXcd B_;
  Eigen::RowVectorXcd C_;
  double d_t_, a_, b_, k_;
  int m2_, d_;
};

// Newton on Phi from z, steps capped at |z| / (D + 1); with `pole` (a pole lambda of T, where
// Phi is infinite) on (z - lambda) Phi instead, whose zeros are Phi's: the start z = lambda is
// then allowed. True with *root (Im >= 0) on convergence.
bool NewtonRoot(CharacteristicAt& phi, Complex z, Complex* root, const Complex* pole = nullptr) {
  const double max_step = std::abs(z) / (phi.D() + 1.0);
  double last_step = std::numeric_limits<double>::infinity();
  for (int it = 0; it < kMaxNewtonIterations; ++it) {
    Complex df;
    Complex f = phi.At(z, &df);
    if (pole) {
      df = df * (z - *pole) + f;
      f *= z - *pole;
    }
    const RcNewtonStep taken = TakeRcNewtonStep(f, df, max_step, last_step, z);
    if (taken == RcNewtonStep::kFailed) return false;
    if (taken == RcNewtonStep::kConverged) {
      *root = z.imag() < 0.0 ? std::conj(z) : z;
      return true;
    }
  }
  return false;
}

// Step 1: the start z0 near the largest root, from the maximum of |F| = |Q (1 - k z^m2 T)| on the
// unit circle.
Complex PredictedDominantRoot(const sim::StateSpace& T, const RcParameters& rc) {
  const int d = rc.samples_per_period - rc.m1;
  const int points = std::max(kMinPredictionGrid, d + rc.m2 + T.NumStates() + 2);
  const Eigen::VectorXd omega = NyquistGrid(rc.q.sample_time_s, points);
  const Eigen::VectorXcd t = sim::FrequencyResponseSiso(T, omega);
  const Eigen::VectorXcd q = QFilterResponse(rc.q, omega);
  Eigen::Index best = 0;
  Complex f_best = 0.0;
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const double theta = omega(i) * rc.q.sample_time_s;
    const Complex f = q(i) * (1.0 - rc.krc * std::polar(1.0, rc.m2 * theta) * t(i));
    if (i == 0 || std::norm(f) > std::norm(f_best)) {
      best = i;
      f_best = f;
    }
  }
  const double theta_star = omega(best) * rc.q.sample_time_s;
  const double turns = std::round((d * theta_star - std::arg(f_best)) / (2.0 * kPi));
  const double theta0 = (std::arg(f_best) + 2.0 * kPi * turns) / d;
  return std::polar(std::pow(std::abs(f_best), 1.0 / d), theta0);
}

// Step 2: the root from z0, then the walk to larger neighbours. False when Newton fails at z0.
bool DominantRootByWalk(CharacteristicAt& phi, Complex z0, Complex* root) {
  Complex z;
  if (!NewtonRoot(phi, z0, &z)) return false;
  for (int step = 0; step < kMaxWalkSteps; ++step) {
    const double spacing = 2.0 * kPi * std::abs(z) / phi.D();
    Complex next = z;
    for (const double dir : {1.0, -1.0}) {
      Complex cand;
      if (!NewtonRoot(phi, z * std::polar(1.0, dir * 2.0 * kPi / phi.D()), &cand)) continue;
      if (std::abs(cand - z) > kSameRootSpacing * spacing && std::abs(cand) > std::abs(next)) next = cand;
    }
    if (next == z) break;
    z = next;
  }
  *root = z;
  return true;
}

// The roots of Phi next to the poles of T (Im >= 0) with a modulus above `above`: a lightly
// damped pole lambda of T keeps a loop pole within ~|residue| of it, which for moderate D can
// lie outside the curve |z| ~ |F|^{1/D}. Newton on (z - lambda) Phi from z = lambda (1 + eps).
void LargerRootsNearPolesOfT(CharacteristicAt& phi, const sim::StateSpace& T, Complex* best) {
  if (T.NumStates() == 0) return;
  const Eigen::VectorXcd poles = Eigen::EigenSolver<Eigen::MatrixXd>(T.A, false).eigenvalues();
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    const Complex lambda = poles(i);
    if (lambda.imag() < 0.0 || !(std::abs(lambda) > std::abs(*best))) continue;
    Complex root;
    const Complex start = lambda * (1.0 + kPoleStartOffset);
    if (NewtonRoot(phi, start, &root, &lambda) && std::abs(root) > std::abs(*best)) *best = root;
  }
}

// Step 3: the certificate of ExactStability's refinement around |root|; fills the radius fields.
bool CertifyRadius(const sim::StateSpace& T, const RcParameters& rc, const RcStabilityOptions& options,
                   const Complex& root, RcStability& out) {
  const double rz = std::abs(root);
  const double r_plus = rz * (1.0 + options.radius_rel_tol), r_minus = rz * (1.0 - options.radius_rel_tol);
  if (!(r_minus > std::abs(rc.q.b))) return false;
  const RcStability cp = CountOutsideRadius(T, rc, r_plus, options);
  out.evaluations += cp.evaluations;
  if (!(cp.decided && cp.unstable_poles == 0)) return false;
  const RcStability cm = CountOutsideRadius(T, rc, r_minus, options);
  out.evaluations += cm.evaluations;
  if (!(!cm.decided || cm.unstable_poles > 0)) return false;
  out.spectral_radius = rz;
  out.radius_lo = r_minus;
  out.radius_hi = r_plus;
  out.dominant_pole = root;
  out.newton_converged = true;
  out.dominant_freq_hz = std::arg(root) / (2.0 * kPi * rc.q.sample_time_s);
  return true;
}

}  // namespace

RcStability CountOutsideRadius(const sim::StateSpace& T_in, const RcParameters& rc, double r,
                               const RcStabilityOptions& options) {
  rc.Validate();
  Require(std::isfinite(r) && r > std::abs(rc.q.b), "CountOutsideRadius(r)", r,
          fmt::format("r > |b| = {} (the scaled Q a low-pass)", std::abs(rc.q.b)));
  const sim::StateSpace T = DelayFreeT(T_in);
  const int d = rc.samples_per_period - rc.m1;
  RcParameters scaled = rc;
  scaled.q.b = rc.q.b / r;
  scaled.q.a = std::copysign(1.0 + scaled.q.b, rc.q.a);
  const double c = rc.q.a * std::pow(r, -(d + 1.0)) / scaled.q.a;
  Require(std::isfinite(c), "CountOutsideRadius(r)", r, "a^-1 r^-(D+1) finite");
  sim::StateSpace t_scaled = T;
  t_scaled.A = T.A / r;
  t_scaled.B = T.B * (c * std::pow(r, rc.m2) / r);
  t_scaled.D = T.D * (c * std::pow(r, rc.m2));
  sim::StateSpace delay = sim::StaticGain(Eigen::MatrixXd::Constant(1, 1, (1.0 - c) / rc.krc), T.ts_s);
  delay.input_delay_samples = rc.m2;
  RcStabilityOptions count = options;
  count.compute_radius = false;
  return ExactStability(sim::Parallel(t_scaled, delay), scaled, count);
}

RcStability ExactStabilityFromPrediction(const sim::StateSpace& T_in, const RcParameters& rc,
                                         const RcStabilityOptions& options) {
  RcStabilityOptions count_only = options;
  count_only.compute_radius = false;
  RcStability out = ExactStability(T_in, rc, count_only);  // checks every input
  if (!options.compute_radius) return out;
  if (out.decided && out.stable) {
    const sim::StateSpace T = DelayFreeT(T_in);
    CharacteristicAt phi(T, rc);
    Complex root;
    const bool found = DominantRootByWalk(phi, PredictedDominantRoot(T, rc), &root);
    if (found) LargerRootsNearPolesOfT(phi, T, &root);
    out.evaluations += phi.evaluations;
    if (found && CertifyRadius(T, rc, options, root, out)) return out;
  }
  return ExactStability(T_in, rc, options);
}

}  // namespace spm::design
