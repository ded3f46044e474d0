// Optimal-inverse filter of Zou & Devasia (eqs. (4)-(6), (26)-(29)) built in state space.
#include "spm/design/inversion/optimal_inverse.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <unsupported/Eigen/Polynomials>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using sim::Complex;
using sim::ComplexVector;


// Polynomial helpers for the independent companion-matrix path (coefficients lowest degree first).
Eigen::VectorXd PolyMul(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i) c.segment(i, b.size()) += a(i) * b;
  return c;
}
Eigen::VectorXd PolyFromRoots(const ComplexVector& roots, double gain) {
  Eigen::VectorXcd p = Eigen::VectorXcd::Constant(1, gain);
  for (const auto& r : roots) {
    Eigen::VectorXcd q = Eigen::VectorXcd::Zero(p.size() + 1);
    q.tail(p.size()) += p;
    q.head(p.size()) -= r * p;
    p = q;
  }
  return p.real();
}
Eigen::VectorXd Mirror(const Eigen::VectorXd& p) {  // p(-s)
  Eigen::VectorXd m = p;
  for (Eigen::Index i = 1; i < p.size(); i += 2) m(i) = -m(i);
  return m;
}
Eigen::VectorXd PolyAdd(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(std::max(a.size(), b.size()));
  c.head(a.size()) += a;
  c.head(b.size()) += b;
  return c;
}

// Roots of the Chang-Letov-like denominator of (29) after clearing d~ d (s^2 - a^2)(s^2 - b^2):
//   rho (b/a)^2 (s^2 - a^2)^2 d~ d + (a/b)^2 (s^2 - b^2)^2 n~ n = 0,
// by the companion matrix (Eigen::PolynomialSolver): a path that shares nothing with the
// state-space construction.
ComplexVector ChangLetovRoots(const sim::Zpk& g, double rho, double a, double b) {
  const Eigen::VectorXd n = PolyFromRoots(g.zeros, g.gain), d = PolyFromRoots(g.poles, 1.0);
  Eigen::VectorXd sa(3), sb(3);
  sa << -a * a, 0, 1;
  sb << -b * b, 0, 1;
  const Eigen::VectorXd t1 = rho * (b / a) * (b / a) * PolyMul(PolyMul(PolyMul(sa, sa), Mirror(d)), d);
  const Eigen::VectorXd t2 = (a / b) * (a / b) * PolyMul(PolyMul(PolyMul(sb, sb), Mirror(n)), n);
  const Eigen::VectorXd den = PolyAdd(t1, t2);
  Eigen::PolynomialSolver<double, Eigen::Dynamic> solver(den);
  ComplexVector out;
  for (Eigen::Index i = 0; i < solver.roots().size(); ++i) out.push_back(solver.roots()(i));
  return out;
}

class OptimalInverseX : public ::testing::Test {
 protected:
  void SetUp() override {
    g = sim::ZpkToStateSpace(test::StmModelX());
    weights = ZouDevasiaWeights(WeightOptions{});
    inv = DesignOptimalInverse(g, weights, 1.0 / 400.0);
  }
  sim::StateSpace g;
  InverseWeights weights;
  OptimalInverse inv;
};

// Independent paths agree to rounding amplified by root conditioning: the companion matrix of a
// degree-16 polynomial with coefficients spanning ~1e13 loses ~6 more digits than the
// eigenvalue problem; 1e-6 relative (to max(1, |p|)) is the brief's requirement and holds.
constexpr double kPoleTol = 1e-6;

TEST_F(OptimalInverseX, MinimalRealizationHasTheSixteenPolesOfTheChangLetovDenominator) {
  EXPECT_EQ(inv.states_before_reduction, 24);
  EXPECT_EQ(inv.g_opt.NumStates(), 16);
  const ComplexVector companion = ChangLetovRoots(test::StmModelX(), 1.0 / 400.0, 4.0, 80.0);
  EXPECT_TRUE(test::CompareComplexSets(inv.poles, companion, kPoleTol));
  for (const auto& p : inv.poles) std::cout << "[ diag ] pole " << p << "\n";
}

