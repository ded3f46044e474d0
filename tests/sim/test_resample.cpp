// Tests of spm/sim/resample.h: d2c by the matrix logarithm, the sample-time conversion, its delay
// handling and its FRF error. Expectations come from closed forms, from a direct C2dZoh of the
// continuous model and from a direct complex solve of (zI - A) x = B (not libsim's Hessenberg FRF).
#include "spm/sim/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "compare_matrices.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace {

using spm::sim::Complex;
using spm::sim::StateSpace;
using spm::test::CompareMatrices;
using spm::test::MakeStateSpace;

constexpr double kPi = std::numbers::pi;
// Round trip c2d -> d2c: expm / logm each to ~1e-15 backward error, amplified by 1 / ts for A
// (entries ~1e7 for a 1 kHz pair): 1e-10 relative, the brief's bound.
constexpr double kRoundTripTol = 1e-10;
// Two ZOH paths to the same coarse model (via the fine model's logarithm or directly): 1e-9.
constexpr double kSamePathTol = 1e-9;
// ZOH-sampled response against G(jw) times the hold (1 - e^{-jwT}) / (jwT), f <= f_N / 10: what
// is left is the aliasing of the images at k/T +- f, |G| ~ (f_r / (1/T))^2 ~ 1e-2 times the hold's
// sinc ~ 0.05 there, so below 1e-2.
constexpr double kAliasTol = 1e-2;
// The reported error against the same error computed with a direct LU solve: 1e-9 relative.
constexpr double kReportTol = 1e-9;

// A lightly damped pair (1 kHz, zeta 0.01) in series with a real pole at 3 kHz, in seconds.
StateSpace LightlyDampedPlant() {
  const double wn = 2 * kPi * 1000.0, zeta = 0.01, p = 2 * kPi * 3000.0;
  Eigen::MatrixXd A(3, 3);
  A << 0, 1, 0, -wn * wn, -2 * zeta * wn, p, 0, 0, -p;
  Eigen::MatrixXd B(3, 1), C(1, 3);
  B << 0, 0, wn * wn;
  C << 1, 0, 0;
  return MakeStateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
}

// G(jw) or G(e^{jw ts}) e^{-jw ts n_d} by a direct dense complex solve.
Complex DirectResponse(const StateSpace& g, double omega) {
  const Complex s = g.IsDiscrete() ? std::polar(1.0, omega * g.ts_s) : Complex(0.0, omega);
  const Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(g.NumStates(), g.NumStates()) - g.A.cast<Complex>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(g.B.cast<Complex>().col(0));
  Complex v = (g.C.cast<Complex>() * x)(0) + g.D(0, 0);
  if (g.IsDiscrete()) v *= std::polar(1.0, -omega * g.ts_s * g.input_delay_samples);
  return v;
}

TEST(D2cZoh, RecoversTheContinuousAAndBOfALightlyDampedPairFromItsZohModel) {
  const StateSpace c = LightlyDampedPlant();
  double residual = 1.0;
  const StateSpace back = spm::sim::D2cZoh(spm::sim::C2dZoh(c, 1e-4), {}, &residual);
  EXPECT_EQ(back.ts_s, 0.0);
  EXPECT_TRUE(CompareMatrices(back.A, c.A, kRoundTripTol));
  EXPECT_TRUE(CompareMatrices(back.B, c.B, kRoundTripTol));
  EXPECT_TRUE(CompareMatrices(back.C, c.C, 0.0));
  EXPECT_LT(residual, 1e-12);
}

TEST(D2cZoh, RefusesARealPoleOnTheNegativeAxisNamingIt) {
  const StateSpace d = MakeStateSpace(Eigen::MatrixXd::Constant(1, 1, -0.5), Eigen::MatrixXd::Ones(1, 1),
                                      Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 1e-4);
  try {
    spm::sim::D2cZoh(d);
    FAIL() << "no InputError";
  } catch (const spm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("z <= 0"), std::string::npos) << e.what();
    EXPECT_NE(e.Value().find("-0.5"), std::string::npos) << e.Value();
  }
}

TEST(D2cZoh, RefusesAPoleAtTheOrigin) {
  const StateSpace d = MakeStateSpace(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1),
                                      Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 1e-4);
  EXPECT_THROW(spm::sim::D2cZoh(d), spm::InputError);
}

