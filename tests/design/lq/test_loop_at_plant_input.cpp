// The integral + observer loop of Braker & Pao broken at the plant input (controller_realization.h:
// MeasurementFeedbackOf, LoopAtPlantInput) on a first-order plant b / (z - a) with n_d = 0, 1, 2
// samples of input delay. The state gain comes from Ackermann's formula on the augmented model
// (8)-(12) built here by hand (a different algorithm from the library's robust placement), the
// observer gain from the one-pole closed form. Checked: the closed loop 1 + L = 0 has exactly the
// placed poles, the observer's pole and n_d poles at z = 0 (separation principle); and the
// margins of L (sim::LoopMarginsOfModel) are residuals of L itself: |L| = 1 and 180 + arg L = PM at
// the reported gain crossover, arg L = -180 and |L| = 10^(-GM/20) at the phase crossover.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "compare_matrices.h"
#include "spm/design/lq/controller_realization.h"
#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/loop_margins.h"

namespace spm::design {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kA = 0.9, kB = 0.1, kC = 1.0;  // plant b c / (z - a) at kTs
constexpr double kTs = 1e-3;                     // s (Nyquist 500 Hz)
constexpr double kObserverPole = 0.3;            // A - L_1 C = a - L_1 c
// Placed poles (real, distinct, inside the unit circle): the first n_d + 2 are used.
const std::vector<double> kPlaced = {0.8, 0.7, 0.6, 0.5};
// Closed-loop poles from a (2 n_s + 2 n_d + 1)-state eigenproblem: 1e-10 for simple poles; the
// n_d poles at z = 0 form a Jordan block of the delay register's error, perturbed as eps^(1/n_d):
// 1e-6 covers n_d = 2 (~1e-8).
constexpr double kPoleTol = 1e-6;
// Crossings refined 32^4 times on the model from a 4000-point grid (loop_margins.h): |L| and the
// phase to ~1e-12; 1e-9 leaves room for the evaluation's rounding.
constexpr double kResidualTol = 1e-9;

/// G_3 = [[Phi_2, 0], [C_2, 1]], Gamma_3 = [Gamma_2; 0]: the plant with its delay register
/// (x_d[0] drives x, u enters x_d[n_d - 1]) and the integrator of y (8)-(12), written out.
void Augmented(int nd, Eigen::MatrixXd& phi, Eigen::VectorXd& gamma) {
  const int n = 1 + nd + 1;
  phi = Eigen::MatrixXd::Zero(n, n);
  gamma = Eigen::VectorXd::Zero(n);
  phi(0, 0) = kA;
  if (nd == 0) {
    gamma(0) = kB;
  } else {
    phi(0, 1) = kB;
    for (int i = 1; i < nd; ++i) phi(i, i + 1) = 1.0;
    gamma(nd) = 1.0;
  }
  phi(n - 1, 0) = kC;
  phi(n - 1, n - 1) = 1.0;
}

/// Ackermann: K = e_n^T W^-1 prod_i (Phi - p_i I), W = [Gamma, Phi Gamma, ...].
Eigen::RowVectorXd Ackermann(const Eigen::MatrixXd& phi, const Eigen::VectorXd& gamma, const std::vector<double>& p) {
  const Eigen::Index n = phi.rows();
  Eigen::MatrixXd w(n, n), poly = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd col = gamma;
  for (Eigen::Index i = 0; i < n; ++i) {
    w.col(i) = col;
    col = phi * col;
    poly = poly * (phi - p[i] * Eigen::MatrixXd::Identity(n, n));
  }
  Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(n);
  e(n - 1) = 1.0;
  return e * w.inverse() * poly;
}

TrackingController FirstOrderLoop(int nd) {
  Eigen::MatrixXd phi;
  Eigen::VectorXd gamma;
  Augmented(nd, phi, gamma);
  const std::vector<double> placed(kPlaced.begin(), kPlaced.begin() + nd + 2);
  const Eigen::RowVectorXd k_aug = Ackermann(phi, gamma, placed);
  TrackingController c;
  c.g1.A = Eigen::MatrixXd::Constant(1, 1, kA);
  c.g1.B = Eigen::MatrixXd::Constant(1, 1, kB);
  c.g1.C = Eigen::MatrixXd::Constant(1, 1, kC);
  c.g1.D = Eigen::MatrixXd::Zero(1, 1);
  c.g1.ts_s = kTs;
  c.g1.input_delay_samples = nd;
  c.L1 = Eigen::VectorXd::Constant(1, (kA - kObserverPole) / kC);
  c.gain.K = k_aug.head(nd + 1);
  c.gain.k_i = k_aug(nd + 1);
  return c;
}

class LoopAtPlantInputOfAFirstOrderPlant : public ::testing::TestWithParam<int> {};

TEST_P(LoopAtPlantInputOfAFirstOrderPlant, ClosedAtUnitFeedbackHasThePlacedPolesTheObserverPoleAndTheDelayAtZero) {
  const int nd = GetParam();
  const TrackingController c = FirstOrderLoop(nd);
  const sim::StateSpace loop = LoopAtPlantInput(c);
  ASSERT_EQ(loop.NumInputs(), 1);
  ASSERT_EQ(loop.input_delay_samples, 0);
  const sim::StateSpace closed = sim::Feedback(loop, sim::StaticGain(Eigen::MatrixXd::Ones(1, 1), kTs));
  std::vector<std::complex<double>> expected;
  for (int i = 0; i < nd + 2; ++i) expected.emplace_back(kPlaced[i], 0.0);
  expected.emplace_back(kObserverPole, 0.0);
  for (int i = 0; i < nd; ++i) expected.emplace_back(0.0, 0.0);
  const sim::ComplexVector poles = sim::Poles(closed);
  EXPECT_TRUE(test::CompareComplexSets({poles.begin(), poles.end()}, expected, kPoleTol));
}

TEST_P(LoopAtPlantInputOfAFirstOrderPlant, IsTheMeasurementFeedbackTimesTheDelayedPlantAtEveryFrequency) {
  const int nd = GetParam();
  const TrackingController c = FirstOrderLoop(nd);
  const Eigen::VectorXd f_hz = sim::LogSpace(1.0, 499.0, 50);
  const Eigen::VectorXcd l = sim::FrequencyResponseSiso(LoopAtPlantInput(c), 2.0 * kPi * f_hz);
  const Eigen::VectorXcd k = sim::FrequencyResponseSiso(MeasurementFeedbackOf(c), 2.0 * kPi * f_hz);
  for (Eigen::Index i = 0; i < f_hz.size(); ++i) {
    const std::complex<double> z = std::polar(1.0, 2.0 * kPi * f_hz(i) * kTs);
    const std::complex<double> g = kB * kC / (z - kA) * std::pow(z, -nd);  // closed form of G_1 z^-n_d
    EXPECT_LE(std::abs(l(i) - k(i) * g), kResidualTol * std::abs(l(i))) << f_hz(i);
  }
}

TEST_P(LoopAtPlantInputOfAFirstOrderPlant, HasMarginsThatAreResidualsOfTheLoopAtItsCrossovers) {
  const int nd = GetParam();
  const sim::StateSpace loop = LoopAtPlantInput(FirstOrderLoop(nd));
  const sim::LoopMargins m = sim::LoopMarginsOfModel(loop, sim::LogSpace(0.1, 500.0, 4000));
  ASSERT_TRUE(m.gain_crossover_hz && m.phase_margin_deg && m.delay_margin_s);
  auto at = [&](double f_hz) {
    return sim::FrequencyResponseSiso(loop, Eigen::VectorXd::Constant(1, 2.0 * kPi * f_hz))(0);
  };
  const std::complex<double> l_c = at(*m.gain_crossover_hz);
  EXPECT_NEAR(std::abs(l_c), 1.0, kResidualTol);
  EXPECT_NEAR(*m.phase_margin_deg, 180.0 + std::arg(l_c) * 180.0 / kPi, kResidualTol);
  EXPECT_GT(*m.phase_margin_deg, 0.0);  // stable loop (the poles above), one crossover
  EXPECT_NEAR(*m.delay_margin_s, *m.phase_margin_deg * kPi / 180.0 / (2.0 * kPi * *m.gain_crossover_hz), 1e-15);
  if (nd == 0) return;  // without delay the phase reaches -180 deg only at Nyquist (off the grid's end)
  ASSERT_TRUE(m.phase_crossover_hz && m.gain_margin_db);
  const std::complex<double> l_p = at(*m.phase_crossover_hz);
  EXPECT_NEAR(std::abs(std::arg(l_p)), kPi, kResidualTol);
  EXPECT_NEAR(*m.gain_margin_db, -20.0 * std::log10(std::abs(l_p)), kResidualTol);
  EXPECT_GT(*m.gain_margin_db, 0.0);
}

INSTANTIATE_TEST_SUITE_P(InputDelaySamples, LoopAtPlantInputOfAFirstOrderPlant, ::testing::Values(0, 1, 2));

}  // namespace
}  // namespace spm::design
