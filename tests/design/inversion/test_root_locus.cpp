// Root locus of the optimal-inverse filter over rho (Zou & Devasia Lemma 4, Fig. 4).
#include "spm/design/inversion/root_locus.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/interconnect.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using sim::Complex;
using sim::ComplexVector;


class RootLocusX : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    g_ = new sim::StateSpace(sim::ZpkToStateSpace(test::StmModelX()));
    w_ = new InverseWeights(ZouDevasiaWeights(WeightOptions{}));
    locus_ = new RootLocus(ComputeRootLocus(*g_, *w_));
  }
  static void TearDownTestSuite() {
    delete locus_;
    delete w_;
    delete g_;
  }
  static sim::StateSpace* g_;
  static InverseWeights* w_;
  static RootLocus* locus_;
};
sim::StateSpace* RootLocusX::g_ = nullptr;
InverseWeights* RootLocusX::w_ = nullptr;
RootLocus* RootLocusX::locus_ = nullptr;

TEST(MatchNearest, RecoversAPermutationAndPrefersTheMinimalTotalDisplacement) {
  const ComplexVector a = {{0, 0}, {1, 0}, {2, 0}, {3, 1}};
  const ComplexVector b = {{3.1, 1}, {0.1, 0}, {2.05, 0}, {1.02, 0}};
  const std::vector<int> m = MatchNearest(a, b);
  EXPECT_EQ(m, (std::vector<int>{1, 3, 2, 0}));
  // Greedy nearest-first would pair a0 -> b0 (0.4) and leave a1 -> b1 (1.0); the optimum is 0.5+0.6.
  const std::vector<int> m2 = MatchNearest({{0, 0}, {1, 0}}, {{0.4, 0}, {-0.5, 0}});
  EXPECT_EQ(m2, (std::vector<int>{1, 0}));
  EXPECT_THROW(MatchNearest({{0, 0}, {1, 0}}, {{0, 0}}), InputError);
}

TEST_F(RootLocusX, HasSixteenContinuousBranchesOverTheWholeRhoRange) {
  const RootLocus& rl = *locus_;
  std::cout << "[ diag ] rho values " << rl.rho.size() << " refined " << rl.num_refined << "\n";
  ASSERT_EQ(rl.poles.cols(), 16);
  EXPECT_DOUBLE_EQ(rl.rho.front(), 1e-8);
  EXPECT_DOUBLE_EQ(rl.rho.back(), 1e4);
  double worst = 0.0;
  for (Eigen::Index k = 1; k < rl.poles.rows(); ++k) {
    EXPECT_GT(rl.rho[k], rl.rho[k - 1]);
    for (Eigen::Index b = 0; b < 16; ++b) {
      const Complex p0 = rl.poles(k - 1, b), p1 = rl.poles(k, b);
      worst = std::max(worst, std::abs(p1 - p0) / std::max(1.0, std::abs(p0)));
    }
  }
  std::cout << "[ diag ] largest relative step " << worst << "\n";
  // The refinement bisects to depth 8 until every step is below max_step_rel = 0.05.
  EXPECT_LE(worst, RootLocusOptions{}.max_step_rel);
}

TEST_F(RootLocusX, NoBranchCrossesTheImaginaryAxisAndEveryRowIsFourFoldSymmetric) {
  const RootLocus& rl = *locus_;
  double min_re = 1e300, sym = 0.0, sym_rho = 0.0;
  for (Eigen::Index k = 0; k < rl.poles.rows(); ++k) {
    ComplexVector row;
    for (Eigen::Index b = 0; b < rl.poles.cols(); ++b) {
      row.push_back(rl.poles(k, b));
      min_re = std::min(min_re, std::abs(rl.poles(k, b).real()));
    }
    const double r = FourFoldSymmetryResidual(row);
    if (r > sym) {
      sym = r;
      sym_rho = rl.rho[k];
    }
  }
  std::cout << "[ diag ] min |Re| on the locus " << min_re << ", symmetry residual " << sym << " at rho "
            << sym_rho << "\n";
  EXPECT_GT(min_re, 1e-4);
  // Near the ends the branches pair up into near-double roots (+-80 twice as rho -> 0, +-4 twice
  // as rho -> inf), which QZ resolves only to ~sqrt(eps) relative: tolerance 1e-6.
  EXPECT_LT(sym, 1e-6);
}

