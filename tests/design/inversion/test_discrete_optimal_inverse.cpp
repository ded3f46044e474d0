// The discrete optimal inverse (issue 15, part 2): G~(z) = G^T(1/z), the weights of eq. (28) in z,
// G_opt against its pointwise formula, the split about the unit circle, the exact delay and the
// finite-preview input against its FIR-tap form.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "spm/design/inversion/discrete_optimal_inverse.h"
#include "spm/design/inversion/discrete_preview.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::design {
namespace {

using Cplx = std::complex<double>;

// Rounding of a 6..20-state model evaluated on the circle: relative 1e-9 leaves room for the
// conditioning of the minimal realization (the pointwise formula has none).
constexpr double kFrequencyTol = 1e-8;
// Sample time of the test plant (ms): coarse enough for fast tests, fine enough (w h <= 0.3 rad at
// the 31 rad/ms resonance) for a discrete model near the continuous one.
constexpr double kH = 0.01;
constexpr int kPeriodSamples = 400;  // a 4 ms period, as the 250 Hz raster

// The x model of Zou & Devasia eq. (26) (studies/stm_preview/preview.toml), s in rad/ms.
sim::StateSpace StmX() {
  const std::vector<Cplx> zeros = {{9.274, 41.659}, {9.274, -41.659}, {-2.484, 30.434}, {-2.484, -30.434}};
  const std::vector<Cplx> poles = {{-0.188, 31.326}, {-0.188, -31.326}, {-0.857, 24.570},
                                   {-0.857, -24.570}, {-7.263, 0.0},    {-3.198, 0.0}};
  return sim::ZpkToStateSpace(sim::Zpk{zeros, poles, 29.28, 0.0});
}

Cplx At(const sim::StateSpace& g, double w) {
  return sim::FrequencyResponseSiso(g, Eigen::VectorXd::Constant(1, w))(0);
}

TEST(DiscreteParaConjugate, IsTheConjugateOnTheUnitCircle) {
  const sim::StateSpace g = sim::C2dZoh(StmX(), kH);
  const sim::StateSpace gt = DiscreteParaConjugate(g);
  for (double w : sim::LogSpace(1e-2, std::numbers::pi / kH, 50)) {
    EXPECT_LT(std::abs(At(gt, w) - std::conj(At(g, w))), kFrequencyTol * std::abs(At(g, w))) << w;
  }
}

TEST(DiscreteParaConjugate, RefusesAPoleAtZero) {
  sim::StateSpace g = sim::C2dZoh(StmX(), kH);
  g.A.row(0).setZero();
  g.A.col(0).setZero();
  EXPECT_THROW(DiscreteParaConjugate(g), InputError);
}

TEST(DiscreteZouDevasiaWeights, AreTheClosedFormOnTheCircleAndNearTheContinuousWeights) {
  const WeightOptions o;  // a = 4, b = 80 rad/ms
  const DiscreteWeights dw = DiscreteZouDevasiaWeights(o, kH);
  const double a = o.r_zero_rad_per_ms, b = o.r_pole_rad_per_ms;
  const double k = (std::cosh(b * kH) - 1.0) / (std::cosh(a * kH) - 1.0);
  for (double w : sim::LogSpace(1e-3, std::numbers::pi / kH, 40)) {
    const double closed = k * (std::cosh(a * kH) - std::cos(w * kH)) / (std::cosh(b * kH) - std::cos(w * kH));
    EXPECT_NEAR(std::abs(At(dw.weights.R_o, w) - closed), 0.0, 1e-9 * closed) << w;
    EXPECT_NEAR(std::abs(At(dw.weights.Q, w) - 1.0 / closed), 0.0, 1e-9 / closed) << w;
  }
  EXPECT_NEAR(std::abs(At(dw.weights.R_o, 1e-6)), 1.0, 1e-9);  // gain matched at w = 0
  // The deviation from r_o(jw) = (b/a)^2 (w^2 + a^2) / (w^2 + b^2) is largest at Nyquist:
  const double wn = std::numbers::pi / kH;
  const double at_nyquist = k * (std::cosh(a * kH) + 1.0) / (std::cosh(b * kH) + 1.0);
  const double continuous = (b / a) * (b / a) * (wn * wn + a * a) / (wn * wn + b * b);
  EXPECT_GE(dw.max_r_o_deviation, std::abs(at_nyquist - continuous) / continuous - 1e-12);
  EXPECT_LT(dw.max_r_o_deviation, 0.1);
}

TEST(DesignDiscreteOptimalInverse, EqualsThePointwiseFormulaWithTheDelayAsPreview) {
  const WeightOptions o;
  const DiscreteWeights dw = DiscreteZouDevasiaWeights(o, kH);
  sim::StateSpace g = sim::C2dZoh(StmX(), kH);
  g.input_delay_samples = 3;
  const DiscreteOptimalInverse inv = DesignDiscreteOptimalInverse(g, dw.weights, o.rho);
  EXPECT_EQ(inv.delay_samples, 3);
  EXPECT_LT(inv.symmetry_residual, 1e-8);
  for (double w : sim::LogSpace(1e-2, 0.999 * std::numbers::pi / kH, 60)) {
    const Cplx gw = At(g, w);  // with the delay e^{-j w h n_d}
    const double q = std::abs(At(dw.weights.Q, w)), r = o.rho * std::abs(At(dw.weights.R_o, w));
    const Cplx expected = std::conj(gw) * q / (r + std::norm(gw) * q);
    const Cplx got = std::exp(Cplx(0.0, w * kH * 3)) * At(inv.g1_opt, w);  // z^{n_d} G_1,opt
    EXPECT_LT(std::abs(got - expected), kFrequencyTol * std::max(1.0, std::abs(expected))) << w;
  }
}

TEST(SplitInsideOutsideUnitCircle, SumsToTheInverseWithPolesOnEachSide) {
  const WeightOptions o;
  const DiscreteWeights dw = DiscreteZouDevasiaWeights(o, kH);
  const DiscreteOptimalInverse inv = DesignDiscreteOptimalInverse(sim::C2dZoh(StmX(), kH), dw.weights, o.rho);
  const StableUnstableSplit s = SplitInsideOutsideUnitCircle(inv.g1_opt);
  EXPECT_LT(s.sylvester_residual, 1e-10);
  for (const auto& p : sim::Poles(s.stable)) EXPECT_LT(std::abs(p), 1.0);
  for (const auto& p : sim::Poles(s.unstable)) EXPECT_GT(std::abs(p), 1.0);
  EXPECT_EQ(s.unstable.NumStates(), static_cast<int>(inv.unstable_poles.size()));
  for (double w : sim::LogSpace(1e-2, std::numbers::pi / kH, 40)) {
    EXPECT_LT(std::abs(At(s.stable, w) + At(s.unstable, w) - At(inv.g1_opt, w)),
              kFrequencyTol * std::max(1.0, std::abs(At(inv.g1_opt, w))));
  }
}

/// A periodic cosine of `cycles` cycles per period, sampled at kH.
SampledSignal Cosine(int cycles) {
  SampledSignal y;
  y.h_ms = kH;
  y.values.resize(kPeriodSamples);
  for (int k = 0; k < kPeriodSamples; ++k) y.values(k) = std::cos(2.0 * std::numbers::pi * cycles * k / kPeriodSamples);
  return y;
}

struct Fixture {
  WeightOptions o;
  DiscreteWeights dw = DiscreteZouDevasiaWeights(o, kH);
  sim::StateSpace g = sim::C2dZoh(StmX(), kH);
  DiscreteOptimalInverse inv;
  StableUnstableSplit split;
  explicit Fixture(int delay) {
    g.input_delay_samples = delay;
    inv = DesignDiscreteOptimalInverse(g, dw.weights, o.rho);
    split = SplitInsideOutsideUnitCircle(inv.g1_opt);
  }
};

TEST(DiscretePreviewEngine, TheOptimalInputOfACosineIsTheFrequencyResponseTimesIt) {
  const Fixture f(2);
  const int cycles = 7;
  const DiscretePreviewEngine engine(f.g, f.split, Cosine(cycles));
  const double w = 2.0 * std::numbers::pi * cycles / (kPeriodSamples * kH);
  // G_opt(e^{jwh}) by the pointwise formula (not the realization): u_k = Re(G_opt e^{jwhk}).
  const Cplx gw = At(f.g, w);
  const double q = std::abs(At(f.dw.weights.Q, w)), r = f.o.rho * std::abs(At(f.dw.weights.R_o, w));
  const Cplx g_opt = std::conj(gw) * q / (r + std::norm(gw) * q);
  for (int k = 0; k < kPeriodSamples; k += 37) {
    const double expected = (g_opt * std::exp(Cplx(0.0, w * kH * k))).real();
    EXPECT_NEAR(engine.UOpt()(k), expected, 1e-8 * std::abs(g_opt)) << k;
  }
}

TEST(DiscretePreviewEngine, TheDelayAddsItsSamplesToThePreviewTheInverseNeeds) {
  const Fixture with(4), without(0);
  const SampledSignal y = Cosine(3);
  const DiscretePreviewEngine e4(with.g, with.split, y), e0(without.g, without.split, y);
  for (int m : {4, 5, 10, 40, 200}) {
    EXPECT_NEAR(e4.Errors(m).e_i, e0.Errors(m - 4).e_i, 1e-12) << m;
    EXPECT_NEAR(e4.Errors(m).e_o, e0.Errors(m - 4).e_o, 1e-10) << m;
  }
  EXPECT_LT(e0.Errors(400).e_i, e0.Errors(10).e_i);  // more preview, less error
}

TEST(DiscretePreviewEngine, WithoutOutputsGivesTheSameInputsAndRefusesOutputs) {
  const Fixture f(2);
  const SampledSignal y = Cosine(5);
  const DiscretePreviewEngine full(f.g, f.split, y), lean(f.g, f.split, y, /*with_output=*/false);
  for (int m : {0, 1, 2, 3, 10, 60}) {  // m < n_d and m >= n_d take the two branches
    EXPECT_TRUE(lean.Input(m) == full.Evaluate(m).u) << m;
    EXPECT_TRUE(full.Input(m) == full.Evaluate(m).u) << m;
  }
  EXPECT_EQ(lean.YOpt().size(), 0);
  EXPECT_THROW(lean.Evaluate(10), InputError);
  EXPECT_THROW(lean.Errors(10), InputError);
}

TEST(DiscretePreviewEngine, TheFirTapsAndTheCausalPartGiveTheFinitePreviewInput) {
  const Fixture f(2);
  const SampledSignal y = Cosine(5);
  const DiscretePreviewEngine engine(f.g, f.split, y);
  const int m = 30;
  const DiscretePreviewFilter filter = MakeDiscretePreviewFilter(f.split, 2, m);
  ASSERT_EQ(filter.taps.size(), static_cast<size_t>(m - 2 + 1));
  // u~_k = [G_s y](k + n_d) + sum_j h_j y_{k + n_d + j}: the causal part as a periodic response.
  const Eigen::VectorXd causal = PeriodicDiscreteResponse(filter.causal, y.values);
  const Eigen::VectorXd u = engine.Evaluate(m).u;
  for (int k = 0; k < kPeriodSamples; k += 23) {
    double expected = causal((k + 2) % kPeriodSamples);
    for (size_t j = 0; j < filter.taps.size(); ++j) expected += filter.taps[j] * y.values((k + 2 + j) % kPeriodSamples);
    EXPECT_NEAR(u(k), expected, 1e-10 * engine.UOpt().cwiseAbs().maxCoeff()) << k;
  }
}

TEST(FoldDelayIntoTaps, TheCausalPartOnTheReferenceItselfGivesTheSameInputAsTheAdvancedOne) {
  const Fixture f(3);
  const int m = 12;
  const DiscretePreviewFilter filter = MakeDiscretePreviewFilter(f.split, 3, m);
  const DiscretePreviewFir fir = FoldDelayIntoTaps(filter);
  ASSERT_EQ(fir.taps.size(), static_cast<size_t>(m + 1));
  // An aperiodic sequence after kRest >= n_d zeros, both forms simulated from rest by their
  // difference equations: the filter's G_s on y advanced by n_d (its state at k has seen
  // y_{n_d} .. y_{k+n_d-1}: the state of G_s run on y at k + n_d, as y_0 .. y_{n_d-1} are zero),
  // the folded G_c on y itself.
  constexpr int kRest = 8, kLen = 200;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(kLen + m + 1);
  for (int k = kRest; k < y.size(); ++k) y(k) = std::sin(0.37 * k) + 0.1 * std::cos(1.9 * k);
  const sim::StateSpace& gs = filter.causal;
  const sim::StateSpace& gc = fir.causal;
  Eigen::VectorXd xs = Eigen::VectorXd::Zero(gs.NumStates()), xc = Eigen::VectorXd::Zero(gc.NumStates());
  double scale = 0.0, worst = 0.0;
  for (int k = 0; k < kLen; ++k) {
    const double ys = (gs.C * xs)(0) + gs.D(0, 0) * y(k + 3);  // [G_s y](k + n_d), run on y_{k + n_d}
    double u_filter = ys;
    for (size_t j = 0; j < filter.taps.size(); ++j) u_filter += filter.taps[j] * y(k + 3 + j);
    double u_fir = (gc.C * xc)(0) + gc.D(0, 0) * y(k);
    for (size_t i = 0; i < fir.taps.size(); ++i) u_fir += fir.taps[i] * y(k + i);
    xs = gs.A * xs + gs.B * y(k + 3);
    xc = gc.A * xc + gc.B * y(k);
    scale = std::max(scale, std::abs(u_filter));
    worst = std::max(worst, std::abs(u_fir - u_filter));
  }
  // Rounding of a few powers of A_s (|eig| < 1) against a direct run: 1e-12 of the input's peak.
  EXPECT_LT(worst, 1e-12 * scale);
}


TEST(ComputeDiscreteRootLocus, BranchPointsAreThePolesOfTheInverseMirroredInTheCircle) {
  const WeightOptions o;
  const DiscreteWeights dw = DiscreteZouDevasiaWeights(o, kH);
  sim::StateSpace g = sim::C2dZoh(StmX(), kH);
  g.input_delay_samples = 3;  // moves no branch point
  RootLocusOptions lo;
  lo.rho_min = 1e-4;
  lo.rho_max = 1e2;
  lo.num_rho = 4;
  lo.max_refine_depth = 0;
  const RootLocus locus = ComputeDiscreteRootLocus(g, dw.weights, lo);
  ASSERT_EQ(locus.rho.size(), 4u);
  for (Eigen::Index k = 0; k < locus.poles.rows(); ++k) {
    sim::ComplexVector row(locus.poles.cols());
    for (Eigen::Index b = 0; b < locus.poles.cols(); ++b) row[b] = locus.poles(k, b);
    // Second algorithm: the eigenvalues of the minimal realization of G_1,opt at this rho, each a
    // branch point (the QZ set may hold more: cancelled pole-zero pairs of G_rq^-1 G~ Q).
    const sim::ComplexVector design = DesignDiscreteOptimalInverse(g, dw.weights, locus.rho[k]).poles;
    ASSERT_LE(design.size(), row.size());
    const std::vector<int> match = MatchNearest(design, row);
    for (size_t i = 0; i < design.size(); ++i) {
      EXPECT_LT(std::abs(design[i] - row[match[i]]), 1e-6 * std::abs(design[i])) << locus.rho[k];
    }
    // The branch points of a para-Hermitian G_rq come in pairs p, 1 / conj(p).
    sim::ComplexVector mirrored;
    for (const auto& p : row) mirrored.push_back(1.0 / std::conj(p));
    EXPECT_LT(MatchedRelativeDistance(row, mirrored), 1e-6) << locus.rho[k];
  }
  // Lemma 4 far outside the grid (the limits are approached like sqrt(rho)).
  EXPECT_LT(locus.start_limit.max_distance, 1e-3);
  EXPECT_LT(locus.end_limit.max_distance, 1e-3);
}

/// A hand-made first-order case of the preview bound: G = z^-n_d / (z - 1/2) (||g||_1 = 2), an
/// anticausal part C_u / (z - A_u) with A_u = 2, B_u = 1, C_u = 3 and y_d = 1: x_k = -sum_j
/// 2^-(j+1) = -1, so u~ - u_opt = 3 2^-(p+1) and y~ - y_opt = 2 * 3 2^-(p+1) = bound(m), p = m - n_d.
struct FirstOrderPreview {
  static constexpr int kDelay = 2;
  sim::StateSpace g, gs, gu;
  StableUnstableSplit split;
  SampledSignal y_d;
  FirstOrderPreview() {
    g = sim::StateSpace{Eigen::MatrixXd::Constant(1, 1, 0.5), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                        Eigen::MatrixXd::Zero(1, 1), kH};
    g.input_delay_samples = kDelay;
    split.stable = sim::StateSpace{Eigen::MatrixXd::Constant(1, 1, 0.25), Eigen::MatrixXd::Ones(1, 1),
                                   Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), kH};
    split.unstable = sim::StateSpace{Eigen::MatrixXd::Constant(1, 1, 2.0), Eigen::MatrixXd::Ones(1, 1),
                                     Eigen::MatrixXd::Constant(1, 1, 3.0), Eigen::MatrixXd::Zero(1, 1), kH};
    y_d.h_ms = kH;
    y_d.values = Eigen::VectorXd::Ones(10);
  }
};

