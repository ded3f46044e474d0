// Observer of Braker & Pao Sec. III-A/B: dual LQR gain, the full estimator (13) and the
// delay-structured estimator (19)-(20) give the same estimates; multiply counts.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sim::Complex;

constexpr double kTs = 4e-5;
constexpr int kDelay = 9;
// Structured vs full: the same arithmetic up to summation order, on a stable error system:
// relative difference of a few eps (the brief's 1e-12).
constexpr double kEquivalenceTol = 1e-12;

sim::StateSpace G1() {
  return test::PiezoLikeG1(kTs, kDelay);
}

TEST(Observer, GainIsTheDualLqrAndPlacesStableEstimatorPoles) {
  const auto g1 = G1();
  const auto d = DesignObserver(g1);
  ASSERT_EQ(d.L1.size(), 12);
  ASSERT_EQ(d.L.size(), 12 + kDelay);
  EXPECT_EQ(d.L.tail(kDelay).norm(), 0.0);  // L_2 = 0 (eq. (18))
  // Independent: L_1 from the doubling DARE on the dual.
  const auto sda = SolveDare(g1.A.transpose(), g1.C.transpose(), 55.5 * g1.C.transpose() * g1.C,
                             MatrixXd::Constant(1, 1, 1.0), {}, RiccatiMethod::kDoubling);
  ASSERT_TRUE(sda.Ok()) << sda.message;
  EXPECT_TRUE(spm::test::CompareMatrices(d.L1, VectorXd(sda.K.row(0).transpose()), 1e-8));
  Eigen::EigenSolver<MatrixXd> es(g1.A - d.L1 * g1.C, false);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) EXPECT_LT(std::abs(es.eigenvalues()(i)), 1.0);
}

TEST(Observer, StructuredEstimatorEqualsTheFullEstimatorOverALongSimulation) {
  const auto g1 = G1();
  const auto g2 = sim::AppendDelayStates(g1);
  const auto d = DesignObserver(g1);
  FullEstimator full(g2, d.L);
  DelayStructuredEstimator structured(g1, d.L1);
  // Plant G_2 driven by a random staircase input with measurement noise.
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1e-3);
  std::uniform_real_distribution<double> level(-5.0, 5.0);
  VectorXd xi = VectorXd::Zero(g2.NumStates());
  double u = 0.0, max_diff = 0.0, max_state = 0.0, max_err_late = 0.0, max_xi_late = 0.0;
  const int steps = 200000;  // 8 s at 25 kHz
  for (int k = 0; k < steps; ++k) {
    if (k % 500 == 0) u = level(rng);
    const double y = (g2.C * xi)(0, 0) + noise(rng);
    full.Step(u, y);
    structured.Step(u, y);
    xi = g2.A * xi + g2.B * u;
    const VectorXd a = full.State(), b = structured.State();
    // Relative to the largest estimate (the model's states are far from unit scale).
    // Plant block (the delay blocks are copies of the inputs in both estimators).
    max_diff = std::max(max_diff, (a - b).head(12).lpNorm<Eigen::Infinity>());
    max_state = std::max(max_state, a.head(12).lpNorm<Eigen::Infinity>());
    ASSERT_EQ((a - b).tail(kDelay).lpNorm<Eigen::Infinity>(), 0.0);
    if (k > steps / 2) {
      max_err_late = std::max(max_err_late, (a - xi).head(12).lpNorm<Eigen::Infinity>());
      max_xi_late = std::max(max_xi_late, xi.head(12).lpNorm<Eigen::Infinity>());
    }
  }
  const double max_rel = max_diff / max_state;
  std::cout << "max relative difference structured vs full over " << steps << " samples: " << max_rel << "\n";
  EXPECT_LT(max_rel, kEquivalenceTol);
  // And the estimates track the plant: error well below the state scale after the transient.
  EXPECT_LT(max_err_late, 0.05 * max_xi_late);
}

TEST(Observer, MultiplyCountsOfTheFullAndStructuredEstimators) {
  const auto c = EstimatorMultiplies(12, 9);
  EXPECT_EQ(c.full, 21 * 21 + 2 * 21);
  EXPECT_EQ(c.structured, 12 * 12 + 2 * 12);
}

TEST(Observer, InvalidOptionsAreInputErrors) {
  ObserverOptions opt;
  opt.q_scale = -1.0;
  EXPECT_THROW(DesignObserver(G1(), opt), spm::InputError);
  opt = {};
  opt.riccati.sda_tol = 0.0;  // the nested DARE options are validated too
  EXPECT_THROW(DesignObserver(G1(), opt), spm::InputError);
}

TEST(IntegralAugment, StructureOfEquations11And12) {
  const auto g2 = sim::AppendDelayStates(G1());
  const auto g3 = IntegralAugment(g2);
  const int n = g2.NumStates();
  ASSERT_EQ(g3.NumStates(), n + 1);
  EXPECT_EQ(g3.A(0, 0), 1.0);
  EXPECT_TRUE(spm::test::CompareMatrices(g3.A.block(0, 1, 1, n), g2.C, 0.0));
  EXPECT_TRUE(spm::test::CompareMatrices(g3.A.block(1, 1, n, n), g2.A, 0.0));
  EXPECT_EQ(g3.A.block(1, 0, n, 1).norm(), 0.0);
  EXPECT_EQ(g3.B(0, 0), 0.0);
  EXPECT_TRUE(spm::test::CompareMatrices(g3.B.bottomRows(n), g2.B, 0.0));
  EXPECT_EQ(g3.C(0, 0), 0.0);
  EXPECT_EQ(IntegralReferenceColumn(n + 1)(0), 1.0);
  const auto split = SplitAugmentedGain(MatrixXd::Ones(1, n + 1) * 2.0);
  EXPECT_EQ(split.k_i, 2.0);
  EXPECT_EQ(split.K.size(), n);
  EXPECT_THROW(IntegralAugment(G1()), spm::InputError);  // delay not appended
}

}  // namespace
}  // namespace spm::design
