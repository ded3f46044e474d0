// The integral gain of a z loop by the gain-margin rule (feedback/integral_gain.h) on plants
// with closed-form stability limits: a pure delay g z^-d under C = K T z/(z - 1) has the
// characteristic polynomial z^d (z - 1) + K T g z, stable for K T g < 2 (d = 1: the pole
// 1 - K T g) and K T g < 1 (d = 2: z^2 - z + K T g, |z|^2 = K T g for complex roots). The
// classical gain margin on the FRF (a second algorithm) agrees with the rule's margin there.
#include <gtest/gtest.h>

#include <cmath>

#include "spm/design/feedback/integral_gain.h"

namespace spm::design {
namespace {

constexpr double kTs = 4e-5;   // s, the z-axis FRF's 25 kHz
constexpr double kGain = 0.8;  // g of the delay plant
// The bisection decides on eigenvalues of the closed loop, whose nilpotent block (delay states,
// the PID's difference state at z = 0) is a Jordan block: QR perturbs its eigenvalues by
// ~eps^(1/k), which moves the computed boundary by ~1e-8 relative (seen 1e-8).
constexpr double kBisectTol = 1e-7;
constexpr double kEigTol = 1e-8;
// ComputeMargins bisects the crossing to 1e-15 relative in frequency; the margin is a smooth
// function of it.
constexpr double kFrfTol = 1e-6;

sim::StateSpace DelayPlant(int d) {
  sim::StateSpace g;
  g.A.resize(0, 0);
  g.B.resize(0, 1);
  g.C.resize(1, 0);
  g.D = Eigen::MatrixXd::Constant(1, 1, kGain);
  g.ts_s = kTs;
  g.input_delay_samples = d;
  return g;
}

TEST(DesignIntegralGain, FindsTheStabilityLimitOfAOneSampleDelay) {
  const IntegralGainDesign d = DesignIntegralGain(DelayPlant(1));
  EXPECT_NEAR(d.ki_max_per_s, 2.0 / (kTs * kGain), kBisectTol * d.ki_max_per_s);
  EXPECT_NEAR(d.ki_per_s, d.ki_max_per_s * std::pow(10.0, -6.0 / 20.0), kBisectTol * d.ki_per_s);
  EXPECT_NEAR(d.gain_margin_db, 6.0, 1e-12);
  // The closed-loop pole 1 - K T g is tiny here; the Jordan block at 0 dominates the radius.
  EXPECT_LT(d.spectral_radius, 1.0);
}

TEST(DesignIntegralGain, FindsTheStabilityLimitOfATwoSampleDelayAndTheFrfAgrees) {
  IntegralGainOptions o;
  o.gain_margin_db = 10.0;
  const IntegralGainDesign d = DesignIntegralGain(DelayPlant(2), o);
  EXPECT_NEAR(d.ki_max_per_s, 1.0 / (kTs * kGain), kBisectTol * d.ki_max_per_s);
  // |z|^2 = K T g for the complex pair (K T g = 10^-0.5 > 1/4).
  EXPECT_NEAR(d.spectral_radius, std::sqrt(d.ki_per_s * kTs * kGain), kEigTol);
  ASSERT_TRUE(d.frf_gain_margin_db.has_value());
  EXPECT_NEAR(*d.frf_gain_margin_db, 10.0, kFrfTol);
  // L = K T g e^{-jwT} / (e^{jwT} - 1) has phase -pi/2 - 1.5 w T: -pi at w T = pi/3, where |L| = K T g.
  ASSERT_TRUE(d.frf_phase_crossover_hz.has_value());
  EXPECT_NEAR(*d.frf_phase_crossover_hz, 1.0 / (6.0 * kTs), 1e-6 / kTs);
}

TEST(DesignIntegralGain, RejectsAnUnstablePlantAndANegativeDcGain) {
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, 1.2);
  g.B = Eigen::MatrixXd::Ones(1, 1);
  g.C = Eigen::MatrixXd::Ones(1, 1);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = kTs;
  EXPECT_THROW(DesignIntegralGain(g), InputError);
  sim::StateSpace neg = DelayPlant(1);
  neg.D(0, 0) = -kGain;
  EXPECT_THROW(DesignIntegralGain(neg), InputError);
}

}  // namespace
}  // namespace spm::design