TEST_F(OptimalInverseX, PolesEqualTheRosenbrockPencilZerosOfGrq) {
  // QZ on the pencil of G_rq (not the eigenvalues of A - B D^-1 C used for the inverse).
  const ComplexVector qz = sim::TransmissionZerosQz(inv.g_rq);
  EXPECT_TRUE(test::CompareComplexSets(inv.poles, qz, kPoleTol));
}

TEST_F(OptimalInverseX, UnstablePolesNearestTheAxisMatchThePaper) {
  // Section IV-B: p_um = 0.202 +- 31.327i (printed with a minus sign but called unstable) and
  // the next pair 1.0488 +- 24.645i. Tolerance 1e-3: the model's poles and zeros are printed to
  // 3 decimals (+-5e-4), which moves these poles by the same order (we get 1.0491 for 1.0488).
  ASSERT_EQ(inv.unstable_poles.size(), 8u);
  std::vector<Complex> u = inv.unstable_poles;
  std::sort(u.begin(), u.end(), [](Complex a, Complex b) { return a.real() < b.real(); });
  const Complex nearest = u[0].imag() > 0 ? u[0] : u[1];
  const Complex next = u[2].imag() > 0 ? u[2] : u[3];
  std::cout << "[ diag ] nearest " << nearest << " next " << next << "\n";
  constexpr double kPaperTol = 1e-3;
  EXPECT_NEAR(nearest.real(), 0.202, kPaperTol);
  EXPECT_NEAR(nearest.imag(), 31.327, kPaperTol);
  EXPECT_NEAR(next.real(), 1.0488, kPaperTol);
  EXPECT_NEAR(next.imag(), 24.645, kPaperTol);
}

TEST_F(OptimalInverseX, PolesAreFourFoldSymmetricAndOffTheAxis) {
  // Corollary 4.1 / Lemma 3: the residual is rounding of a 16 x 16 eigenvalue problem.
  std::cout << "[ diag ] symmetry residual " << inv.symmetry_residual << " min axis distance "
            << inv.min_axis_distance << "\n";
  EXPECT_LT(inv.symmetry_residual, 1e-9);
  EXPECT_GT(inv.min_axis_distance, 1e-3);
  EXPECT_EQ(FourFoldSymmetryResidual({{1, 2}, {1, -2}, {-1, 2}, {-1, -2}}), 0.0);
  EXPECT_NEAR(FourFoldSymmetryResidual({{1, 2}, {1, -2}, {-1.5, 2}, {-1.5, -2}}), 0.5 / std::abs(Complex(1, 2)), 1e-12);
}

TEST_F(OptimalInverseX, FilterEqualsTheFrequencyDomainFormulaOfEq29) {
  // G_opt(jw) = conj(G) q / (rho r_o + |G|^2 q) evaluated pointwise from the ZPK (eq. (29)).
  const Eigen::VectorXd w = sim::LogSpace(1e-2, 1e3, 300);
  const Eigen::VectorXcd got = sim::FrequencyResponseSiso(inv.g_opt, w);
  const sim::Zpk z = test::StmModelX();
  double err = 0.0, scale = 0.0;
  for (Eigen::Index k = 0; k < w.size(); ++k) {
    const Complex s(0.0, w(k));
    Complex gs = z.gain;
    for (const auto& zz : z.zeros) gs *= (s - zz);
    for (const auto& pp : z.poles) gs /= (s - pp);
    const Complex ro = (1.0 - s / 4.0) * (1.0 + s / 4.0) / ((1.0 - s / 80.0) * (1.0 + s / 80.0));
    const Complex q = 1.0 / ro;
    const Complex expected = std::conj(gs) * q / (ro / 400.0 + std::norm(gs) * q);
    err = std::max(err, std::abs(got(k) - expected));
    scale = std::max(scale, std::abs(expected));
  }
  EXPECT_LT(err / scale, 1e-10);
}

