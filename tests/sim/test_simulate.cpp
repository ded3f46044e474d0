// Discrete and ZOH lsim against closed forms, the Markov-parameter convolution and the explicit
// delay-state model of Braker & Pao eqs. (2)-(7).
#include <gtest/gtest.h>

#include <cmath>

#include "compare_matrices.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/simulate.h"

namespace {

using spm::sim::Lsim;
using spm::sim::LsimZoh;
using spm::sim::StateSpace;
using spm::test::CompareMatrices;

// Rounding of a few hundred multiply-adds on O(1) numbers (about 100 ulp).
constexpr double kRoundingTol = 1e-13;
// expm-based ZOH (Pade / scaling and squaring) is accurate to a few ulp per step; 200 steps.
constexpr double kZohTol = 1e-12;

StateSpace FirstOrder(double a, double b, double c, double d, double ts, int delay = 0) {
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Constant(1, 1, a);
  sys.B = Eigen::MatrixXd::Constant(1, 1, b);
  sys.C = Eigen::MatrixXd::Constant(1, 1, c);
  sys.D = Eigen::MatrixXd::Constant(1, 1, d);
  sys.ts_s = ts;
  sys.input_delay_samples = delay;
  return sys;
}

Eigen::MatrixXd TestInput(int samples, int inputs) {
  Eigen::MatrixXd u(samples, inputs);
  for (int k = 0; k < samples; ++k) {
    for (int j = 0; j < inputs; ++j) u(k, j) = std::sin(0.37 * k + 1.3 * j) + 0.2 * ((k + j) % 5);
  }
  return u;
}

TEST(Lsim, FirstOrderStepResponseMatchesTheClosedFormSequence) {
  const double a = 0.9, b = 0.5, c = 2.0, d = 0.3;
  const int n = 120;
  const auto result = Lsim(FirstOrder(a, b, c, d, 1e-3), Eigen::MatrixXd::Ones(n, 1));
  Eigen::VectorXd expected(n);
  for (int k = 0; k < n; ++k) expected(k) = c * b * (1.0 - std::pow(a, k)) / (1.0 - a) + d;
  EXPECT_TRUE(CompareMatrices(result.y.col(0), expected, kRoundingTol));
  EXPECT_NEAR(result.x_final(0), b * (1.0 - std::pow(a, n)) / (1.0 - a), kRoundingTol * 5.0);
  EXPECT_DOUBLE_EQ(result.t_s(n - 1), (n - 1) * 1e-3);
}

TEST(Lsim, InitialStateDecaysAsPowersOfA) {
  const double a = -0.7, c = 1.5;
  const auto result = Lsim(FirstOrder(a, 1.0, c, 0.0, 0.1), Eigen::MatrixXd::Zero(30, 1),
                           Eigen::VectorXd::Constant(1, 2.0));
  for (int k = 0; k < 30; ++k) EXPECT_NEAR(result.y(k, 0), c * std::pow(a, k) * 2.0, kRoundingTol);
}

TEST(Lsim, InputDelayShiftsTheOutputByExactlyNdSamples) {
  const int nd = 9;  // the C300's delay at 25 kHz (Braker & Pao Section II-B)
  const Eigen::MatrixXd u = TestInput(80, 1);
  const auto plain = Lsim(FirstOrder(0.95, 0.4, 1.0, 0.25, 4e-5), u);
  const auto delayed = Lsim(FirstOrder(0.95, 0.4, 1.0, 0.25, 4e-5, nd), u);
  for (int k = 0; k < nd; ++k) EXPECT_EQ(delayed.y(k, 0), 0.0);
  for (int k = nd; k < 80; ++k) EXPECT_EQ(delayed.y(k, 0), plain.y(k - nd, 0));  // bit-identical
}

TEST(Lsim, MimoOutputEqualsTheMarkovParameterConvolution) {
  StateSpace sys;
  sys.A.resize(3, 3);
  sys.A << 0.5, 0.2, 0.0, -0.1, 0.7, 0.3, 0.0, 0.1, -0.4;
  sys.B.resize(3, 2);
  sys.B << 1.0, 0.0, 0.5, -1.0, 0.2, 0.3;
  sys.C.resize(2, 3);
  sys.C << 1.0, 0.0, 1.0, 0.0, 2.0, -1.0;
  sys.D.resize(2, 2);
  sys.D << 0.1, 0.0, 0.0, -0.2;
  sys.ts_s = 0.01;
  sys.input_delay_samples = 2;
  const int n = 40, nd = 2;
  const Eigen::MatrixXd u = TestInput(n, 2);
  const auto result = Lsim(sys, u);
  // y[k] = D u[k-nd] + sum_{j>=1} C A^(j-1) B u[k-nd-j].
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(n, 2);
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd yk = Eigen::VectorXd::Zero(2);
    if (k - nd >= 0) yk += sys.D * u.row(k - nd).transpose();
    Eigen::MatrixXd power = Eigen::MatrixXd::Identity(3, 3);
    for (int j = 1; k - nd - j >= 0; ++j) {
      yk += sys.C * power * sys.B * u.row(k - nd - j).transpose();
      power = power * sys.A;
    }
    expected.row(k) = yk.transpose();
  }
  EXPECT_TRUE(CompareMatrices(result.y, expected, kRoundingTol));
}