TEST(ResampleZoh, FineToCoarseEqualsTheDirectZohOfTheContinuousModel) {
  const StateSpace c = LightlyDampedPlant();
  const auto r = spm::sim::ResampleZoh(spm::sim::C2dZoh(c, 2e-5), 1e-4);
  const StateSpace direct = spm::sim::C2dZoh(c, 1e-4);
  EXPECT_TRUE(r.converted);
  EXPECT_EQ(r.model.ts_s, 1e-4);
  EXPECT_TRUE(CompareMatrices(r.model.A, direct.A, kSamePathTol));
  EXPECT_TRUE(CompareMatrices(r.model.B, direct.B, kSamePathTol));
}

TEST(ResampleZoh, FineToCoarseFollowsTheContinuousResponseTimesTheHoldWellBelowNyquist) {
  const StateSpace c = LightlyDampedPlant();
  const double T = 1e-4;
  const auto r = spm::sim::ResampleZoh(spm::sim::C2dZoh(c, 2e-5), T);
  for (double f = 10.0; f <= 500.0; f += 10.0) {  // up to f_N / 10
    const double w = 2 * kPi * f;
    const Complex hold = (1.0 - std::polar(1.0, -w * T)) / Complex(0.0, w * T);
    const Complex expected = DirectResponse(c, w) * hold;
    EXPECT_LT(std::abs(DirectResponse(r.model, w) - expected) / std::abs(expected), kAliasTol) << f << " Hz";
  }
}

TEST(ResampleZoh, ReportsTheFrfErrorBetweenTheTwoSampledModelsOnTheStatedGrid) {
  const StateSpace c = LightlyDampedPlant();
  spm::sim::ResampleOptions o;
  o.grid_points = 200;
  const StateSpace fine = spm::sim::C2dZoh(c, 2e-5), coarse = spm::sim::C2dZoh(c, 1e-4);
  const auto r = spm::sim::ResampleZoh(fine, 1e-4, o);
  EXPECT_EQ(r.grid_points, 200);
  EXPECT_DOUBLE_EQ(r.grid_max_hz, 5000.0);  // the coarse Nyquist
  double max_e = 0.0, sum_sq = 0.0;
  for (int k = 1; k <= 200; ++k) {
    const double w = 2 * kPi * 5000.0 * k / 200;
    const double e = std::abs(DirectResponse(coarse, w) - DirectResponse(fine, w)) / std::abs(DirectResponse(fine, w));
    max_e = std::max(max_e, e);
    sum_sq += e * e;
  }
  EXPECT_NEAR(r.frf_error_max_rel, max_e, kReportTol * max_e);
  EXPECT_NEAR(r.frf_error_rms_rel, std::sqrt(sum_sq / 200), kReportTol * max_e);
}

TEST(ResampleZoh, RoundsADelayToTheNearestWholeTargetSampleAndReportsTheRest) {
  StateSpace fine = spm::sim::C2dZoh(LightlyDampedPlant(), 2e-5);
  fine.input_delay_samples = 7;  // 140 us = 1.4 samples of 100 us
  const auto r = spm::sim::ResampleZoh(fine, 1e-4);
  EXPECT_NEAR(r.delay.delay_s, 1.4e-4, 1e-18);
  EXPECT_EQ(r.delay.delay_samples, 1);
  EXPECT_EQ(r.model.input_delay_samples, 1);
  EXPECT_NEAR(r.delay.residual_delay_s, 0.4e-4, 1e-18);
}

TEST(ResampleZoh, ReturnsAModelAlreadyAtTheTargetSampleTimeUnchanged) {
  StateSpace d = spm::sim::C2dZoh(LightlyDampedPlant(), 1e-4);
  d.input_delay_samples = 3;
  const auto r = spm::sim::ResampleZoh(d, 1e-4);
  EXPECT_FALSE(r.converted);
  EXPECT_TRUE(CompareMatrices(r.model.A, d.A, 0.0));
  EXPECT_EQ(r.model.input_delay_samples, 3);
  EXPECT_EQ(r.frf_error_max_rel, 0.0);
}

TEST(ResampleZoh, SamplesAContinuousModelByZoh) {
  const StateSpace c = LightlyDampedPlant();
  const auto r = spm::sim::ResampleZoh(c, 1e-4);
  EXPECT_TRUE(CompareMatrices(r.model.A, spm::sim::C2dZoh(c, 1e-4).A, 0.0));
  EXPECT_EQ(r.log_residual, 0.0);
  EXPECT_DOUBLE_EQ(r.grid_max_hz, 5000.0);
}

TEST(ResampleZoh, RefusesAModelWithARealNegativePoleNamingIt) {
  const StateSpace d = MakeStateSpace(Eigen::MatrixXd::Constant(1, 1, -0.3), Eigen::MatrixXd::Ones(1, 1),
                                      Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 2e-5);
  EXPECT_THROW(spm::sim::ResampleZoh(d, 1e-4), spm::InputError);
}

}  // namespace
