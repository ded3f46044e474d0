// Preview-based optimal inverse (Zou & Devasia Section II-C, IV-B, eq. (30), Figs. 5-7).
#include "spm/design/inversion/preview.h"

#include <gtest/gtest.h>

#include <iostream>
#include <memory>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using sim::Complex;



struct Axis {
  sim::StateSpace g;
  OptimalInverse inv;
  StableUnstableSplit split;
  SampledSignal y_d;
  std::unique_ptr<PreviewEngine> engine;
  std::unique_ptr<FrequencyDomainPreview> freq;
  PreviewAnalysis analysis;

  Axis(const sim::Zpk& model, bool x_axis) {
    g = sim::ZpkToStateSpace(model);
    inv = DesignOptimalInverse(g, ZouDevasiaWeights(WeightOptions{}), 1.0 / 400.0);
    split = SplitStableUnstable(inv.g_opt);
    TrajectoryOptions t;  // 250 Hz, 4000 samples per 4 ms period (h = 1 us), 8 lines
    const RasterTrajectory r = RasterScan(t);
    y_d = x_axis ? r.x : r.y;
    engine = std::make_unique<PreviewEngine>(g, split, y_d);
    freq = std::make_unique<FrequencyDomainPreview>(g, inv.g_opt, split, y_d);
    analysis = AnalyzePreview(g, inv.poles, split, y_d.values.cwiseAbs().maxCoeff(), PreviewOptions{});
  }
};

class PreviewTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    x_ = new Axis(test::StmModelX(), true);
    y_ = new Axis(test::StmModelY(), false);
  }
  static void TearDownTestSuite() {
    delete x_;
    delete y_;
  }
  static Axis* x_;
  static Axis* y_;
};
Axis* PreviewTest::x_ = nullptr;
Axis* PreviewTest::y_ = nullptr;

TEST_F(PreviewTest, RuleOfThumbFromTheNearestPoleIsTwentyMilliseconds) {
  const PreviewAnalysis& a = x_->analysis;
  std::cout << "[ diag ] " << a.dominance_reasoning << "\n";
  // Section IV-B: L_min = 0.202 rad/ms (3 digits printed), 4/0.202 "= 20 ms" (19.8).
  EXPECT_NEAR(a.l_min_rad_per_ms, 0.202, 1e-3);
  EXPECT_NEAR(a.tp_rule_lmin_ms, 4.0 / 0.202, 0.05);
  EXPECT_EQ(a.unstable_poles_rad_per_ms.size(), 8u);
}

TEST_F(PreviewTest, DominantUnstablePoleIsThePairAtOnePointZeroFourEightEight) {
  const PreviewAnalysis& a = x_->analysis;
  // Section IV-B: the nearest pair has C_u V_p ~ 0; the next pair 1.0488 +- 24.645i sets
  // 4/1.0488 = 3.81 ms.
  // Tolerance 1e-3 (see test_optimal_inverse: the model is printed to 3 decimals).
  EXPECT_NEAR(a.dominant_unstable_pole_rad_per_ms.real(), 1.0488, 1e-3);
  EXPECT_NEAR(std::abs(a.dominant_unstable_pole_rad_per_ms.imag()), 24.645, 1e-3);
  EXPECT_NEAR(a.tp_rule_dominant_ms, 3.81, 5e-3);
  ASSERT_GE(a.modes.size(), 2u);
  EXPECT_LT(a.modes[0].relative_weight, 0.05);  // the pair nearest the axis carries almost nothing
}

TEST_F(PreviewTest, TimeDomainInverseInputMatchesTheFrequencyDomainFilter) {
  for (const Axis* ax : {x_, y_}) {
    const Eigen::VectorXd& td = ax->engine->UOpt();
    const Eigen::VectorXd& fd = ax->freq->UOpt();
    const double rel = (td - fd).cwiseAbs().maxCoeff() / fd.cwiseAbs().maxCoeff();
    const double rel_y = (ax->engine->YOpt() - ax->freq->YOpt()).cwiseAbs().maxCoeff() /
                         ax->freq->YOpt().cwiseAbs().maxCoeff();
    std::cout << "[ diag ] u_opt time vs frequency domain: " << rel << ", y_opt: " << rel_y
              << ", |u_opt|_inf = " << fd.cwiseAbs().maxCoeff() << " V"
              << ", |y_opt - y_d|_inf = " << (ax->engine->YOpt() - ax->y_d.values).cwiseAbs().maxCoeff() << "\n";
    // Aliasing of the sampled piecewise-linear y_d (spectrum ~ 1/k^2) is O(1/N^2) ~ 1e-7 here.
    EXPECT_LT(rel, 1e-5);
    EXPECT_LT(rel_y, 1e-5);
  }
}

