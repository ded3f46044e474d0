// Tests of spm/sim/loop_margins.h against closed forms: k / (s (s + 1)), k / (s + 1)^3 and the
// delayed integrator (k / s) e^{-s tau}, and a brute-force maximum of |S| for the peak.
#include "spm/sim/loop_margins.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "test_plants.h"

namespace {

using spm::sim::Complex;
using spm::sim::StateSpace;
using spm::test::MakeStateSpace;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180.0 / kPi;
// Model crossings zoomed 32^4 times from a 50-point grid, then linearly interpolated: ~1e-12 of a
// decade in frequency; margins to 1e-9.
constexpr double kRefinedTol = 1e-9;
// Points crossings by linear interpolation in log f on 5000 points over 3 decades: the phase of
// the delay is -w tau, curved in log f; interpolation error h^2 / 8 |phi''| ~ 2e-5 deg (h = 1.4e-3).
constexpr double kPointsTol = 1e-4;
// Peak of |S| on a 4000-point log grid versus a brute-force 10^6-point maximum: the peak is smooth
// (second-order), (grid step)^2 ~ 1e-5 relative in |S|: 1e-3 dB.
constexpr double kPeakTolDb = 1e-3;

// k / (s + 1)^3 as a companion-form model (s in rad/s).
StateSpace CubeLag(double k) {
  Eigen::MatrixXd A(3, 3), B(3, 1), C(1, 3);
  A << 0, 1, 0, 0, 0, 1, -1, -3, -3;
  B << 0, 0, 1;
  C << k, 0, 0;
  return MakeStateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
}

Eigen::VectorXd LogGridHz(double lo, double hi, int n) { return spm::sim::LogSpace(lo, hi, n); }

TEST(LoopMarginsOfModel, GivesTheClosedFormMarginsOfACubeLagFromACoarseGrid) {
  const double k = 2.0;
  const auto m = spm::sim::LoopMarginsOfModel(CubeLag(k), LogGridHz(1e-3, 1.0, 50));
  // Phase -180 deg at atan(w) = 60 deg: w = sqrt(3), |L| = k / 8.
  ASSERT_TRUE(m.gain_margin_db && m.phase_crossover_hz);
  EXPECT_NEAR(*m.gain_margin_db, 20.0 * std::log10(8.0 / k), kRefinedTol);
  EXPECT_NEAR(*m.phase_crossover_hz, std::sqrt(3.0) / (2 * kPi), kRefinedTol);
  // |L| = 1 at (1 + w^2)^(3/2) = k.
  const double wc = std::sqrt(std::pow(k, 2.0 / 3.0) - 1.0);
  const double pm_deg = 180.0 - 3.0 * std::atan(wc) * kDeg;
  ASSERT_TRUE(m.phase_margin_deg && m.gain_crossover_hz && m.delay_margin_s);
  EXPECT_NEAR(*m.phase_margin_deg, pm_deg, kRefinedTol);
  EXPECT_NEAR(*m.gain_crossover_hz, wc / (2 * kPi), kRefinedTol);
  EXPECT_NEAR(*m.delay_margin_s, pm_deg / kDeg / wc, kRefinedTol);
  EXPECT_EQ(m.gain_crossovers, 1);
  EXPECT_EQ(m.phase_crossovers, 1);
}

TEST(LoopMarginsOfModel, GivesThePhaseMarginOfATypeOneLoopAndItsPeakSensitivity) {
  // L = k / (s (s + 1)): w_c^2 = (sqrt(1 + 4 k^2) - 1) / 2, PM = 90 - atan(w_c); no phase crossover.
  const double k = 2.0;
  Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, 0, -1;
  B << 0, 1;
  C << k, 0;
  const StateSpace loop = MakeStateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
  const auto m = spm::sim::LoopMarginsOfModel(loop, LogGridHz(1e-3, 10.0, 4000));
  const double wc = std::sqrt((std::sqrt(1.0 + 4.0 * k * k) - 1.0) / 2.0);
  ASSERT_TRUE(m.phase_margin_deg);
  EXPECT_NEAR(*m.phase_margin_deg, 90.0 - std::atan(wc) * kDeg, kRefinedTol);
  EXPECT_NEAR(*m.delay_margin_s, (kPi / 2 - std::atan(wc)) / wc, kRefinedTol);
  EXPECT_FALSE(m.gain_margin_db);
  // |S| = |s (s + 1) / (s^2 + s + k)| at s = jw, maximized by brute force.
  double peak = 0.0;
  for (int i = 0; i <= 1000000; ++i) {
    const Complex s(0.0, 2 * kPi * 1e-3 * std::pow(1e4, i / 1e6));
    peak = std::max(peak, std::abs(s * (s + 1.0) / (s * s + s + k)));
  }
  EXPECT_NEAR(m.peak_sensitivity_db, 20.0 * std::log10(peak), kPeakTolDb);
}

TEST(LoopMarginsFromPoints, GivesTheClosedFormMarginsOfADelayedIntegrator) {
  // L = (k / s) e^{-s tau}: w_c = k, PM = 90 deg - k tau, DM = PM / k; phase -180 at w tau = pi / 2,
  // GM = 20 log10 (pi / (2 k tau)).
  const double k = 100.0, tau = 1e-3;
  const Eigen::VectorXd f = LogGridHz(1.0, 1000.0, 5000);
  Eigen::VectorXcd l(f.size());
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double w = 2 * kPi * f(i);
    l(i) = k / Complex(0.0, w) * std::polar(1.0, -w * tau);
  }
  const auto m = spm::sim::LoopMarginsFromPoints(f, l);
  ASSERT_TRUE(m.phase_margin_deg && m.gain_margin_db && m.delay_margin_s);
  EXPECT_NEAR(*m.phase_margin_deg, 90.0 - k * tau * kDeg, kPointsTol);
  EXPECT_NEAR(*m.delay_margin_s, (kPi / 2 - k * tau) / k, kPointsTol * 1e-3);
  EXPECT_NEAR(*m.gain_crossover_hz, k / (2 * kPi), kPointsTol);
  EXPECT_NEAR(*m.gain_margin_db, 20.0 * std::log10(kPi / (2 * k * tau)), kPointsTol);
  EXPECT_NEAR(*m.phase_crossover_hz, 1.0 / (4 * tau), kPointsTol * 250.0);
}

