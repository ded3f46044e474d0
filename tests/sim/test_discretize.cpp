// Tests of spm/sim/discretize.h: zero-order hold and the Braker & Pao delay states.
#include "spm/sim/discretize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "test_plants.h"

namespace {

using spm::InputError;
using spm::sim::Complex;
using spm::sim::StateSpace;
using spm::test::CompareComplexSets;
using spm::test::CompareMatrices;

// Closed forms vs the Pade-13 matrix exponential of Eigen (backward error ~eps): 1e-13.
constexpr double kClosedFormTol = 1e-13;
// Sampled step responses accumulate ~k eps over k steps: 1e-12 over 200 steps.
constexpr double kStepTol = 1e-12;
// Markov parameters and FRFs: exact shifts and a few products of O(1) numbers.
constexpr double kExactTol = 1e-14;

using spm::test::MakeStateSpace;

StateSpace RandomDiscrete(std::mt19937& rng, int n, int m, int p, double ts, int delay) {
  std::normal_distribution<double> N01;
  Eigen::MatrixXd A(n, n), B(n, m), C(p, n), D(p, m);
  for (auto* M : {&A, &B, &C, &D}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
  A *= 0.9 / std::sqrt(static_cast<double>(n));  // spectral radius below ~1
  return MakeStateSpace(A, B, C, D, ts, delay);
}

// Markov parameters h_0 = D, h_k = C A^(k-1) B of a discrete model without delay semantics.
std::vector<Eigen::MatrixXd> Markov(const StateSpace& s, int count) {
  std::vector<Eigen::MatrixXd> h{s.D};
  Eigen::MatrixXd AkB = s.B;
  for (int k = 1; k < count; ++k) {
    h.push_back(s.C * AkB);
    AkB = s.A * AkB;
  }
  return h;
}

TEST(C2dZoh, FirstOrderLagGivesPoleExpMinusATAndGainOneMinusIt) {
  // a / (s + a): Ad = e^{-aT}, Bd = (1 - e^{-aT}) for B = a, C = 1.
  const double a = 3.0, T = 0.05;
  const StateSpace c = MakeStateSpace(Eigen::MatrixXd::Constant(1, 1, -a), Eigen::MatrixXd::Constant(1, 1, a),
                            Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const StateSpace d = spm::sim::C2dZoh(c, T);
  EXPECT_EQ(d.ts_s, T);
  EXPECT_NEAR(d.A(0, 0), std::exp(-a * T), kClosedFormTol);
  EXPECT_NEAR(d.B(0, 0), 1.0 - std::exp(-a * T), kClosedFormTol);
  EXPECT_NEAR(spm::sim::DcGain(d)(0, 0), 1.0, kClosedFormTol);
}

TEST(C2dZoh, DoubleIntegratorGivesTheKinematicFormulas) {
  // x'' = u: Ad = [1 T; 0 1], Bd = [T^2/2; T].
  const double T = 0.1;
  Eigen::Matrix2d A;
  A << 0, 1, 0, 0;
  const StateSpace c = MakeStateSpace(A, Eigen::Vector2d(0, 1), Eigen::RowVector2d(1, 0), Eigen::MatrixXd::Zero(1, 1));
  const StateSpace d = spm::sim::C2dZoh(c, T);
  Eigen::Matrix2d Ad;
  Ad << 1, T, 0, 1;
  EXPECT_TRUE(CompareMatrices(d.A, Ad, kClosedFormTol));
  EXPECT_TRUE(CompareMatrices(d.B, Eigen::Vector2d(T * T / 2, T), kClosedFormTol));
}

TEST(C2dZoh, SampledStepResponseOfUnderdampedSecondOrderMatchesTheClosedForm) {
  // w^2 / (s^2 + 2 zeta w s + w^2): y(t) = 1 - e^{-zeta w t} (cos wd t + zeta/sqrt(1-zeta^2) sin wd t);
  // ZOH is exact for a step input, so y[k] = y(k T).
  const double w = 20.0, zeta = 0.1, T = 0.01;
  const double wd = w * std::sqrt(1 - zeta * zeta);
  Eigen::Matrix2d A;
  A << 0, 1, -w * w, -2 * zeta * w;
  const StateSpace c = MakeStateSpace(A, Eigen::Vector2d(0, w * w), Eigen::RowVector2d(1, 0), Eigen::MatrixXd::Zero(1, 1));
  const StateSpace d = spm::sim::C2dZoh(c, T);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  for (int k = 0; k <= 200; ++k) {
    const double t = k * T;
    const double ref = 1 - std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    ASSERT_NEAR((d.C * x)(0), ref, kStepTol) << "k = " << k;
    x = d.A * x + d.B * 1.0;
  }
  // Poles e^{p T}.
  const Complex p(-zeta * w, wd);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(d), {std::exp(p * T), std::exp(std::conj(p) * T)}, kClosedFormTol));
}

TEST(C2dZoh, AgreesWithFineRungeKuttaIntegrationOverOneSample) {
  // x' = A x + B u with u constant over [0, T]: RK4 with 2000 steps (error ~ (h ||A||)^4 / 120
  // per step ~ 1e-14) vs Ad x0 + Bd u.
  constexpr double kRk4Tol = 1e-11;
  std::mt19937 rng(5);
  std::normal_distribution<double> N01;
  const int n = 5, m = 2;
  Eigen::MatrixXd A(n, n), B(n, m);
  for (auto* M : {&A, &B}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
  A -= Eigen::MatrixXd::Identity(n, n);
  const double T = 0.3;
  const StateSpace d = spm::sim::C2dZoh(MakeStateSpace(A, B, Eigen::MatrixXd::Identity(n, n), Eigen::MatrixXd::Zero(n, m)), T);
  Eigen::VectorXd x0(n), u(m);
  for (int i = 0; i < n; ++i) x0(i) = N01(rng);
  for (int i = 0; i < m; ++i) u(i) = N01(rng);
  const int steps = 2000;
  const double h = T / steps;
  Eigen::VectorXd x = x0;
  auto f = [&](const Eigen::VectorXd& xx) -> Eigen::VectorXd { return A * xx + B * u; };
  for (int k = 0; k < steps; ++k) {
    const Eigen::VectorXd k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_TRUE(CompareMatrices(Eigen::VectorXd(d.A * x0 + d.B * u), x, kRk4Tol));
}

TEST(C2dZoh, StaticGainStaysStatic) {
  const StateSpace c = MakeStateSpace(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 2), Eigen::MatrixXd(1, 0), Eigen::MatrixXd::Ones(1, 2));
  const StateSpace d = spm::sim::C2dZoh(c, 1e-3);
  EXPECT_EQ(d.NumStates(), 0);
  EXPECT_TRUE(CompareMatrices(d.D, Eigen::MatrixXd::Ones(1, 2), 0.0));
}

TEST(C2dZoh, RejectsDiscreteModelsBadSampleTimesAndNaN) {
  const StateSpace c = MakeStateSpace(-Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                            Eigen::MatrixXd::Zero(1, 1));
  EXPECT_THROW(spm::sim::C2dZoh(c, 0.0), InputError);
  EXPECT_THROW(spm::sim::C2dZoh(c, -1e-3), InputError);
  EXPECT_THROW(spm::sim::C2dZoh(c, std::nan("")), InputError);
  StateSpace disc = c;
  disc.ts_s = 1e-3;
  EXPECT_THROW(spm::sim::C2dZoh(disc, 1e-3), InputError);
  StateSpace nan = c;
  nan.B(0, 0) = std::nan("");
  EXPECT_THROW(spm::sim::C2dZoh(nan, 1e-3), InputError);
  StateSpace delayed = c;
  delayed.input_delay_samples = 2;  // continuous model with a delay in samples
  EXPECT_THROW(spm::sim::C2dZoh(delayed, 1e-3), InputError);
}

TEST(AppendDelayStates, BuildsThePhiGammaHOfBrakerAndPaoEquationsTwoToSix) {
  // SISO, n_s = 2, n_d = 3: Phi = [A Psi; 0 S], Psi = [B 0 0], S left shift, Gamma = e_3, H = [C 0].
  Eigen::Matrix2d A;
  A << 0.5, 0.1, -0.2, 0.7;
  const StateSpace g1 = MakeStateSpace(A, Eigen::Vector2d(1.0, 2.0), Eigen::RowVector2d(3.0, 4.0), Eigen::MatrixXd::Zero(1, 1),
                             4e-5, 3);
  const StateSpace g2 = spm::sim::AppendDelayStates(g1);
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(5, 5);
  Phi.topLeftCorner(2, 2) = A;
  Phi.block(0, 2, 2, 1) = g1.B;
  Phi(2, 3) = 1.0;
  Phi(3, 4) = 1.0;
  Eigen::VectorXd Gamma = Eigen::VectorXd::Zero(5);
  Gamma(4) = 1.0;
  Eigen::RowVectorXd H = Eigen::RowVectorXd::Zero(5);
  H.head(2) = g1.C;
  EXPECT_TRUE(CompareMatrices(g2.A, Phi, 0.0));
  EXPECT_TRUE(CompareMatrices(g2.B, Gamma, 0.0));
  EXPECT_TRUE(CompareMatrices(g2.C, H, 0.0));
  EXPECT_EQ(g2.input_delay_samples, 0);
  EXPECT_EQ(g2.ts_s, 4e-5);
}

TEST(AppendDelayStates, MarkovParametersAreThoseOfTheUndelayedModelShiftedByTheDelay) {
  std::mt19937 rng(9);
  const int nd = 4;
  const StateSpace g1 = RandomDiscrete(rng, 5, 2, 3, 1e-3, nd);
  StateSpace undelayed = g1;
  undelayed.input_delay_samples = 0;
  const StateSpace g2 = spm::sim::AppendDelayStates(g1);
  EXPECT_EQ(g2.NumStates(), 5 + nd * 2);
  const auto h1 = Markov(undelayed, 12);
  const auto h2 = Markov(g2, 12 + nd);
  for (int k = 0; k < nd; ++k) EXPECT_TRUE(CompareMatrices(h2[k], Eigen::MatrixXd::Zero(3, 2), 0.0)) << "k = " << k;
  for (int k = 0; k < 12; ++k) EXPECT_TRUE(CompareMatrices(h2[k + nd], h1[k], kExactTol)) << "k = " << k;
}

TEST(AppendDelayStates, FrfEqualsTheDelayedModelsFrf) {
  // Two paths: e^{-j w ts nd} G_1 (FrequencyResponse's delay factor) vs the delay-state model.
  std::mt19937 rng(13);
  const StateSpace g1 = RandomDiscrete(rng, 4, 1, 1, 4e-5, 9);
  const Eigen::VectorXd w = spm::sim::LogSpace(10.0, 3.1e4, 100);  // rad/s, up to ~Nyquist
  const Eigen::VectorXcd a = spm::sim::FrequencyResponseSiso(g1, w);
  const Eigen::VectorXcd b = spm::sim::FrequencyResponseSiso(spm::sim::AppendDelayStates(g1), w);
  EXPECT_TRUE(CompareMatrices(a, b, 1e-12));
}

TEST(AppendDelayStates, ReturnsModelsWithoutDelayUnchangedAndRejectsContinuousOnes) {
  std::mt19937 rng(1);
  const StateSpace g = RandomDiscrete(rng, 3, 1, 1, 1e-3, 0);
  const StateSpace same = spm::sim::AppendDelayStates(g);
  EXPECT_TRUE(CompareMatrices(same.A, g.A, 0.0));
  StateSpace cont = g;
  cont.ts_s = 0.0;
  EXPECT_THROW(spm::sim::AppendDelayStates(cont), InputError);
  StateSpace negative = g;
  negative.input_delay_samples = -1;
  EXPECT_THROW(spm::sim::AppendDelayStates(negative), InputError);
}

}  // namespace