void PrintLimit(const char* name, const Lemma4Limit& l) {
  for (size_t i = 0; i < l.expected.size(); ++i) {
    std::cout << "[ diag ] " << name << " rho " << l.rho << " expected " << l.expected[i] << " got " << l.matched[i]
              << " d " << l.distance[i] << "\n";
  }
  for (const auto& u : l.unmatched) std::cout << "[ diag ] " << name << " unmatched " << u << "\n";
}

TEST_F(RootLocusX, StartsAtTheZerosOfGAndGMirrorAndQAndThePolesOfR) {
  // Lemma 4, rho -> 0: 12 finite limits (4 zeros of G, 4 of G(-s), +-80 of Q, +-80 of R);
  // the remaining 4 branches go to infinity (like rho^(-1/4)).
  const Lemma4Limit& s = locus_->start;
  const Lemma4Limit& lim = locus_->start_limit;
  PrintLimit("start", s);
  PrintLimit("start_limit", lim);
  ASSERT_EQ(s.expected.size(), 12u);
  EXPECT_EQ(s.unmatched.size(), 4u);
  ASSERT_EQ(lim.expected.size(), 12u);
  ASSERT_EQ(lim.unmatched.size(), 4u);
  // At the first grid point rho = 1e-8 the simple limits (zeros of G and G(-s) nearest the axis)
  // are within 1e-3, but the double limits +-80 approach only like sqrt(rho): 0.47 relative.
  EXPECT_LT(s.max_distance, 0.5);
  // At rho = 1e-16: the double limits are at sqrt(1e-8) of their 1e-8 distance (80 +- 0.007i).
  EXPECT_LT(lim.max_distance, 1e-3);
  for (const auto& u : lim.unmatched) EXPECT_GT(std::abs(u), 1e3);
  EXPECT_LT(lim.max_distance, s.max_distance);
}

TEST_F(RootLocusX, EndsAtThePolesOfGAndGMirrorAndQAndTheZerosOfR) {
  // Lemma 4, rho -> inf: 16 finite limits (6 + 6 poles of G and G(-s), +-4 of Q, +-4 of R).
  const Lemma4Limit& e = locus_->end;
  const Lemma4Limit& lim = locus_->end_limit;
  PrintLimit("end", e);
  PrintLimit("end_limit", lim);
  ASSERT_EQ(e.expected.size(), 16u);
  EXPECT_EQ(e.unmatched.size(), 0u);
  EXPECT_LT(e.max_distance, 0.05);  // rho = 1e4: the double limit +-4 is at 4 +- 0.12
  EXPECT_LT(lim.max_distance, 1e-4);  // rho = 1e12: 4 +- 1e-5
}

TEST_F(RootLocusX, PassesThroughTheMinimalFilterPolesAtRhoOneOver400) {
  const OptimalInverse inv = DesignOptimalInverse(*g_, *w_, 1.0 / 400.0);
  EXPECT_TRUE(test::CompareComplexSets(OptimalInversePolesAt(*g_, *w_, 1.0 / 400.0), inv.poles, 1e-9));
}

TEST_F(RootLocusX, EveryRowEqualsTheQzZerosOfItsRho) {
  // The rows between the grid ends come from the deflated QR (GrqFamily::Zeros), the ends and
  // OptimalInversePolesAt from the QZ iteration on the whole pencil: a second algorithm. Away
  // from the near-double roots at the ends (they split like sqrt(rho)) both agree to round-off
  // amplified by the rotation's 1 / cosine (<= 1e6): 1e-9 relative.
  const RootLocus& rl = *locus_;
  double worst = 0.0;
  for (size_t k = 0; k < rl.rho.size(); ++k) {
    sim::ComplexVector row(static_cast<size_t>(rl.poles.cols()));
    for (Eigen::Index b = 0; b < rl.poles.cols(); ++b) row[static_cast<size_t>(b)] = rl.poles(static_cast<Eigen::Index>(k), b);
    worst = std::max(worst, MatchedRelativeDistance(row, OptimalInversePolesAt(*g_, *w_, rl.rho[k])));
  }
  std::cout << "[ diag ] locus rows vs QZ: worst relative distance " << worst << "\n";
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(MatchedRelativeDistance(
                [&] {
                  sim::ComplexVector row;
                  for (Eigen::Index b = 0; b < rl.poles.cols(); ++b) row.push_back(rl.poles(0, b));
                  return row;
                }(),
                OptimalInversePolesAt(*g_, *w_, rl.rho.front())),
            0.0);  // the first row is QZ itself
}