TEST(LoopMarginsOfResponse, RefinesTheClosedFormMarginsOfADelayedIntegratorGivenAsAFunction) {
  // The loop of the test above as a response function (no finite realization has e^{-s tau}):
  // crossings refined on the function itself, so the margins are exact to the refinement.
  const double k = 100.0, tau = 1e-3;
  const spm::sim::LoopResponse loop = [&](const Eigen::VectorXd& f_hz) {
    Eigen::VectorXcd l(f_hz.size());
    for (Eigen::Index i = 0; i < f_hz.size(); ++i) {
      const double w = 2 * kPi * f_hz(i);
      l(i) = k / Complex(0.0, w) * std::polar(1.0, -w * tau);
    }
    return l;
  };
  const auto m = spm::sim::LoopMarginsOfResponse(loop, LogGridHz(1.0, 1000.0, 60));
  ASSERT_TRUE(m.phase_margin_deg && m.gain_margin_db && m.delay_margin_s);
  EXPECT_NEAR(*m.phase_margin_deg, 90.0 - k * tau * kDeg, kRefinedTol);
  EXPECT_NEAR(*m.gain_crossover_hz, k / (2 * kPi), kRefinedTol);
  EXPECT_NEAR(*m.gain_margin_db, 20.0 * std::log10(kPi / (2 * k * tau)), kRefinedTol);
  EXPECT_NEAR(*m.phase_crossover_hz, 1.0 / (4 * tau), kRefinedTol * 250.0);
  EXPECT_EQ(m.excluded_points, 0);
}

