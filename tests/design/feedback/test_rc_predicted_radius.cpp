// Tests of the RC loop's spectral radius from a predicted dominant pole and two certified counts
// (spm/design/feedback/rc_predicted_radius.h): the count outside any circle and the radius
// against the dense eigenvalues of the full loop (all N - m1 delay states built) for small N,
// against ExactStability's bisection for large N, and the fallback for an unstable loop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "spm/design/feedback/rc_predicted_radius.h"
#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

constexpr double kTs = 1e-4;
// Dense eigenvalues of N clustered poles carry errors of 1e-12..1e-10 (as in
// test_rc_analysis.cpp's kRadiusTol): the structured radius is Newton-refined to ~1e-15.
constexpr double kDenseRadiusTol = 1e-9;

struct Case {
  double krc;
  int m1, m2;
  double fc_hz;
  int N;
};

RcOptions Options(const Case& c) {
  RcOptions o;
  o.krc = c.krc;
  o.m1 = c.m1;
  o.m2 = c.m2;
  o.q_cutoff_hz = c.fc_hz;
  return o;
}

Eigen::VectorXd DenseModuli(const Case& c) {
  const sim::StateSpace cl = RcLoopStateSpace(test::RcStandInPlant(), PidOptions{}, Options(c), c.N);
  return Eigen::EigenSolver<Eigen::MatrixXd>(cl.A, false).eigenvalues().cwiseAbs();
}

// Cases of test_rc_analysis.cpp's dense comparison (leads m1, m2 > 0 included; two unstable).
const std::vector<Case> kCases = {{0.4, 0, 0, 250.0, 20}, {1.1, 6, 7, 2000.0, 50}, {0.4, 6, 0, 250.0, 50},
                                        {0.8, 10, 9, 3000.0, 50}, {0.4, 0, 0, 250.0, 200}};

TEST(CountOutsideRadius, EqualsTheDenseCountOnCirclesBetweenThePoles) {
  const sim::StateSpace T = PidLoopStateSpace(test::RcStandInPlant(), PidOptions{});
  for (const Case& c : kCases) {
    const RcParameters rc = MakeRcParameters(Options(c), c.N, kTs);
    const Eigen::VectorXd dense = DenseModuli(c);
    std::vector<double> moduli(dense.data(), dense.data() + dense.size());
    std::sort(moduli.begin(), moduli.end());
    // Circles midway between distinct moduli above |b| (a nonzero gap: the count is decided).
    int tried = 0;
    for (size_t i = 0; i + 1 < moduli.size(); i += std::max<size_t>(1, moduli.size() / 12)) {
      const double r = 0.5 * (moduli[i] + moduli[i + 1]);
      if (!(r > std::abs(rc.q.b)) || moduli[i + 1] - moduli[i] < 1e-6 * r) continue;
      const long dense_out = static_cast<long>(moduli.size() - (i + 1));
      const RcStability s = CountOutsideRadius(T, rc, r);
      EXPECT_TRUE(s.decided) << "N " << c.N << " r " << r;
      EXPECT_EQ(s.unstable_poles, dense_out) << "N " << c.N << " m2 " << c.m2 << " r " << r;
      ++tried;
    }
    EXPECT_GT(tried, 0) << "N " << c.N;
  }
}

TEST(CountOutsideRadius, RejectsACircleInsideThePoleOfQ) {
  const sim::StateSpace T = PidLoopStateSpace(test::RcStandInPlant(), PidOptions{});
  const RcParameters rc = MakeRcParameters(Options(kCases[0]), 20, kTs);
  EXPECT_THROW(CountOutsideRadius(T, rc, 0.5 * std::abs(rc.q.b)), InputError);
}

