// Surrogate of the NPXY100A x-axis, D(z) of eq. (1) and the calibration against the paper's facts
// (Braker & Pao Sec. II, III-B/C, Table I).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/design/afm_surrogate.h"
#include "spm/design/observer.h"
#include "spm/design/setpoint_tracking.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::design {
namespace {

using sim::Complex;
constexpr double kTs = 4e-5;
// Poles of a ZOH model are exp(s ts) exactly; the realization's eigenvalues to ~1e-12.
constexpr double kPoleTol = 1e-9;
// Settling is interpolated between samples; NLopt stops at 1e-8 squared relative mismatch.
constexpr double kCalibratedSettlingRelTol = 1e-3;

TEST(AfmSurrogate, HasTwelveStatesTheDcGainAndThePolesExpOfTheContinuousOnes) {
  StageSurrogateParams p;
  const sim::StateSpace g = BuildStageSurrogate(p);
  EXPECT_EQ(g.NumStates(), 12);
  EXPECT_EQ(g.input_delay_samples, 9);
  EXPECT_DOUBLE_EQ(g.ts_s, kTs);
  EXPECT_NEAR(sim::DcGain(g)(0, 0), p.dc_gain_um_per_v, 1e-9 * p.dc_gain_um_per_v);
  sim::ComplexVector expected;
  for (size_t i = 0; i < p.mode_freq_hz.size(); ++i) {
    const double w = 2 * std::numbers::pi * p.mode_freq_hz[i], z = p.mode_damping[i];
    const Complex s(-z * w, w * std::sqrt(1 - z * z));
    expected.push_back(std::exp(s * kTs));
    expected.push_back(std::exp(std::conj(s) * kTs));
  }
  expected.push_back(std::exp(-2 * std::numbers::pi * p.real_pole_hz * kTs));
  expected.push_back(std::exp(-2 * std::numbers::pi * p.rolloff_pole_hz * kTs));
  EXPECT_TRUE(test::CompareComplexSets(sim::Poles(g), expected, kPoleTol));
}

TEST(AfmSurrogate, RejectsMismatchedDampingListsAndUnknownParameterNames) {
  StageSurrogateParams p;
  p.mode_damping.pop_back();
  EXPECT_THROW(BuildStageSurrogate(p), InputError);
  StageSurrogateParams q;
  EXPECT_THROW(SurrogateParameter(q, "mode_freq_hz.9"), InputError);
  EXPECT_THROW(SurrogateParameter(q, "no_such"), InputError);
  SurrogateParameter(q, "mode_freq_hz.1") = 1100.0;
  EXPECT_EQ(q.mode_freq_hz[1], 1100.0);
}

TEST(AfmSurrogate, HinfControllerOfEquationOneHasItsPublishedPolesAndZeros) {
  const sim::StateSpace d = HinfController(kTs);
  // (z + 0.7072)(z - 0.7899)(z - 1)(z^2 - 1.882 z + 0.9019): the quadratic's roots by formula.
  const double b = -1.882, c = 0.9019;
  const Complex disc = std::sqrt(Complex(b * b - 4 * c, 0));
  EXPECT_TRUE(test::CompareComplexSets(sim::Poles(d),
                                       {Complex(-0.7072, 0), Complex(0.7899, 0), Complex(1, 0), (-b + disc) / 2.0,
                                        (-b - disc) / 2.0},
                                       1e-9));
  // D(-1) = 0 (zero at z = -1); the high-frequency gain 0.74736 (equal degrees).
  const Eigen::VectorXcd nyq = sim::FrequencyResponseSiso(d, Eigen::VectorXd::Constant(1, std::numbers::pi / kTs));
  EXPECT_LT(std::abs(nyq(0)), 1e-9);
  EXPECT_NEAR(d.D(0, 0), 0.74736, 1e-12);
}

TEST(AfmSurrogate, CalibrationMeetsAReachableSettlingTargetAndTheSlewThreshold) {
  SurrogateCalibrationOptions o;
  o.free = {"real_pole_hz"};
  o.lower = {50.0};
  o.upper = {400.0};
  o.target_settling_s = 0.006;  // reachable (the defaults' 30 Hz pole settles in ~18 ms, 200 Hz in ~5.3 ms)
  StageSurrogateParams p;
  p.real_pole_hz = 120.0;
  const SurrogateCalibration cal = CalibrateSurrogate(p, PoleRecipeOptions{}, o, 10.0);
  ASSERT_TRUE(cal.linear.settling_s.has_value());
  EXPECT_NEAR(*cal.linear.settling_s, 0.006, kCalibratedSettlingRelTol * 0.006);
  EXPECT_GT(cal.nlopt_code, 0) << cal.nlopt_status;
  // The slew limit puts the breakdown edge at the 7.5 um step: just above it breaks, below not.
  const sim::StateSpace g = BuildStageSurrogate(cal.params);
  TrackingController c{g, DesignObserver(g).L1, SplitAugmentedGain(cal.linear.K_aug)};
  const auto chain = MakeActuatorChain(10.0, cal.slew_max_v_per_sample);
  const auto sweep = SweepFirstStep(g, chain.get(), c, {6.5, 8.5}, 800, o.breakdown_factor);
  ASSERT_TRUE(sweep.threshold.has_value());
  EXPECT_EQ(*sweep.threshold, 8.5);
}

}  // namespace
}  // namespace spm::design