TEST(Lsim, DelayedModelMatchesTheExplicitDelayStateForm) {
  StateSpace sys = FirstOrder(0.8, 1.0, 0.5, 0.0, 4e-5, 4);
  const Eigen::MatrixXd u = TestInput(60, 1);
  const auto delayed = Lsim(sys, u);
  const auto augmented = Lsim(spm::sim::AppendDelayStates(sys), u);  // Braker & Pao G_2
  EXPECT_TRUE(CompareMatrices(delayed.y, augmented.y, kRoundingTol));
}

TEST(LsimZoh, FirstOrderStepIsSampledExactlyFromTheExponential) {
  const double tau = 0.02, ts = 1e-3;
  StateSpace sys = FirstOrder(-1.0 / tau, 1.0 / tau, 1.0, 0.0, 0.0);
  const int n = 200;
  const auto result = LsimZoh(sys, Eigen::MatrixXd::Ones(n, 1), ts);
  Eigen::VectorXd expected(n);
  for (int k = 0; k < n; ++k) expected(k) = -std::expm1(-k * ts / tau);
  EXPECT_TRUE(CompareMatrices(result.y.col(0), expected, kZohTol));
}

TEST(Lsim, RejectsContinuousModelsWrongInputWidthAndNonFiniteSamples) {
  EXPECT_THROW(Lsim(FirstOrder(-1.0, 1.0, 1.0, 0.0, 0.0), Eigen::MatrixXd::Ones(3, 1)), spm::InputError);
  EXPECT_THROW(Lsim(FirstOrder(0.5, 1.0, 1.0, 0.0, 1.0), Eigen::MatrixXd::Ones(3, 2)), spm::InputError);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Ones(3, 1);
  bad(1, 0) = std::nan("");
  EXPECT_THROW(Lsim(FirstOrder(0.5, 1.0, 1.0, 0.0, 1.0), bad), spm::InputError);
  EXPECT_THROW(Lsim(FirstOrder(0.5, 1.0, 1.0, 0.0, 1.0), Eigen::MatrixXd::Ones(3, 1),
                    Eigen::VectorXd::Zero(2)),
               spm::InputError);
  EXPECT_THROW(LsimZoh(FirstOrder(-1.0, 1.0, 1.0, 0.0, 0.0), Eigen::MatrixXd::Ones(3, 1), 0.0),
               spm::InputError);
}

TEST(Lsim, StaticGainWithDelayIsAPureShift) {
  StateSpace sys;
  sys.A.resize(0, 0);
  sys.B.resize(0, 1);
  sys.C.resize(1, 0);
  sys.D = Eigen::MatrixXd::Constant(1, 1, 2.0);
  sys.ts_s = 1.0;
  sys.input_delay_samples = 3;
  const Eigen::MatrixXd u = TestInput(10, 1);
  const auto result = Lsim(sys, u);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(result.y(k, 0), k < 3 ? 0.0 : 2.0 * u(k - 3, 0));
}

}  // namespace