TEST(ExactStabilityFromPrediction, EqualsTheDenseSpectralRadiusForSmallN) {
  const sim::StateSpace T = PidLoopStateSpace(test::RcStandInPlant(), PidOptions{});
  for (const Case& c : kCases) {
    const RcParameters rc = MakeRcParameters(Options(c), c.N, kTs);
    const double dense = DenseModuli(c).maxCoeff();
    const RcStability s = ExactStabilityFromPrediction(T, rc);
    EXPECT_TRUE(s.decided);
    EXPECT_EQ(s.stable, dense < 1.0) << "N " << c.N << " m2 " << c.m2;
    EXPECT_TRUE(s.newton_converged);
    EXPECT_NEAR(s.spectral_radius, dense, kDenseRadiusTol * dense) << "N " << c.N << " m2 " << c.m2;
    EXPECT_LE(s.radius_lo, s.spectral_radius);
    EXPECT_GE(s.radius_hi, s.spectral_radius);
    // A stable loop takes the prediction's path (fewer evaluations than the bisection's).
    if (s.stable) {
      EXPECT_LT(s.evaluations, ExactStability(T, rc).evaluations) << "N " << c.N;
    }
  }
}

TEST(ExactStabilityFromPrediction, AgreesWithTheBisectionForLongPeriodsAtAFractionOfItsCost) {
  // N of a slow line: the bisection of ExactStability needs ~25-40 circles, the prediction 3.
  const sim::StateSpace T = PidLoopStateSpace(test::RcStandInPlant(), PidOptions{});
  for (const Case& c : {Case{0.4, 0, 0, 250.0, 2500}, Case{0.4, 2, 1, 1000.0, 1500}}) {
    const RcParameters rc = MakeRcParameters(Options(c), c.N, kTs);
    const RcStability full = ExactStability(T, rc);
    const RcStability fast = ExactStabilityFromPrediction(T, rc);
    EXPECT_EQ(fast.stable, full.stable);
    EXPECT_EQ(fast.unstable_poles, full.unstable_poles);
    EXPECT_EQ(fast.order, full.order);
    EXPECT_TRUE(fast.newton_converged);
    // Both certified to radius_rel_tol around the same largest modulus.
    EXPECT_NEAR(fast.spectral_radius, full.spectral_radius, 2 * RcStabilityOptions{}.radius_rel_tol) << c.N;
    EXPECT_LT(fast.evaluations * 4, full.evaluations) << c.N;
  }
}

TEST(ExactStabilityFromPrediction, FallsBackToTheBisectionForAnUnstableLoop) {
  const sim::StateSpace T = PidLoopStateSpace(test::RcStandInPlant(), PidOptions{});
  const RcParameters rc = MakeRcParameters(Options({5.0, 0, 0, 4000.0, 50}), 50, kTs);
  const RcStability full = ExactStability(T, rc);
  ASSERT_FALSE(full.stable);
  const RcStability fast = ExactStabilityFromPrediction(T, rc);
  EXPECT_FALSE(fast.stable);
  EXPECT_EQ(fast.unstable_poles, full.unstable_poles);
  EXPECT_EQ(fast.spectral_radius, full.spectral_radius);
  int dense_out = 0;
  const Eigen::VectorXd moduli = DenseModuli({5.0, 0, 0, 4000.0, 50});
  for (Eigen::Index i = 0; i < moduli.size(); ++i) dense_out += moduli(i) > 1.0;
  EXPECT_EQ(fast.unstable_poles, dense_out);
}

TEST(ExactStabilityFromPrediction, CountOnlyEqualsExactStabilityCountOnly) {
  const sim::StateSpace T = PidLoopStateSpace(test::RcStandInPlant(), PidOptions{});
  const RcParameters rc = MakeRcParameters(Options(kCases[1]), 50, kTs);
  RcStabilityOptions o;
  o.compute_radius = false;
  const RcStability a = ExactStabilityFromPrediction(T, rc, o), b = ExactStability(T, rc, o);
  EXPECT_EQ(a.stable, b.stable);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_TRUE(std::isnan(a.spectral_radius));
}

}  // namespace
}  // namespace spm::design