TEST_F(RootLocusX, IsTheSameBitForBitOnOneAndOnThreeWorkerThreads) {
  // The base rows are computed on the workers into their own slots and walked in order after:
  // the thread count must not change a single branch point (nor the refinement it triggers).
  RootLocusOptions one, three;
  one.threads = 1;
  three.threads = 3;
  const RootLocus a = ComputeRootLocus(*g_, *w_, one);
  const RootLocus b = ComputeRootLocus(*g_, *w_, three);
  ASSERT_EQ(a.rho, b.rho);
  ASSERT_EQ(a.poles.rows(), b.poles.rows());
  EXPECT_TRUE((a.poles.array() == b.poles.array()).all());
  EXPECT_EQ(a.num_refined, b.num_refined);
}

TEST_F(RootLocusX, BadRhoRangeIsRejected) {
  RootLocusOptions o;
  o.rho_min = 0.0;
  EXPECT_THROW(ComputeRootLocus(*g_, *w_, o), InputError);
  o.rho_min = 1.0;
  o.rho_max = 0.5;
  EXPECT_THROW(ComputeRootLocus(*g_, *w_, o), InputError);
  EXPECT_THROW(OptimalInversePolesAt(*g_, *w_, -1.0), InputError);
  RootLocusOptions negative_threads;
  negative_threads.threads = -1;
  EXPECT_THROW(ComputeRootLocus(*g_, *w_, negative_threads), InputError);
}

TEST(MatchedRelativeDistance, IsTheWorstDisplacementAfterMatchingRelativeToTheLargerOfOneAndThePoint) {
  // a = {1 + i, -3, 0.5}; b the same points permuted with -3 moved by 0.03 and 0.5 by 0.2:
  // relative displacements 0, 0.03 / 3 = 0.01 and 0.2 / max(1, 0.5) = 0.2.
  const ComplexVector a = {Complex(1.0, 1.0), Complex(-3.0, 0.0), Complex(0.5, 0.0)};
  const ComplexVector b = {Complex(0.7, 0.0), Complex(-2.97, 0.0), Complex(1.0, 1.0)};
  EXPECT_NEAR(MatchedRelativeDistance(a, b), 0.2, 1e-15);
  EXPECT_NEAR(MatchedRelativeDistance({a[0], a[1]}, {b[1], b[2]}), 0.01, 1e-15);
  EXPECT_EQ(MatchedRelativeDistance({}, {}), 0.0);
  EXPECT_EQ(MatchedRelativeDistance(a, {b[0]}), 1e300);
}

TEST_F(RootLocusX, QzCrosscheckOfTheMinimalFilterPolesAgreesAndSeesAMovedPole) {
  const OptimalInverse inv = DesignOptimalInverse(*g_, *w_, 1.0 / 400.0);
  const PoleCrosscheck c = CrosscheckPolesByQz(*g_, *w_, 1.0 / 400.0, inv.poles);
  // Two algorithms on the same 16 poles (test_optimal_inverse: both match the Chang-Letov
  // polynomial to 1e-6 relative).
  EXPECT_EQ(c.qz_count, 16u);
  EXPECT_LT(c.worst_relative_distance, 1e-6);
  // One pole moved by 1e-3 along the real axis: the cross-check reports 1e-3 / max(1, |p|).
  ComplexVector moved = inv.poles;
  moved[0] += Complex(1e-3, 0.0);
  const PoleCrosscheck m = CrosscheckPolesByQz(*g_, *w_, 1.0 / 400.0, moved);
  EXPECT_NEAR(m.worst_relative_distance, 1e-3 / std::max(1.0, std::abs(inv.poles[0])), 1e-6);
}

