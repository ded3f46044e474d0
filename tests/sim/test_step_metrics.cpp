// Step metrics against closed forms of first- and second-order step responses.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "spm/sim/errors.h"
#include "spm/sim/step_metrics.h"

namespace {

using spm::sim::StepMetrics;
using spm::sim::StepMetricsOptions;

constexpr double kTau = 1.0;
constexpr double kDt = 1e-3;
// Linear interpolation of an exponential between samples: the crossing time is off by at most
// dt^2 / (8 tau) = 1.25e-7 (second-order Taylor remainder over slope).
constexpr double kInterpolationTol = 2e-7;
// Sampled peak of the second-order response: |y''| <= 1 near the peak, so the sampled maximum
// is low by at most dt^2 / 8 = 1.25e-7 of the step, i.e. 1.25e-5 percent.
constexpr double kSampledPeakTolPct = 2e-5;

spm::sim::StepLevels Final(double value) {
  spm::sim::StepLevels levels;
  levels.final_value = value;
  return levels;
}

Eigen::VectorXd TimeGrid(double t_end) {
  const int n = static_cast<int>(std::lround(t_end / kDt)) + 1;
  return Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * kDt);
}

TEST(StepMetrics, SettlingTimeOfAFirstOrderExponentialIsTauLn100) {
  const Eigen::VectorXd t = TimeGrid(10.0 * kTau);
  const Eigen::VectorXd y = 1.0 - (-t.array() / kTau).exp();
  const auto m = StepMetrics(t, y, Final(1.0));
  ASSERT_TRUE(m.settling_time.has_value());
  EXPECT_NEAR(*m.settling_time, kTau * std::log(100.0), kInterpolationTol);
  EXPECT_DOUBLE_EQ(m.overshoot_pct, 0.0);
}

TEST(StepMetrics, RiseTimeOfAFirstOrderExponentialIsTauLn9) {
  const Eigen::VectorXd t = TimeGrid(10.0 * kTau);
  const Eigen::VectorXd y = 1.0 - (-t.array() / kTau).exp();
  const auto m = StepMetrics(t, y, Final(1.0));
  ASSERT_TRUE(m.rise_time.has_value());
  EXPECT_NEAR(*m.rise_time, kTau * std::log(9.0), kInterpolationTol);
}

TEST(StepMetrics, TwoPercentBandGivesTauLn50) {
  const Eigen::VectorXd t = TimeGrid(10.0 * kTau);
  const Eigen::VectorXd y = 1.0 - (-t.array() / kTau).exp();
  StepMetricsOptions options;
  options.band = 0.02;
  const auto m = StepMetrics(t, y, Final(1.0), options);
  EXPECT_NEAR(*m.settling_time, kTau * std::log(50.0), kInterpolationTol);
}

TEST(StepMetrics, BandIsRelativeToTheStepSizeForANegativeOffsetStep) {
  // From 3 down to -1 (step -4): |y - y_f| = 4 e^{-t/tau} <= 0.01 * 4 at tau ln 100.
  const Eigen::VectorXd t = TimeGrid(10.0 * kTau);
  const Eigen::VectorXd y = -1.0 + 4.0 * (-t.array() / kTau).exp();
  const auto m = StepMetrics(t, y, {.initial_value = 3.0, .final_value = -1.0});
  EXPECT_NEAR(*m.settling_time, kTau * std::log(100.0), kInterpolationTol);
  EXPECT_NEAR(*m.rise_time, kTau * std::log(9.0), kInterpolationTol);
}

TEST(StepMetrics, OvershootOfASecondOrderStepIsExpOfMinusZetaPiOverRootOfOneMinusZetaSquared) {
  for (double zeta : {0.1, 0.3, 0.6}) {
    const double wn = 1.0, wd = wn * std::sqrt(1.0 - zeta * zeta), phi = std::acos(zeta);
    const Eigen::VectorXd t = TimeGrid(40.0);
    Eigen::VectorXd y(t.size());
    for (Eigen::Index k = 0; k < t.size(); ++k) {
      y(k) = 1.0 - std::exp(-zeta * wn * t(k)) / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t(k) + phi);
    }
    const auto m = StepMetrics(t, y, Final(1.0));
    const double expected_pct = 100.0 * std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));
    EXPECT_NEAR(m.overshoot_pct, expected_pct, kSampledPeakTolPct) << "zeta " << zeta;
    EXPECT_NEAR(m.peak_time, std::numbers::pi / wd, kDt) << "zeta " << zeta;
    EXPECT_NEAR(m.peak_value, 1.0 + expected_pct / 100.0, kSampledPeakTolPct / 100.0);
  }
}

TEST(StepMetrics, ResponseStillOutsideTheBandAtTheEndHasNoSettlingTime) {
  const Eigen::VectorXd t = TimeGrid(2.0 * kTau);
  const Eigen::VectorXd y = 1.0 - (-t.array() / kTau).exp();
  const auto m = StepMetrics(t, y, Final(1.0));
  EXPECT_FALSE(m.settling_time.has_value());
}

TEST(StepMetrics, WholeSampleSettlingIsTheFirstSampleInsideTheBandForGood) {
  // Discrete first-order error 0.5^k: first k with 0.5^k <= 0.01 is k = 7.
  const int n = 30;
  const double ts = 4e-5;
  Eigen::VectorXd t(n), y(n);
  for (int k = 0; k < n; ++k) { t(k) = k * ts; y(k) = 1.0 - std::pow(0.5, k); }
  StepMetricsOptions options;
  options.interpolate = false;
  const auto m = StepMetrics(t, y, Final(1.0), options);
  EXPECT_DOUBLE_EQ(*m.settling_time, 7 * ts);
}

TEST(StepMetrics, MeasuredFinalValueIsTheMeanOfTheTrailingWindow) {
  const Eigen::VectorXd t = TimeGrid(20.0 * kTau);
  const Eigen::VectorXd y = 2.0 * (1.0 - (-t.array() / kTau).exp());
  StepMetricsOptions options;
  options.final_window_samples = 10;
  const auto m = StepMetrics(t, y, {}, options);
  EXPECT_NEAR(m.final_value, 2.0, 1e-8);  // e^-20 = 2e-9 below 2
  EXPECT_NEAR(*m.settling_time, kTau * std::log(100.0), 1e-6);
}

TEST(StepMetrics, ZeroStepMismatchedSizesAndBadOptionsThrow) {
  const Eigen::VectorXd t = TimeGrid(1.0);
  EXPECT_THROW(StepMetrics(t, Eigen::VectorXd::Ones(t.size())), spm::InputError);
  EXPECT_THROW(StepMetrics(t, Eigen::VectorXd::Ones(3)), spm::InputError);
  StepMetricsOptions options;
  options.band = 0.0;
  EXPECT_THROW(options.Validate(), spm::InputError);
}

}  // namespace