TEST(OptimalInverse, MinimalRealizationKeepsAllSixteenPolesOverTheRhoRange) {
  // From rho = 1e-8 (where B D^-1 ~ 1/rho makes the unbalanced realization badly scaled) to 1e4:
  // 16 poles, equal to the QZ zeros of G_rq (root-locus path) to 1e-6 and four-fold symmetric.
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  const InverseWeights w = ZouDevasiaWeights(WeightOptions{});
  for (double rho : {1e-8, 1e-6, 1e-4, 1e-2, 1.0, 1e2, 1e4}) {
    const OptimalInverse inv = DesignOptimalInverse(g, w, rho);
    EXPECT_EQ(inv.g_opt.NumStates(), 16) << "rho " << rho;
    EXPECT_TRUE(test::CompareComplexSets(inv.poles, sim::TransmissionZerosQz(inv.g_rq), kPoleTol)) << "rho " << rho;
    EXPECT_LT(inv.symmetry_residual, 1e-9) << "rho " << rho;
  }
}

TEST(OptimalInverse, MinimalRealizationDropsUncontrollableAndUnobservableModes) {
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  // G - G + G: 18 states, transfer function G (6 states).
  sim::StateSpace neg = g;
  neg.C = -neg.C;
  neg.D = -neg.D;
  const sim::StateSpace big = sim::Parallel(sim::Parallel(g, neg), g);
  const sim::StateSpace m = MinimalRealization(big, 1e-9);
  EXPECT_EQ(m.NumStates(), 6);
  EXPECT_TRUE(test::CompareComplexSets(sim::Poles(m), sim::Poles(g), 1e-9));
  const Eigen::VectorXd w = sim::LogSpace(1e-1, 1e3, 50);
  const Eigen::VectorXcd a = sim::FrequencyResponseSiso(m, w), b = sim::FrequencyResponseSiso(g, w);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff(), 1e-10);
}

TEST(OptimalInverse, InverseSystemTimesModelIsIdentity) {
  sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  g.D(0, 0) = 0.5;
  const sim::StateSpace gi = InverseSystem(g);
  const Eigen::VectorXd w = sim::LogSpace(1e-1, 1e3, 50);
  const Eigen::VectorXcd a = sim::FrequencyResponseSiso(g, w), b = sim::FrequencyResponseSiso(gi, w);
  EXPECT_LT((a.cwiseProduct(b) - Eigen::VectorXcd::Ones(w.size())).cwiseAbs().maxCoeff(), 1e-9);
  g.D(0, 0) = 0.0;
  EXPECT_THROW(InverseSystem(g), InputError);
}

TEST(OptimalInverse, PoleOnTheImaginaryAxisViolatesAssumption1) {
  sim::Zpk z = test::StmModelX();
  z.poles[0] = {0.0, 31.326};
  z.poles[1] = {0.0, -31.326};
  const sim::StateSpace g = sim::ZpkToStateSpace(z);
  try {
    DesignOptimalInverse(g, ZouDevasiaWeights(WeightOptions{}), 1.0 / 400.0);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("Assumption 1"), std::string::npos) << e.what();
    EXPECT_NE(e.What().find("pole"), std::string::npos) << e.what();
    EXPECT_NE(e.Value().find("31.32"), std::string::npos) << e.what();  // the offending pole
  }
}

TEST(OptimalInverse, ZeroOnTheImaginaryAxisViolatesAssumption1) {
  sim::Zpk z = test::StmModelX();
  z.zeros[2] = {0.0, 30.434};
  z.zeros[3] = {0.0, -30.434};
  const sim::StateSpace g = sim::ZpkToStateSpace(z);
  try {
    DesignOptimalInverse(g, ZouDevasiaWeights(WeightOptions{}), 1.0 / 400.0);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("Assumption 1"), std::string::npos) << e.what();
    EXPECT_NE(e.What().find("zero"), std::string::npos) << e.what();
  }
}