TEST_F(PreviewTest, FinitePreviewInputTendsToTheOptimalInverse) {
  const PreviewEngine& e = *x_->engine;
  double prev = 1e300;
  for (double tp : {0.5, 2.0, 8.0, 32.0, 128.0}) {
    const PreviewSweepPoint p = e.Errors(tp);
    std::cout << "[ diag ] T_p " << tp << " E_i " << p.e_i << " E_o " << p.e_o << "\n";
    EXPECT_LT(p.e_i, prev);
    prev = p.e_i;
  }
  EXPECT_LT(prev, 1e-8);  // e^{-0.202 * 128} ~ 6e-12 times the weak mode
  const PreviewEngine::Finite f = e.Evaluate(128.0);
  EXPECT_TRUE(test::CompareMatrices(f.u, e.UOpt(), 1e-8));
}

TEST_F(PreviewTest, ZeroPreviewKeepsOnlyTheStablePart) {
  // T_p = 0: u~ = u^s + D_u y_d = u^s (all of D in the stable part).
  const PreviewEngine::Finite f = x_->engine->Evaluate(0.0);
  EXPECT_TRUE(test::CompareMatrices(f.u, x_->engine->UStable(), 1e-12));
}

TEST_F(PreviewTest, InputAndOutputErrorsAgreeBetweenTimeAndFrequencyDomainPaths) {
  // E_i, E_o of eq. (30): recursion with the e^{-A_u T_p} correction vs the closed-form
  // truncated-kernel transfer function; the brief's requirement 1e-3 absolute.
  for (const Axis* ax : {x_, y_}) {
    double worst_i = 0.0, worst_o = 0.0;
    for (double tp : {0.05, 0.24, 0.26, 1.0, 3.81, 4.0, 10.0}) {
      const PreviewSweepPoint t = ax->engine->Errors(tp);
      const PreviewSweepPoint f = ax->freq->Errors(t.tp_ms);
      worst_i = std::max(worst_i, std::abs(t.e_i - f.e_i));
      worst_o = std::max(worst_o, std::abs(t.e_o - f.e_o));
      std::cout << "[ diag ] T_p " << t.tp_ms << " E_i " << t.e_i << " (freq " << f.e_i << ") E_o " << t.e_o
                << " (freq " << f.e_o << ")\n";
    }
    EXPECT_LT(worst_i, 1e-3);
    EXPECT_LT(worst_o, 1e-3);
  }
}

TEST_F(PreviewTest, SweepCoversSixtyLogSpacedPreviewTimesOnBothAxes) {
  for (const Axis* ax : {x_, y_}) {
    const std::vector<PreviewSweepPoint> sweep = SweepPreview(*ax->engine, DefaultPreviewTimesMs());
    ASSERT_EQ(sweep.size(), 60u);
    EXPECT_NEAR(sweep.front().tp_ms, 0.05, 1e-3);
    EXPECT_NEAR(sweep.back().tp_ms, 10.0, 1e-3);
    EXPECT_GT(sweep.front().e_i, 10 * sweep.back().e_i);
    EXPECT_GT(sweep.front().e_o, 10 * sweep.back().e_o);
  }
}

TEST_F(PreviewTest, Lemma7PreviewTimeBoundsTheOutputError) {
  const PreviewAnalysis& a = x_->analysis;
  std::cout << "[ diag ] Lemma 7: alpha " << a.alpha << " beta " << a.beta << " K1 " << a.K1 << " K2 " << a.K2
            << " K_y " << a.K_y << " K_bar " << a.K_bar << " T_p* " << a.tp_bound_ms << " ms\n";
  ASSERT_GT(a.tp_bound_ms, 0.0);
  EXPECT_GE(a.K1, 1.0);
  EXPECT_GE(a.K2, 1.0);
  // (25): at T_p = T_p* the output error is below eps = 0.01 angstrom.
  const PreviewEngine::Finite f = x_->engine->Evaluate(a.tp_bound_ms);
  EXPECT_LE((f.y - x_->engine->YOpt()).cwiseAbs().maxCoeff(), a.epsilon);
}

TEST_F(PreviewTest, YAxisAnalysisRuns) {
  const PreviewAnalysis& a = y_->analysis;
  std::cout << "[ diag ] y: " << a.dominance_reasoning << " T_p* " << a.tp_bound_ms << "\n";
  EXPECT_GT(a.l_min_rad_per_ms, 0.0);
  EXPECT_GT(a.tp_rule_lmin_ms, 0.0);
}

