// Raster trajectory of Fig. 2 and the exact first-order-hold integrators (forward and backward).
#include "spm/design/inversion/raster_reference.h"

#include <gtest/gtest.h>

#include <cmath>

#include "compare_matrices.h"
#include "spm/sim/errors.h"

namespace spm::design {
namespace {

TEST(RasterScan, XIsATriangleOfTheScanSizeAndYStepsOnEachReturn) {
  TrajectoryOptions o;
  o.scan_rate_hz = 250.0;
  o.scan_size_angstrom = 20.0;
  o.lines = 5;
  o.samples_per_period = 400;
  const RasterTrajectory r = RasterScan(o);
  EXPECT_DOUBLE_EQ(r.period_ms, 4.0);
  EXPECT_DOUBLE_EQ(r.frame_ms, 20.0);
  ASSERT_EQ(r.x.Size(), 400);
  ASSERT_EQ(r.y.Size(), 2000);
  EXPECT_DOUBLE_EQ(r.x.h_ms, 0.01);
  EXPECT_DOUBLE_EQ(r.x.values(0), -10.0);
  EXPECT_DOUBLE_EQ(r.x.values(200), 10.0);
  EXPECT_DOUBLE_EQ(r.x.values.maxCoeff(), 10.0);
  EXPECT_DOUBLE_EQ(r.x.values.minCoeff(), -10.0);
  // Slope L / (T/2) = 20 / 2 ms on both strokes: consecutive samples differ by 0.1.
  for (int k = 0; k < 400; ++k) {
    EXPECT_NEAR(std::abs(r.x.values((k + 1) % 400) - r.x.values(k)), 0.1, 1e-12);
  }
  // y is constant on each forward stroke: line j at -10 + 5 j.
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i <= 200; ++i) EXPECT_DOUBLE_EQ(r.y.values(j * 400 + i), -10.0 + 5.0 * j);
  }
  // ... and ramps to the next line on the return stroke (retrace after the last line).
  EXPECT_NEAR(r.y.values(300), -7.5, 1e-12);
  EXPECT_NEAR(r.y.values(4 * 400 + 300), 0.0, 1e-12);
  EXPECT_TRUE(r.x.periodic && r.y.periodic);
}

TEST(RasterScan, InvalidOptionsAreRejected) {
  TrajectoryOptions o;
  o.scan_rate_hz = 0.0;
  EXPECT_THROW(RasterScan(o), InputError);
  o = TrajectoryOptions{};
  o.lines = 1;
  EXPECT_THROW(RasterScan(o), InputError);
  o = TrajectoryOptions{};
  o.forward_fraction = 1.0;
  EXPECT_THROW(RasterScan(o), InputError);
}

// Input: a ramp u = t on [0, T] held at T afterwards, at rest (u = 0) before 0 (aperiodic).
SampledSignal Ramp(double h, int n) {
  SampledSignal u;
  u.h_ms = h;
  u.periodic = false;
  u.values.resize(n);
  for (int k = 0; k < n; ++k) u.values(k) = k * h;
  return u;
}

TEST(FohIntegration, ForwardStatesOfAFirstOrderLagMatchTheClosedForm) {
  // x' = -a x + u, u = t from t = 0 (x(0) = 0): x = t/a - 1/a^2 + e^{-a t}/a^2, exact for FOH.
  const double a = 2.5, h = 0.01;
  const SampledSignal u = Ramp(h, 301);
  Eigen::MatrixXd A(1, 1), B(1, 1);
  A << -a;
  B << 1.0;
  const Eigen::MatrixXd X = ForwardStates(A, B, u);
  for (int k = 0; k < u.Size(); ++k) {
    const double t = k * h;
    EXPECT_NEAR(X(0, k), t / a - 1 / (a * a) + std::exp(-a * t) / (a * a), 1e-13);
  }
}

TEST(FohIntegration, BackwardStatesOfAnAntistableModeMatchTheClosedForm) {
  // z(t) = int_t^inf e^{-a (tau - t)} u(tau) dtau with u = tau on [0, T], T after:
  // z = t/a + 1/a^2 - e^{-a (T - t)}/a^2 for t <= T.
  const double a = 1.7, h = 0.01;
  const int n = 401;
  const double T = (n - 1) * h;
  const SampledSignal u = Ramp(h, n);
  Eigen::MatrixXd A(1, 1), B(1, 1);
  A << a;
  B << 1.0;
  const Eigen::MatrixXd Z = BackwardStates(A, B, u);
  for (int k = 0; k < n; ++k) {
    const double t = k * h;
    EXPECT_NEAR(Z(0, k), t / a + 1 / (a * a) - std::exp(-a * (T - t)) / (a * a), 1e-12);
  }
}

TEST(FohIntegration, PeriodicSolutionsAreTheirOwnContinuation) {
  // The periodic steady state repeats: one more period from x_N reproduces x_0.. (forward),
  // and a 2x2 rotation-like mode works both ways.
  SampledSignal u;
  u.h_ms = 0.01;
  u.periodic = true;
  u.values.resize(200);
  for (int k = 0; k < 200; ++k) u.values(k) = k < 100 ? k * 0.01 : (200 - k) * 0.01;
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << -0.3, 5.0, -5.0, -0.3;
  B << 1.0, 0.5;
  const Eigen::MatrixXd X = ForwardStates(A, B, u, 200);  // 200 extra samples: the next period
  EXPECT_TRUE(test::CompareMatrices(X.rightCols(200), X.leftCols(200), 1e-12));
  const Eigen::MatrixXd Z = BackwardStates(-A, B, u);
  // z_{N-1} = Psi z_0 + (one step): check with the recursion of an extended signal instead:
  // the backward solution of two concatenated periods equals the periodic one twice.
  SampledSignal u2 = u;
  u2.values.resize(400);
  u2.values << u.values, u.values;
  const Eigen::MatrixXd Z2 = BackwardStates(-A, B, u2);
  EXPECT_TRUE(test::CompareMatrices(Z2.leftCols(200), Z, 1e-12));
  EXPECT_TRUE(test::CompareMatrices(Z2.rightCols(200), Z, 1e-12));
}

TEST(FohIntegration, UnstableMatricesAreRejectedByTheForwardAndStableByTheBackwardPass) {
  const SampledSignal u = Ramp(0.01, 10);
  Eigen::MatrixXd A(1, 1), B(1, 1);
  A << 1.0;
  B << 1.0;
  EXPECT_THROW(ForwardStates(A, B, u), InputError);
  A << -1.0;
  EXPECT_THROW(BackwardStates(A, B, u), InputError);
}

TEST(SampleTimesMs, AreMultiplesOfTheSampleTime) {
  SampledSignal s;
  s.h_ms = 0.25;
  s.values = Eigen::VectorXd::Zero(4);
  const Eigen::VectorXd t = SampleTimesMs(s);
  ASSERT_EQ(t.size(), 4);
  EXPECT_EQ(t(0), 0.0);
  EXPECT_EQ(t(3), 0.75);
}

TEST(RepeatPeriodically, WrapsTheSampleIndexAroundThePeriod) {
  const Eigen::Vector3d period(1.0, 2.0, 3.0);
  const Eigen::VectorXd out = RepeatPeriodically(period, 7);
  Eigen::VectorXd expected(7);
  expected << 1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0;
  EXPECT_EQ(out, expected);
  EXPECT_EQ(RepeatPeriodically(period, 0).size(), 0);
  EXPECT_THROW(RepeatPeriodically(Eigen::VectorXd(0), 3), InputError);
  EXPECT_THROW(RepeatPeriodically(period, -1), InputError);
}

}  // namespace
}  // namespace spm::design