// The branch points by a second algorithm: Eigen's QZ (Hessenberg-triangular reduction at every
// rho) on the unreduced Rosenbrock pencil of G_rq = rho R_o + G~ Q G built here, against the
// library's one-time reduction + LAPACK QZ iteration (issue 17, target 3).
ComplexVector ZerosByEigenQz(const sim::StateSpace& g, const InverseWeights& w, double rho) {
  const sim::StateSpace gqg = sim::Series(sim::Series(g, w.Q), sim::ParaConjugate(g));
  sim::StateSpace r = w.R_o;
  r.B *= rho;
  r.D *= rho;
  const sim::StateSpace grq = sim::Parallel(r, gqg);
  const int n = grq.NumStates();
  const double c = 1.0 / (1.0 + rho);
  Eigen::MatrixXd M(n + 1, n + 1), E = Eigen::MatrixXd::Zero(n + 1, n + 1);
  M << grq.A, grq.B * c, grq.C, grq.D * c;
  E.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> ges(M, E, false);
  std::vector<std::pair<double, Complex>> ev;
  for (Eigen::Index i = 0; i <= n; ++i) {
    const bool infinite = ges.betas()(i) == 0.0;
    const Complex v = infinite ? Complex(kInfinitePole, 0.0) : ges.alphas()(i) / ges.betas()(i);
    ev.emplace_back(infinite ? kInfinitePole : std::abs(v), v);
  }
  std::sort(ev.begin(), ev.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  ComplexVector out;
  for (int i = 0; i < n; ++i) out.push_back(ev[i].second);
  return out;
}

TEST_F(RootLocusX, BranchPointsEqualEigenQzOnTheUnreducedPencilOverThePlottedRhoRange) {
  // Both are backward stable on orthogonally equivalent O(1) pencils: over rho = 1e-8 .. 1e4 (the
  // Fig. 4 grid) the points agree to 1e-6 relative, the symmetry test's tolerance. (Beyond, at the
  // Lemma 4 check points 1e-16 and 1e12, the rho-dependent entries reach round-off and the
  // near-double roots +-80, +-4 split by round-off in either algorithm: the Lemma 4 tests cover
  // those.)
  constexpr double kTol = 1e-6;
  double worst = 0.0;
  for (double lr = -8.0; lr <= 4.0; lr += 0.25) {
    const double rho = std::pow(10.0, lr);
    const ComplexVector lib = OptimalInversePolesAt(*g_, *w_, rho), ref = ZerosByEigenQz(*g_, *w_, rho);
    ASSERT_EQ(lib.size(), ref.size());
    // Branches running to infinity (|p| > 1e3 at the ends) are compared relative to themselves.
    const double d = MatchedRelativeDistance(ref, lib);
    worst = std::max(worst, d);
    EXPECT_LT(d, kTol) << "rho " << rho;
  }
  std::cout << "[ diag ] worst relative distance to Eigen QZ " << worst << "\n";
}

TEST(FiniteLocusPoints, ListsBranchByBranchWithoutThePointsAtInfinity) {
  RootLocus locus;
  locus.rho = {0.1, 1.0, 10.0};
  locus.poles.resize(3, 2);
  locus.poles << Complex(-1.0, 0.0), Complex(kInfinitePole, 0.0),  //
      Complex(-2.0, 1.0), Complex(-5.0, 0.0),                       //
      Complex(-3.0, 2.0), Complex(0.0, -kInfinitePole);
  const std::vector<LocusPoint> p = FiniteLocusPoints(locus);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0].branch, 0);
  EXPECT_EQ(p[0].rho, 0.1);
  EXPECT_EQ(p[2].pole, Complex(-3.0, 2.0));
  EXPECT_EQ(p[3].branch, 1);
  EXPECT_EQ(p[3].rho, 1.0);
  EXPECT_EQ(p[3].pole, Complex(-5.0, 0.0));
}

}  // namespace
}  // namespace spm::design
