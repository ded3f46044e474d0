// Tests of the phase-margin PID design (spm/design/repetitive/pid_design.h). The plant is a
// first-order lag with a two-sample delay, G(z) = (1 - a) z^-2 / (z - a), whose loop with the PID
// of eq. (14) has the closed form
//   L(z) = s [K_p + K_i T_s z/(z-1) + K_d (z-1)/(T_s z)] (1 - a) / (z^2 (z - a)),
// evaluated here on z = e^{j w T_s} directly (no state space): the margins below are found on
// that formula by a dense scan and bisection, and the closed loop's poles as the roots of
//   (z - 1) z^3 (z - a) + s (1 - a) [K_p (z - 1) z + K_i T_s z^2 + (K_d / T_s) (z - 1)^2].
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "spm/design/repetitive/pid_design.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/loop_margins.h"
#include "spm/sim/interconnect.h"

namespace spm::design {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = std::numbers::pi;

constexpr double kTs = 1e-4;              // 10 kHz, as the paper's PID
constexpr double kLagHz = 200.0;          // pole of the lag
constexpr int kDelaySamples = 2;
// The design stops at |PM - target| <= design_tol_deg (default 1e-3 deg); the closed-form PM
// below is located by bisection to 1e-12 in frequency, so the two agree to that tolerance.
constexpr double kPmTolDeg = 1e-3;
// Maximality: 0.1 % more gain must break a constraint (PM falls by ~0.03 deg per 0.1 %).
constexpr double kLargerFactor = 1.001;

double LagPole() { return std::exp(-2.0 * kPi * kLagHz * kTs); }

sim::StateSpace LagPlant() {
  const double a = LagPole();
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, a);
  g.B = Eigen::MatrixXd::Constant(1, 1, 1.0 - a);
  g.C = Eigen::MatrixXd::Constant(1, 1, 1.0);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = kTs;
  g.input_delay_samples = kDelaySamples;
  return sim::AppendDelayStates(g);
}

Complex LoopClosedForm(const PidOptions& p, double f_hz) {
  const double a = LagPole();
  const Complex z = std::polar(1.0, 2.0 * kPi * f_hz * kTs);
  const Complex c = p.kp + p.ki_per_s * kTs * z / (z - 1.0) + p.kd_s * (z - 1.0) / (kTs * z);
  return c * (1.0 - a) / (z * z * (z - a));
}

/// Phase margin of the closed form: every |L| = 1 crossing of a 20000-point log scan from 1 Hz to
/// Nyquist, bisected in log f; the smallest 180 + arg L (wrapped to (-180, 180]). NaN when none.
double ClosedFormPhaseMarginDeg(const PidOptions& p) {
  const int n = 20000;
  const double lo = std::log10(1.0), hi = std::log10(0.5 / kTs);
  auto excess = [&](double x) { return std::abs(LoopClosedForm(p, std::pow(10.0, x))) - 1.0; };
  double pm = std::nan("");
  double x0 = lo, e0 = excess(lo);
  for (int k = 1; k <= n; ++k) {
    const double x1 = lo + (hi - lo) * k / n, e1 = excess(x1);
    if ((e0 > 0.0) != (e1 > 0.0)) {
      double a = x0, b = x1;
      for (int it = 0; it < 100 && b - a > 1e-13; ++it) {
        const double m = 0.5 * (a + b);
        ((excess(m) > 0.0) == (e0 > 0.0) ? a : b) = m;
      }
      const double arg_deg = std::arg(LoopClosedForm(p, std::pow(10.0, 0.5 * (a + b)))) * 180.0 / kPi;
      const double m_deg = std::remainder(180.0 + arg_deg, 360.0);
      pm = std::isnan(pm) ? m_deg : std::min(pm, m_deg);
    }
    x0 = x1;
    e0 = e1;
  }
  return pm;
}

/// Largest |root| of the closed loop's characteristic polynomial (companion matrix).
double ClosedFormSpectralRadius(const PidOptions& p) {
  const double a = LagPole(), g = 1.0 - a;
  // (z - 1) z^3 (z - a) = z^5 - (1 + a) z^4 + a z^3; controller numerator times g.
  Eigen::VectorXd c = Eigen::VectorXd::Zero(6);  // c(k): coefficient of z^k
  c(5) = 1.0;
  c(4) = -(1.0 + a);
  c(3) = a;
  const double kd = p.kd_s / kTs;
  c(2) += g * (p.kp + p.ki_per_s * kTs + kd);
  c(1) += g * (-p.kp - 2.0 * kd);
  c(0) += g * kd;
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(5, 5);
  for (int k = 0; k < 5; ++k) comp(0, k) = -c(4 - k);
  for (int k = 1; k < 5; ++k) comp(k, k - 1) = 1.0;
  return comp.eigenvalues().cwiseAbs().maxCoeff();
}

PidOptions Shape() {
  PidOptions p;
  p.kp = 1.0;
  p.ki_per_s = 500.0;
  p.kd_s = 1e-5;
  p.sample_time_s = kTs;
  return p;
}

Eigen::VectorXd Grid() { return sim::LogSpace(1.0, 0.5 / kTs, 4000); }