TEST(OptimalInverse, NonPositiveRhoIsRejected) {
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  const InverseWeights w = ZouDevasiaWeights(WeightOptions{});
  EXPECT_THROW(DesignOptimalInverse(g, w, 0.0), InputError);
  EXPECT_THROW(DesignOptimalInverse(g, w, -1.0), InputError);
  WeightOptions bad;
  bad.rho = 0.0;
  EXPECT_THROW(bad.Validate(), InputError);
  EXPECT_THROW(ZouDevasiaWeights(bad), InputError);
}

TEST(OptimalInverse, NegativeHighFrequencyWeightViolatesAssumption2) {
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  InverseWeights w = ZouDevasiaWeights(WeightOptions{});
  w.R_o.C = -w.R_o.C;
  w.R_o.D = -w.R_o.D;  // R(j inf) < 0, G_rq(j inf) = R(j inf) < 0
  try {
    DesignOptimalInverse(g, w, 1.0 / 400.0);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("Assumption 2"), std::string::npos) << e.what();
  }
}

TEST(OptimalInverse, WeightWithAPoleOnTheAxisViolatesAssumption3) {
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  InverseWeights w = ZouDevasiaWeights(WeightOptions{});
  sim::Zpk q;
  q.zeros = {{-1, 0}};
  q.poles = {{0, 0}};
  w.Q = sim::ZpkToStateSpace(q);
  EXPECT_THROW(DesignOptimalInverse(g, w, 1.0 / 400.0), InputError);
}

TEST(CompareWeights, RatiosAndTheirEdgesSolveTheClosedFormOfEquation28) {
  // r_o(jw) = (1 + w^2/a^2) / (1 + w^2/b^2) (real, >= 1), q = 1/r_o, r = rho r_o:
  // |q| / |r| = 1 / (rho r_o^2), |r| / |q| = rho r_o^2. A ratio c is reached where
  // r_o = R, i.e. w^2 = (R - 1) / (1/a^2 - R/b^2).
  const WeightOptions o;  // a = 4, b = 80 rad/ms, rho = 1/400
  const double a = o.r_zero_rad_per_ms, b = o.r_pole_rad_per_ms, rho = o.rho;
  auto r_o = [&](double w) { return (1.0 + w * w / (a * a)) / (1.0 + w * w / (b * b)); };
  auto w_at = [&](double R) { return std::sqrt((R - 1.0) / (1.0 / (a * a) - R / (b * b))); };
  const double ratio = 10.0, w_low = 6.0, w_high = 60.0;
  const WeightDominance d = CompareWeights(ZouDevasiaWeights(o), rho, w_low, w_high, ratio);
  // One-frequency evaluations of O(1..1e3) values: a few eps relative.
  EXPECT_NEAR(d.q_over_r_at_low, 1.0 / (rho * r_o(w_low) * r_o(w_low)), 1e-12 * d.q_over_r_at_low);
  EXPECT_NEAR(d.r_over_q_at_high, rho * r_o(w_high) * r_o(w_high), 1e-12 * d.r_over_q_at_high);
  // Edges bisected to 1e-15 relative (sim::MagnitudeCrossings).
  ASSERT_TRUE(d.q_over_r_edge_rad_per_ms.has_value());
  ASSERT_TRUE(d.r_over_q_edge_rad_per_ms.has_value());
  EXPECT_NEAR(*d.q_over_r_edge_rad_per_ms, w_at(1.0 / std::sqrt(rho * ratio)), 1e-10);
  EXPECT_NEAR(*d.r_over_q_edge_rad_per_ms, w_at(std::sqrt(ratio / rho)), 1e-10);
  // |r| / |q| <= rho (b/a)^4 = 400 everywhere: a ratio of 1000 is never reached.
  EXPECT_FALSE(CompareWeights(ZouDevasiaWeights(o), rho, w_low, w_high, 1000.0).r_over_q_edge_rad_per_ms);
}

}  // namespace
}  // namespace spm::design
