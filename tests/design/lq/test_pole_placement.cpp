// Pole placement by orthogonal deflation, on small closed forms and on a 22-state lightly damped
// G_3 built like Braker & Pao's (ZPK modes -> ZOH at 25 kHz -> 9 delay states -> integrator).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/braker_pao_recipe.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;
using sim::Complex;
using sim::ComplexVector;

constexpr double kTs = 4e-5;          // 25 kHz (Braker & Pao Sec. II)
constexpr double kPlacementTol = 1e-6;  // the brief's requirement on lightly damped 22-state models
constexpr double kSmallTol = 1e-12;     // closed forms on 2-state systems (a few eps)

TEST(PlacePoles, DoubleIntegratorGainMatchesTheClosedForm) {
  // x1' = x2, x2' = u (discrete: A = [1 T; 0 1], B = [T^2/2; T]); desired char. poly
  // z^2 + a1 z + a0. Closed form from the coefficients of det(zI - A + B K):
  // z^2 + (k1 T^2/2 + k2 T - 2) z + (k1 T^2/2 - k2 T + 1).
  const double T = 0.1;
  MatrixXd A(2, 2), B(2, 1);
  A << 1, T, 0, 1;
  B << T * T / 2, T;
  const Complex p1(0.6, 0.2), p2 = std::conj(p1);
  const double a1 = -(p1 + p2).real(), a0 = (p1 * p2).real();
  // Solve k1 T^2/2 + k2 T = a1 + 2, k1 T^2/2 - k2 T = a0 - 1.
  const double k2 = ((a1 + 2) - (a0 - 1)) / (2 * T);
  const double k1 = ((a1 + 2) + (a0 - 1)) / (T * T);
  const auto res = PlacePoles(A, B, {p1, p2});
  EXPECT_NEAR(res.K(0, 0), k1, kSmallTol * std::abs(k1));
  EXPECT_NEAR(res.K(0, 1), k2, kSmallTol * std::abs(k2));
  EXPECT_LT(res.max_relative_error, kSmallTol);
}

TEST(PlacePoles, RandomSystemsReachTheRequestedPoles) {
  std::mt19937 rng(42);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 3 + trial;
    MatrixXd A(n, n), B(n, 1);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng) / std::sqrt(n);
    for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = g(rng);
    ComplexVector poles;
    while (static_cast<int>(poles.size()) < n) {
      if (n - static_cast<int>(poles.size()) >= 2 && poles.size() % 3 == 0) {
        const Complex z(u(rng), std::abs(u(rng)));
        poles.push_back(z);
        poles.push_back(std::conj(z));
      } else {
        poles.push_back(u(rng));
      }
    }
    const auto res = PlacePoles(A, B, poles);
    EXPECT_LT(res.max_relative_error, 1e-9) << "trial " << trial << " cond " << res.eigenvector_condition;
    EXPECT_TRUE(spm::test::CompareComplexSets(res.achieved, poles, 1e-9));
  }
}

TEST(PlacePoles, RepeatedPolesAtTheOriginGiveDeadbeat) {
  // Deadbeat on a 4-state chain: (A - B K)^4 = 0 checks the Jordan case without eigenvalues.
  MatrixXd A(4, 4), B(4, 1);
  A << 0.9, 1, 0, 0, 0, 0.8, 1, 0, 0, 0, 0.7, 1, 0, 0, 0, 0.6;
  B << 0, 0, 0, 1;
  const auto res = PlacePoles(A, B, ComplexVector(4, 0.0));
  const MatrixXd Acl = A - B * res.K;
  const MatrixXd A4 = Acl * Acl * Acl * Acl;
  EXPECT_LT(A4.norm(), 1e-10 * std::pow(Acl.norm(), 4));
}

TEST(PlacePoles, UncontrollableSystemIsAnInputError) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0.5, 0, 0, 0.7;
  B << 1, 0;
  EXPECT_THROW(PlacePoles(A, B, {0.1, 0.2}), spm::InputError);
}

TEST(PlacePoles, UnpairedComplexPoleIsAnInputError) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0.5, 1, 0, 0.7;
  B << 0, 1;
  EXPECT_THROW(PlacePoles(A, B, {Complex(0.1, 0.2), Complex(0.1, 0.3)}), spm::InputError);
}

// A 12-state lightly damped piezo-like G_1 (continuous ZPK, s in rad/s), ZOH at 25 kHz, n_d = 9.
sim::StateSpace LightlyDampedG1() {
  return test::PiezoLikeG1(kTs, 9);
}