// On this plant and shape PM = 58.4 deg where GM = 6 dB: a 65 deg target is the active limit.
TEST(PidDesign, TheDesignedLoopHasTheTargetPhaseMarginOnTheClosedForm) {
  PidDesignOptions o;
  o.design = PidDesignMethod::kPhaseMargin;
  o.target_phase_margin_deg = 65.0;
  o.min_gain_margin_db = 6.0;
  const PidDesign d = DesignPidForPhaseMargin(LagPlant(), Shape(), o, Grid());
  ASSERT_TRUE(d.feasible) << d.solver.message;
  EXPECT_TRUE(d.solver.Ok()) << d.solver.native_name << " " << d.solver.message;
  EXPECT_EQ(d.limit, PidDesignLimit::kPhaseMargin);
  EXPECT_TRUE(d.target_reached);
  // The gains keep the shape of [pid]: K_i / K_p and K_d / K_p as given.
  EXPECT_NEAR(d.pid.ki_per_s / d.pid.kp, 500.0, 1e-9 * 500.0);
  EXPECT_NEAR(d.pid.kd_s / d.pid.kp, 1e-5, 1e-9 * 1e-5);
  EXPECT_NEAR(ClosedFormPhaseMarginDeg(d.pid), 65.0, kPmTolDeg);
  // sim::LoopMarginsOfModel on a loop built here (not the design's) agrees.
  const sim::LoopMargins m = sim::LoopMarginsOfModel(sim::Series(PidToStateSpace(d.pid), LagPlant()), Grid());
  ASSERT_TRUE(m.phase_margin_deg.has_value());
  EXPECT_NEAR(*m.phase_margin_deg, 65.0, kPmTolDeg);
  ASSERT_TRUE(m.gain_margin_db.has_value());
  EXPECT_GE(*m.gain_margin_db, 6.0);
  EXPECT_LT(ClosedFormSpectralRadius(d.pid), 1.0);
  EXPECT_NEAR(d.spectral_radius, ClosedFormSpectralRadius(d.pid), 1e-9);
}

TEST(PidDesign, ASlightlyLargerGainNoLongerMeetsThePhaseMargin) {
  PidDesignOptions o;
  o.design = PidDesignMethod::kPhaseMargin;
  o.target_phase_margin_deg = 65.0;
  const PidDesign d = DesignPidForPhaseMargin(LagPlant(), Shape(), o, Grid());
  ASSERT_TRUE(d.feasible);
  PidOptions larger = d.pid;
  larger.kp *= kLargerFactor;
  larger.ki_per_s *= kLargerFactor;
  larger.kd_s *= kLargerFactor;
  EXPECT_LT(ClosedFormPhaseMarginDeg(larger), 65.0 - kPmTolDeg);
}

TEST(PidDesign, AGainMarginFloorAboveWhatThePhaseTargetLeavesBecomesTheLimit) {
  PidDesignOptions o;
  o.design = PidDesignMethod::kPhaseMargin;
  o.target_phase_margin_deg = 20.0;
  o.min_gain_margin_db = 12.0;
  const PidDesign d = DesignPidForPhaseMargin(LagPlant(), Shape(), o, Grid());
  ASSERT_TRUE(d.feasible);
  EXPECT_EQ(d.limit, PidDesignLimit::kGainMargin);
  EXPECT_FALSE(d.target_reached);
  ASSERT_TRUE(d.margins.gain_margin_db.has_value());
  EXPECT_NEAR(*d.margins.gain_margin_db, 12.0, 1e-3);
  EXPECT_GT(ClosedFormPhaseMarginDeg(d.pid), 20.0);
}

TEST(PidDesign, AnUnreachableTargetIsReportedInfeasibleWithTheBestMarginSeen) {
  // An integral-only shape: PM = 90 deg - the plant's lag at the crossover, which is at least
  // 1 Hz (the grid's lowest frequency): the closed form gives PM < 89.9 deg there already, and
  // faster crossovers have less.
  PidOptions shape;
  shape.kp = 0.0;
  shape.ki_per_s = 1.0;
  shape.kd_s = 0.0;
  shape.sample_time_s = kTs;
  const double lag_at_1hz_deg = -std::arg(LoopClosedForm(shape, 1.0)) * 180.0 / kPi - 90.0;
  ASSERT_GT(lag_at_1hz_deg, 0.1);
  PidDesignOptions o;
  o.design = PidDesignMethod::kPhaseMargin;
  o.target_phase_margin_deg = 89.9;
  const PidDesign d = DesignPidForPhaseMargin(LagPlant(), shape, o, Grid());
  EXPECT_FALSE(d.feasible);
  EXPECT_EQ(d.solver.status, sim::SolverStatus::kInfeasible);
  EXPECT_NE(d.solver.message.find("phase margin >= 89.9 deg"), std::string::npos) << d.solver.message;
  EXPECT_LT(d.best_phase_margin_deg, 89.9);
  EXPECT_GT(d.best_phase_margin_deg, 89.0);
}

TEST(PidDesign, BadOptionsAndAllZeroGainsAreInputErrors) {
  PidDesignOptions o;
  o.target_phase_margin_deg = 95.0;
  EXPECT_THROW(DesignPidForPhaseMargin(LagPlant(), Shape(), o, Grid()), InputError);
  PidOptions zero = Shape();
  zero.kp = zero.ki_per_s = zero.kd_s = 0.0;
  EXPECT_THROW(DesignPidForPhaseMargin(LagPlant(), zero, PidDesignOptions{}, Grid()), InputError);
}

}  // namespace
}  // namespace spm::design