TEST(AnalyzeDiscretePreview, GivesTheClosedFormBoundRuleAndPreviewOfAFirstOrderCase) {
  const FirstOrderPreview f;
  const DiscretePreviewEngine engine(f.g, f.split, f.y_d);
  const double epsilon = 0.01, rule = 4.0;
  const DiscretePreviewAnalysis a = AnalyzeDiscretePreview(engine, rule, epsilon);
  EXPECT_NEAR(a.plant_l1_norm, 2.0, 1e-12);  // sum_k 2^-k
  EXPECT_NEAR(a.x_max, 1.0, 1e-12);
  EXPECT_NEAR(a.dominant_unstable_pole.real(), 2.0, 1e-12);
  EXPECT_NEAR(a.decay_per_sample, 0.5, 1e-12);
  EXPECT_NEAR(a.tp_rule_samples, rule / std::log(2.0) + f.kDelay, 1e-12);
  // 6 2^-(p+1) <= 0.01  <=>  p + 1 >= log2(600) = 9.23: p = 9, m = p + n_d.
  const int p = static_cast<int>(std::ceil(std::log2(6.0 / epsilon))) - 1;
  EXPECT_EQ(a.tp_bound_samples, p + f.kDelay);
  for (int m : {f.kDelay, f.kDelay + 3, a.tp_bound_samples}) {
    const double exact = 6.0 * std::pow(2.0, -(m - f.kDelay + 1));
    EXPECT_NEAR(DiscretePreviewOutputBound(engine, a, m), exact, 1e-12) << m;
    const PreviewEngine::Finite fin = engine.Evaluate(m);
    EXPECT_NEAR((fin.y - engine.YOpt()).cwiseAbs().maxCoeff(), exact, 1e-12) << m;  // tight here
  }
}

