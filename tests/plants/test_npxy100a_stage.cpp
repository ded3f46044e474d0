// Surrogate of the NPXY100A x-axis, D(z) of eq. (1) and the calibration against the paper's facts
// (Braker & Pao Sec. II, III-B/C, Table I).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/plants/npxy100a_stage.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::plants {
using namespace spm::design;  // the plants are built from libdesign's controllers
namespace {

using sim::Complex;
constexpr double kTs = 4e-5;
// Poles of a ZOH model are exp(s ts) exactly; the realization's eigenvalues to ~1e-12.
constexpr double kPoleTol = 1e-9;
// Settling is interpolated between samples; NLopt stops at 1e-8 squared relative mismatch.
constexpr double kCalibratedSettlingRelTol = 1e-3;
// Paper values (Braker & Pao), as [surrogate.calibration] of studies/afm_clqr/lqr.toml sets them.
constexpr double kPaperSettlingS = 0.00564;   // Table I, Lin Fdbk, sim, 0 -> y_ref^1
constexpr double kPaperStepUm = 7.0;          // eq. (23): the first setpoint y_ref^1
constexpr double kPaperThresholdUm = 7.5;     // Sec. III-C / Fig. 5: breakdown "beyond about 7.5 um"

TEST(AfmSurrogate, HasTwelveStatesTheDcGainAndThePolesExpOfTheContinuousOnes) {
  StageSurrogateParams p;
  const sim::StateSpace g = BuildStageSurrogate(p);
  EXPECT_EQ(g.NumStates(), 12);
  EXPECT_EQ(g.input_delay_samples, 9);
  EXPECT_DOUBLE_EQ(g.ts_s, kTs);
  EXPECT_NEAR(sim::DcGain(g)(0, 0), p.dc_gain_um_per_v, 1e-9 * p.dc_gain_um_per_v);
  sim::ComplexVector expected;
  for (size_t i = 0; i < p.mode_freq_hz.size(); ++i) {
    const double w = 2 * std::numbers::pi * p.mode_freq_hz[i], z = p.mode_damping[i];
    const Complex s(-z * w, w * std::sqrt(1 - z * z));
    expected.push_back(std::exp(s * kTs));
    expected.push_back(std::exp(std::conj(s) * kTs));
  }
  expected.push_back(std::exp(-2 * std::numbers::pi * p.real_pole_hz * kTs));
  expected.push_back(std::exp(-2 * std::numbers::pi * p.rolloff_pole_hz * kTs));
  EXPECT_TRUE(test::CompareComplexSets(sim::Poles(g), expected, kPoleTol));
}

TEST(AfmSurrogate, RejectsMismatchedDampingListsAndUnknownParameterNames) {
  StageSurrogateParams p;
  p.mode_damping.pop_back();
  EXPECT_THROW(BuildStageSurrogate(p), InputError);
  StageSurrogateParams q;
  EXPECT_THROW(SurrogateParameter(q, "mode_freq_hz.9"), InputError);
  EXPECT_THROW(SurrogateParameter(q, "no_such"), InputError);
  SurrogateParameter(q, "mode_freq_hz.1") = 1100.0;
  EXPECT_EQ(q.mode_freq_hz[1], 1100.0);
}

TEST(AfmSurrogate, HinfControllerOfEquationOneHasItsPublishedPolesAndZeros) {
  const sim::StateSpace d = HinfController(kTs);
  // (z + 0.7072)(z - 0.7899)(z - 1)(z^2 - 1.882 z + 0.9019): the quadratic's roots by formula.
  const double b = -1.882, c = 0.9019;
  const Complex disc = std::sqrt(Complex(b * b - 4 * c, 0));
  EXPECT_TRUE(test::CompareComplexSets(sim::Poles(d),
                                       {Complex(-0.7072, 0), Complex(0.7899, 0), Complex(1, 0), (-b + disc) / 2.0,
                                        (-b - disc) / 2.0},
                                       1e-9));
  // D(-1) = 0 (zero at z = -1); the high-frequency gain 0.74736 (equal degrees).
  const Eigen::VectorXcd nyq = sim::FrequencyResponseSiso(d, Eigen::VectorXd::Constant(1, std::numbers::pi / kTs));
  EXPECT_LT(std::abs(nyq(0)), 1e-9);
  EXPECT_NEAR(d.D(0, 0), 0.74736, 1e-12);
}

// The realisation is rescaled so that closed loops built from it have accurate eigenvalues: the
// cascade realisation alone carried the whole gain on C (|C| ~ 1e22 with the defaults, B down to
// 1e-25), which moved the D(z) loop's computed spectral radius from 1.04 to 1.27. The transfer
// function is unchanged: at low frequency the ZOH model's magnitude equals the continuous ZPK
// G(j w) evaluated here from the parameters (ZOH error O((w ts)^2 / 24) < 3e-5 at 100 Hz).
TEST(AfmSurrogate, RealisationIsWellScaledAndKeepsTheContinuousMagnitudeAtLowFrequency) {
  StageSurrogateParams p;
  p.real_pole_hz = 185.55;
  p.real_zero_hz = 120.0;
  const sim::StateSpace g = BuildStageSurrogate(p);
  for (Eigen::Index i = 0; i < g.A.rows(); ++i) {
    EXPECT_LT(std::abs(g.B(i, 0)), 1e3) << i;
    EXPECT_LT(std::abs(g.C(0, i)), 1e3) << i;
  }
  EXPECT_GT(g.B.norm(), 1e-3);
  EXPECT_GT(g.C.norm(), 1e-3);
  const double two_pi = 2 * std::numbers::pi;
  auto continuous = [&](double f_hz) {  // G(j w) / G(0) from the ZPK, then times the DC gain
    const Complex s(0.0, two_pi * f_hz);
    Complex h(1.0, 0.0);
    auto pair = [&](double f, double z) {  // w^2 / (s^2 + 2 z w s + w^2): unit DC gain
      const double w = two_pi * f;
      return w * w / (s * s + 2.0 * z * w * s + w * w);
    };
    for (size_t i = 0; i < p.mode_freq_hz.size(); ++i) h *= pair(p.mode_freq_hz[i], p.mode_damping[i]);
    for (size_t i = 0; i < p.zero_freq_hz.size(); ++i) h /= pair(p.zero_freq_hz[i], p.zero_damping[i]);
    h *= (1.0 + s / (two_pi * p.real_zero_hz)) / (1.0 + s / (two_pi * p.real_pole_hz));
    h /= 1.0 + s / (two_pi * p.rolloff_pole_hz);
    return p.dc_gain_um_per_v * std::abs(h);
  };
  const Eigen::VectorXd f = (Eigen::VectorXd(3) << 10.0, 50.0, 100.0).finished();
  const Eigen::VectorXcd h = sim::FrequencyResponseSiso(g, two_pi * f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(std::abs(h(i)), continuous(f(i)), 1e-4 * continuous(f(i))) << f(i) << " Hz";
  }
}

// D(z) of eq. (1) on a first-order unit-DC-gain plant (1 - a) / (z - a) with n_d = 9: the closed
// loop's poles are the roots of den_D(z) (z - a) z^9 + 0.74736 (1 - a) num_D(z), expanded and
// rooted here by the companion matrix, independently of HinfLoopOn's state-space interconnection.
TEST(AfmSurrogate, HinfLoopSpectralRadiusMatchesTheCharacteristicPolynomialOfAFirstOrderPlant) {
  using Poly = std::vector<double>;  // ascending powers
  auto mul = [](const Poly& x, const Poly& y) {
    Poly r(x.size() + y.size() - 1, 0.0);
    for (size_t i = 0; i < x.size(); ++i)
      for (size_t j = 0; j < y.size(); ++j) r[i + j] += x[i] * y[j];
    return r;
  };
  const Poly num = mul(mul({1.0, 1.0}, {0.8284, -1.816, 1.0}), {0.9864, -1.959, 1.0});
  const Poly den = mul(mul(mul({0.7072, 1.0}, {-0.7899, 1.0}), {-1.0, 1.0}), {0.9019, -1.882, 1.0});
  for (const double f_hz : {300.0, 1000.0, 3000.0}) {
    const double a = std::exp(-2 * std::numbers::pi * f_hz * kTs);
    Poly zd(10, 0.0);
    zd[9] = 1.0;  // z^9
    Poly chr = mul(mul(den, {-a, 1.0}), zd);
    const Poly n = num;
    for (size_t i = 0; i < n.size(); ++i) chr[i] += 0.74736 * (1.0 - a) * n[i];
    const Eigen::Index deg = static_cast<Eigen::Index>(chr.size()) - 1;
    Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(deg, deg);
    for (Eigen::Index i = 1; i < deg; ++i) comp(i, i - 1) = 1.0;
    for (Eigen::Index i = 0; i < deg; ++i) comp(i, deg - 1) = -chr[i] / chr[deg];
    const double rho = comp.eigenvalues().cwiseAbs().maxCoeff();
    sim::StateSpace g;
    g.A = Eigen::MatrixXd::Constant(1, 1, a);
    g.B = Eigen::MatrixXd::Constant(1, 1, 1.0 - a);
    g.C = Eigen::MatrixXd::Constant(1, 1, 10.0);  // 10 um/V, seen through output_scale 10
    g.D = Eigen::MatrixXd::Zero(1, 1);
    g.ts_s = kTs;
    g.input_delay_samples = 9;
    EXPECT_NEAR(HinfLoopOn(g, 10.0, 100).max_abs_pole, rho, 1e-8) << f_hz << " Hz";
  }
}

TEST(AfmSurrogate, CalibrationOptionsHaveNoPaperDefaultsSoAnUnsetTargetIsRejected) {
  EXPECT_THROW(SurrogateCalibrationOptions{}.Validate(), InputError);
  SurrogateCalibrationOptions o;
  o.target_settling_s = kPaperSettlingS;
  o.step_um = kPaperStepUm;
  o.target_threshold_um = kPaperThresholdUm;
  EXPECT_NO_THROW(o.Validate());
  // Each left unset (NaN) on its own is rejected, naming its field.
  for (double SurrogateCalibrationOptions::*field : {&SurrogateCalibrationOptions::target_settling_s,
                                                     &SurrogateCalibrationOptions::step_um,
                                                     &SurrogateCalibrationOptions::target_threshold_um}) {
    SurrogateCalibrationOptions u = o;
    u.*field = SurrogateCalibrationOptions{}.*field;
    EXPECT_THROW(u.Validate(), InputError);
  }
}

TEST(AfmSurrogate, CalibrationMeetsAReachableSettlingTargetAndTheSlewThreshold) {
  SurrogateCalibrationOptions o;
  o.step_um = kPaperStepUm;
  o.target_threshold_um = kPaperThresholdUm;
  o.free = {"real_pole_hz"};
  o.lower = {50.0};
  o.upper = {400.0};
  o.target_settling_s = 0.006;  // reachable (the defaults' 30 Hz pole settles in ~18 ms, 200 Hz in ~5.3 ms)
  StageSurrogateParams p;
  p.real_pole_hz = 120.0;
  const SurrogateCalibration cal = CalibrateSurrogate(p, PoleRecipeOptions{}, o, 10.0);
  ASSERT_TRUE(cal.linear.settling_s.has_value());
  EXPECT_NEAR(*cal.linear.settling_s, 0.006, kCalibratedSettlingRelTol * 0.006);
  EXPECT_GT(cal.solver.native_code, 0) << cal.solver.native_name;
  // The slew limit puts the breakdown edge at the 7.5 um step: just above it breaks, below not.
  const sim::StateSpace g = BuildStageSurrogate(cal.params);
  TrackingController c{g, DesignObserver(g).L1, SplitAugmentedGain(cal.linear.K_aug)};
  const auto chain = sim::MakeSaturationSlewChain(10.0, cal.slew_max_v_per_sample);
  const auto sweep = SweepFirstStep(g, chain.get(), c, {6.5, 8.5}, 800, o.breakdown_factor);
  ASSERT_TRUE(sweep.threshold.has_value());
  EXPECT_EQ(*sweep.threshold, 8.5);
}

}  // namespace
}  // namespace spm::plants