TEST(LoopMarginsOfResponse, OfAModelsResponseIsLoopMarginsOfModelBitForBit) {
  const StateSpace g = CubeLag(2.0);
  const Eigen::VectorXd f = LogGridHz(1e-3, 1.0, 50);
  const auto a = spm::sim::LoopMarginsOfModel(g, f);
  const auto b = spm::sim::LoopMarginsOfResponse(
      [&](const Eigen::VectorXd& f_hz) { return spm::sim::FrequencyResponseSiso(g, 2 * kPi * f_hz); }, f);
  EXPECT_EQ(*a.gain_margin_db, *b.gain_margin_db);
  EXPECT_EQ(*a.phase_margin_deg, *b.phase_margin_deg);
  EXPECT_EQ(a.peak_sensitivity_db, b.peak_sensitivity_db);
  // A response of the wrong size is bad input.
  EXPECT_THROW(spm::sim::LoopMarginsOfResponse([](const Eigen::VectorXd&) { return Eigen::VectorXcd::Ones(3); }, f),
               spm::InputError);
}

// k / (s + 1)^3 as the series of k / (s + 1) and a badly scaled realization of 1 / (s + 1)^2
// (B 1e-9, C 1e9: the transfer function is the same): the product of the two responses gives
// the cube lag's closed-form margins.
TEST(LoopMarginsOfSeries, GivesTheClosedFormMarginsOfACubeLagSplitIntoABadlyScaledSeries) {
  const double k = 2.0;
  Eigen::MatrixXd a1(1, 1), b1(1, 1), c1(1, 1);
  a1 << -1;
  b1 << 1;
  c1 << k;
  Eigen::MatrixXd a2(2, 2), b2(2, 1), c2(1, 2);
  a2 << 0, 1, -1, -2;
  b2 << 0, 1e-9;
  c2 << 1e9, 0;
  const auto m = spm::sim::LoopMarginsOfSeries(MakeStateSpace(a1, b1, c1, Eigen::MatrixXd::Zero(1, 1)),
                                               MakeStateSpace(a2, b2, c2, Eigen::MatrixXd::Zero(1, 1)),
                                               LogGridHz(1e-3, 1.0, 50));
  ASSERT_TRUE(m.gain_margin_db && m.phase_crossover_hz && m.phase_margin_deg && m.gain_crossover_hz);
  EXPECT_NEAR(*m.gain_margin_db, 20.0 * std::log10(8.0 / k), kRefinedTol);
  EXPECT_NEAR(*m.phase_crossover_hz, std::sqrt(3.0) / (2 * kPi), kRefinedTol);
  const double wc = std::sqrt(std::pow(k, 2.0 / 3.0) - 1.0);
  EXPECT_NEAR(*m.phase_margin_deg, 180.0 - 3.0 * std::atan(wc) * kDeg, kRefinedTol);
  EXPECT_NEAR(*m.gain_crossover_hz, wc / (2 * kPi), kRefinedTol);
}

TEST(LoopMarginsOfSeries, RefusesAContinuousControllerInSeriesWithADiscretePlant) {
  Eigen::MatrixXd a(1, 1), b(1, 1), c(1, 1);
  a << 0.5;
  b << 1;
  c << 1;
  StateSpace discrete = MakeStateSpace(a, b, c, Eigen::MatrixXd::Zero(1, 1));
  discrete.ts_s = 1e-3;
  EXPECT_THROW(spm::sim::LoopMarginsOfSeries(CubeLag(1.0), discrete, LogGridHz(1e-3, 1.0, 50)),
               spm::InputError);
}

TEST(MarginsViolated, FlagsANegativeGainMarginAndAPeakAboveTheLimitButNotASafeLoop) {
  const Eigen::VectorXd f = LogGridHz(1e-3, 1.0, 400);
  const auto safe = spm::sim::LoopMarginsOfModel(CubeLag(2.0), f);
  const auto unstable = spm::sim::LoopMarginsOfModel(CubeLag(10.0), f);  // GM = 20 log10(0.8) < 0
  EXPECT_FALSE(spm::sim::MarginsViolated(safe, 100.0));
  EXPECT_TRUE(spm::sim::MarginsViolated(safe, safe.peak_sensitivity_db - 0.1));
  EXPECT_TRUE(spm::sim::MarginsViolated(unstable, 100.0));
}

TEST(LoopMarginsFromPoints, RefusesFrequenciesThatDoNotIncrease) {
  Eigen::VectorXd f(3);
  f << 1.0, 2.0, 2.0;
  EXPECT_THROW(spm::sim::LoopMarginsFromPoints(f, Eigen::VectorXcd::Ones(3)), spm::InputError);
}

}  // namespace