TEST(AnalyzeDiscretePreview, TheBoundIsAboveTheMeasuredOutputErrorOfTheStmModel) {
  const Fixture f(2);
  const DiscretePreviewEngine engine(f.g, f.split, Cosine(3));
  const double epsilon = 1e-3 * engine.YOpt().cwiseAbs().maxCoeff();
  const DiscretePreviewAnalysis a = AnalyzeDiscretePreview(engine, 4.0, epsilon);
  ASSERT_GT(a.tp_bound_samples, 2);
  const double y_inf = engine.YOpt().cwiseAbs().maxCoeff();
  for (int m : {2, 5, 10, 20, 50, 100, 200, a.tp_bound_samples}) {
    const double measured = engine.Errors(m).e_o * y_inf;  // max_k |y~_k - y_opt,k|
    EXPECT_LE(measured, DiscretePreviewOutputBound(engine, a, m) * (1.0 + 1e-9)) << m;
  }
  EXPECT_LE(engine.Errors(a.tp_bound_samples).e_o * y_inf, epsilon);
  // The bound of one sample less is above epsilon (the smallest such m).
  EXPECT_GT(DiscretePreviewOutputBound(engine, a, a.tp_bound_samples - 1), epsilon);
}

}  // namespace
}  // namespace spm::design