TEST_F(PreviewTest, NegativePreviewTimeIsRejected) {
  EXPECT_THROW(x_->engine->Errors(-0.1), InputError);
  EXPECT_THROW(x_->freq->Errors(-0.1), InputError);
  PreviewOptions o;
  o.tp_ms = {1.0, -2.0};
  EXPECT_THROW(o.Validate(), InputError);
  o = PreviewOptions{};
  o.epsilon = 0.0;
  EXPECT_THROW(o.Validate(), InputError);
}

TEST(PreviewTimeFitsSampleGrid, AcceptsUpToTwoToTheThirtyOneMinusOneSamples) {
  EXPECT_TRUE(PreviewTimeFitsSampleGrid(4.0, 1e-3));
  EXPECT_TRUE(PreviewTimeFitsSampleGrid(2147483647.0, 1.0));
  EXPECT_FALSE(PreviewTimeFitsSampleGrid(2147483648.0, 1.0));
  EXPECT_FALSE(PreviewTimeFitsSampleGrid(1.0, 0.0));
  EXPECT_FALSE(PreviewTimeFitsSampleGrid(1.0, -1e-3));
  EXPECT_FALSE(PreviewTimeFitsSampleGrid(std::nan(""), 1e-3));
}

TEST_F(PreviewTest, APreviewCaseReportsItsDistanceFromTheOptimalInverseAsEquation30Does) {
  // E_i = ||u_opt - u~||_inf / ||u_opt||_inf (eq. (30)): the case's max input error divided by
  // ||u_opt||_inf is E_i (Errors uses the correction recursion, not the full u~); likewise E_o.
  const PreviewEngine& e = *x_->engine;
  const PreviewCase c = EvaluatePreviewCase(e, 0.26);
  EXPECT_NEAR(c.max_input_error_v / e.UOpt().cwiseAbs().maxCoeff(), c.errors.e_i, 1e-9 * c.errors.e_i);
  EXPECT_NEAR(c.max_output_difference_angstrom / e.YOpt().cwiseAbs().maxCoeff(), c.errors.e_o,
              1e-9 * c.errors.e_o);
  // The frequency-domain path at the same (rounded) T_p: aliasing O(1/N^2), see above.
  const PreviewEngine::Finite f = x_->freq->Evaluate(c.errors.tp_ms);
  const double u_scale = x_->freq->UOpt().cwiseAbs().maxCoeff();
  EXPECT_NEAR(c.max_input_error_v / u_scale, (f.u - x_->freq->UOpt()).cwiseAbs().maxCoeff() / u_scale, 1e-3);
}

TEST_F(PreviewTest, CheckedSweepAgreesWithTheFrequencyDomainPathOnBothAxes) {
  for (const Axis* ax : {x_, y_}) {
    const CheckedPreviewSweep s = SweepPreviewChecked(*ax->engine, *ax->freq, {0.05, 0.26, 4.0});
    ASSERT_EQ(s.time_domain.size(), 3u);
    ASSERT_EQ(s.frequency_domain.size(), 3u);
    // The brief's requirement (as above): 1e-3 absolute.
    EXPECT_LT(s.max_e_i_difference, 1e-3);
    EXPECT_LT(s.max_e_o_difference, 1e-3);
    // E_i falls with the preview time on both paths (Fig. 6).
    EXPECT_GT(s.time_domain[0].e_i, s.time_domain[2].e_i);
    EXPECT_GT(s.frequency_domain[0].e_i, s.frequency_domain[2].e_i);
  }
}

TEST(InvertByDcGain, HoldsAConstantDesiredOutputExactly) {
  // G = 6 / (s + 2): G(0) = 3. A constant y_d = 1.5 needs u = 0.5, and the periodic steady state
  // of G then is 1.5 again.
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, -2.0);
  g.B = Eigen::MatrixXd::Constant(1, 1, 1.0);
  g.C = Eigen::MatrixXd::Constant(1, 1, 6.0);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  SampledSignal y_d;
  y_d.h_ms = 0.1;
  y_d.values = Eigen::VectorXd::Constant(50, 1.5);
  const DcGainInverse d = InvertByDcGain(g, y_d);
  EXPECT_TRUE(test::CompareMatrices(d.u.values, Eigen::VectorXd::Constant(50, 0.5), 1e-15));
  EXPECT_EQ(d.u.h_ms, 0.1);
  EXPECT_TRUE(test::CompareMatrices(d.y, y_d.values, 1e-12));
}

}  // namespace
}  // namespace spm::design