TEST(PlacePoles, LightlyDamped22StateModelReachesTheRecipePolesTo1e6) {
  const sim::StateSpace g1 = LightlyDampedG1();
  const sim::StateSpace g3 = IntegralAugment(sim::AppendDelayStates(g1));
  ASSERT_EQ(g3.NumStates(), 22);
  const auto recipe = BrakerPaoPoleRecipe(g1);
  const ComplexVector poles = RecipePoles(recipe);
  ASSERT_EQ(poles.size(), 22u);
  const auto res = PlacePoles(g3.A, g3.B, poles);
  std::cout << "22-state placement: max rel. error " << res.max_relative_error << ", eigenvector condition "
            << res.eigenvector_condition << ", ||K|| " << res.gain_norm << "\n";
  EXPECT_LT(res.max_relative_error, kPlacementTol);
  EXPECT_TRUE(spm::test::CompareComplexSets(res.achieved, poles, kPlacementTol));
  // Independent check: the closed-loop characteristic polynomial's roots are not used; instead
  // det(z I - A_cl) must vanish at each requested pole relative to the product of singular values.
  const MatrixXd Acl = g3.A - g3.B * res.K;
  for (const auto& p : poles) {
    Eigen::MatrixXcd M = -Acl.cast<Complex>();
    M.diagonal().array() += p;
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M);
    const auto& sv = svd.singularValues();
    EXPECT_LT(sv(sv.size() - 1) / sv(0), 1e-9) << "pole " << p;
  }
}

TEST(PoleRecipe, RulesOfSectionIIIBAreApplied) {
  // Plant: two complex pairs and one real pole; one real zero near 1.
  const double ts = kTs, w = 2 * std::numbers::pi;
  auto zpole = [&](double f, double zeta) {
    const double wn = w * f;
    return std::exp(Complex(-zeta * wn, wn * std::sqrt(1 - zeta * zeta)) * ts);
  };
  const Complex p1 = zpole(350, 0.01), p2 = zpole(1000, 0.01), p3 = zpole(5000, 0.02);
  const ComplexVector plant = {p1, std::conj(p1), p2, std::conj(p2), p3, std::conj(p3), 0.95};
  const ComplexVector zeros = {0.998, -0.9, 1.5};
  const auto recipe = BrakerPaoPoleRecipe(plant, zeros, 9);
  ASSERT_EQ(recipe.size(), 1u + 7u + 9u);
  int n_slow = 0, n_damped = 0, n_circle = 0, n_origin = 0, n_cancel = 0, n_kept = 0;
  for (const auto& r : recipe) {
    const Complex s = std::log(r.closed_loop) / ts;
    if (r.rule == "damped_slow_x" || r.rule == "damped") {
      const Complex s0 = std::log(r.open_loop) / ts;
      EXPECT_NEAR(-s.real() / std::abs(s), 0.7, 1e-12);
      const double factor = r.rule == "damped" ? 1.0 : 1.16;
      EXPECT_NEAR(std::abs(s), factor * std::abs(s0), 1e-9 * std::abs(s0));
      (r.rule == "damped" ? n_damped : n_slow)++;
    } else if (r.rule == "delay_circle") {
      EXPECT_NEAR(std::abs(r.closed_loop), 0.5, 1e-15);
      ++n_circle;
    } else if (r.rule == "delay_origin") {
      EXPECT_EQ(r.closed_loop, Complex(0.0, 0.0));
      ++n_origin;
    } else if (r.rule == "cancel_zero") {
      EXPECT_EQ(r.open_loop, Complex(1.0, 0.0));   // the integrator is the slowest real pole
      EXPECT_EQ(r.closed_loop, Complex(0.998, 0.0));  // nearest stable real zero
      ++n_cancel;
    } else if (r.rule == "kept_real") {
      EXPECT_EQ(r.closed_loop, Complex(0.95, 0.0));
      ++n_kept;
    }
  }
  // The two slowest pairs (350 Hz, 1000 Hz): 4 poles scaled; the 5 kHz pair only damped.
  EXPECT_EQ(n_slow, 4);
  EXPECT_EQ(n_damped, 2);
  EXPECT_EQ(n_circle, 8);
  EXPECT_EQ(n_origin, 1);
  EXPECT_EQ(n_cancel, 1);
  EXPECT_EQ(n_kept, 1);
}

TEST(PoleRecipe, MoreCirclePolesThanDelaysIsAnInputError) {
  PoleRecipeOptions opt;
  opt.num_delay_on_circle = 10;
  EXPECT_THROW(BrakerPaoPoleRecipe(ComplexVector{0.5}, ComplexVector{}, 9, opt), spm::InputError);
}

}  // namespace
}  // namespace spm::design
