// Synthetic round trip of the identification chain (Braker & Pao Sec. II-B): a known 12-state
// plant with 9 samples of delay -> FRF on ~300 log-spaced frequencies with 40 dB SNR complex noise
// -> delay removal -> ERA -> nonlinear least-squares refinement. ERA-only figures are printed
// beside the refined ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/ident/delay.h"
#include "spm/ident/era.h"
#include "spm/ident/modal.h"
#include "spm/ident/refine.h"
#include "spm/ident/validate.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "synthetic_model.h"
#include "test_plants.h"

namespace {

using spm::test::kDelaySamples;
using spm::test::kTs;

// 300 frequencies log-spaced 10 Hz .. Nyquist; each point times (1 + n), n complex Gaussian of
// RMS 0.01 (40 dB SNR per point), seeded.
spm::ident::FrfData NoisyData(unsigned seed, const spm::sim::StateSpace& truth = spm::test::TruthDiscrete()) {
  spm::ident::FrfData d;
  d.source = "synthetic 40 dB";
  d.freq_hz = spm::sim::LogSpace(10.0, 0.5 / kTs, 300);
  d.response = spm::sim::FrequencyResponseSiso(truth, 2.0 * std::numbers::pi * d.freq_hz);
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> nd(0.0, 0.01 / std::sqrt(2.0));
  for (Eigen::Index k = 0; k < d.response.size(); ++k) d.response(k) *= std::complex<double>(1.0 + nd(gen), nd(gen));
  return d;
}

struct Figures {
  spm::ident::FitFigures fit;
  std::vector<spm::ident::ModeRow> pairs;
};

Figures FiguresOf(const spm::sim::StateSpace& g2, const spm::ident::FrfData& d) {
  spm::ident::FitOptions fo;
  fo.max_freq_hz = 5000.0;
  Figures f;
  f.fit = spm::ident::CompareFrf(g2, d, fo);
  for (const auto& m : spm::ident::ModalTable(g2)) if (m.is_pair) f.pairs.push_back(m);
  return f;
}

// Issue's acceptance figures.
constexpr double kFreqTolRel = 0.01;   // modal frequencies within 1 %
constexpr double kZetaTolRel = 0.15;   // damping within 15 %
constexpr double kRmsDbMax = 0.5;      // RMS magnitude error below 5 kHz

// ERA (12 states, 100 x 100 Hankel) on the delay-free data: the refinement's start.
spm::ident::EraResult EraStart(const spm::ident::FrfData& data) {
  const auto free = spm::ident::RemoveDelay(data, kTs, kDelaySamples);
  spm::ident::EraOptions eo;
  eo.hankel_rows = eo.hankel_cols = 100;
  eo.order = 12;
  return spm::ident::EraFromFrf(free, kTs, kDelaySamples, eo);
}

TEST(RoundTrip, ARefinementCappedAtOneEvaluationIsReportedAsMaxIterations) {
  const auto data = NoisyData(20261213);
  const auto era = EraStart(data);
  spm::ident::RefineOptions ro;
  ro.order = 12;
  ro.max_evaluations = 1;
  const auto ref = spm::ident::Refine(data, era.g1, kDelaySamples, ro);
  EXPECT_EQ(ref.status, spm::ident::RefineStatus::kMaxEvaluations) << ref.solver.native_name;
  EXPECT_FALSE(ref.Ok());
  EXPECT_EQ(ref.solver.status, spm::sim::SolverStatus::kMaxIterations);
  EXPECT_EQ(ref.solver.native_name, "TooManyFunctionEvaluation");
}

TEST(RoundTrip, NoisyLogGridRefinedModelMatchesTheTrueModesAndFrequencyResponse) {
  const auto data = NoisyData(20261213);
  const auto era = EraStart(data);
  spm::ident::RefineOptions ro;
  ro.order = 12;
  const auto ref = spm::ident::Refine(data, era.g1, kDelaySamples, ro);
  EXPECT_EQ(ref.status, spm::ident::RefineStatus::kConverged) << ref.solver.native_name;
  EXPECT_TRUE(ref.Ok());
  EXPECT_EQ(ref.solver.status, spm::sim::SolverStatus::kConverged);
  EXPECT_LE(ref.final_cost, ref.initial_cost);

  const auto fe = FiguresOf(era.g2, data), fr = FiguresOf(ref.g2, data);
  std::printf("  %-28s %12s %12s\n", "figure (band < 5 kHz)", "ERA", "refined");
  std::printf("  %-28s %12.4f %12.4f\n", "RMS magnitude error, dB", fe.fit.rms_mag_error_db, fr.fit.rms_mag_error_db);
  std::printf("  %-28s %12.4f %12.4f\n", "max magnitude error, dB", fe.fit.max_mag_error_db, fr.fit.max_mag_error_db);
  std::printf("  %-28s %12.5f %12.5f\n", "RMS complex relative error", fe.fit.rms_rel_error, fr.fit.rms_rel_error);
  std::printf("  LM: %s, %d iterations, cost %.5g -> %.5g\n", ref.solver.native_name.c_str(), ref.solver.iterations,
              ref.initial_cost, ref.final_cost);
  EXPECT_LT(fr.fit.rms_mag_error_db, kRmsDbMax);

  const auto& truth = spm::test::TruthPairs();
  ASSERT_EQ(fr.pairs.size(), truth.size());
  ASSERT_EQ(fe.pairs.size(), truth.size());
  std::printf("  %8s %8s | %10s %8s | %10s %8s\n", "f Hz", "zeta", "ERA f", "zeta", "refined f", "zeta");
  for (size_t i = 0; i < truth.size(); ++i) {
    std::printf("  %8.1f %8.4f | %10.2f %8.4f | %10.2f %8.4f\n", truth[i].freq_hz, truth[i].zeta, fe.pairs[i].freq_hz,
                fe.pairs[i].damping, fr.pairs[i].freq_hz, fr.pairs[i].damping);
    EXPECT_NEAR(fr.pairs[i].freq_hz, truth[i].freq_hz, kFreqTolRel * truth[i].freq_hz) << "pair " << i;
    EXPECT_NEAR(fr.pairs[i].damping, truth[i].zeta, kZetaTolRel * truth[i].zeta) << "pair " << i;
  }
  // Against the noise-free truth the refined model is closer than the noise level (0.01).
  spm::ident::FrfData clean = data;
  clean.response = spm::sim::FrequencyResponseSiso(spm::test::TruthDiscrete(), 2.0 * std::numbers::pi * data.freq_hz);
  EXPECT_LT(spm::ident::CompareFrf(ref.g2, clean).rms_rel_error, 0.01);
}

TEST(RoundTrip, RefinementFromALargerEraModelReducesByBalancedTruncationFirst) {
  const auto data = NoisyData(7);
  const auto free = spm::ident::RemoveDelay(data, kTs, kDelaySamples);
  spm::ident::EraOptions eo;
  eo.hankel_rows = eo.hankel_cols = 100;
  eo.order = 16;
  const auto era = spm::ident::EraFromFrf(free, kTs, kDelaySamples, eo);
  spm::ident::RefineOptions ro;
  ro.order = 12;
  const auto ref = spm::ident::Refine(data, era.g1, kDelaySamples, ro);
  EXPECT_EQ(ref.g1.NumStates(), 12);
  EXPECT_EQ(ref.g2.NumStates(), 12 + kDelaySamples);
  EXPECT_NE(ref.start_reduction.find("16 -> 12"), std::string::npos) << ref.start_reduction;
  std::printf("  start: %s; LM %s, cost %.5g -> %.5g\n", ref.start_reduction.c_str(), ref.solver.native_name.c_str(),
              ref.initial_cost, ref.final_cost);
  EXPECT_LT(FiguresOf(ref.g2, data).fit.rms_mag_error_db, kRmsDbMax);
}

TEST(RoundTrip, RefinementOnExactDataFromAPerturbedStartReturnsTheTruth) {
  spm::ident::FrfData d;
  d.freq_hz = spm::sim::LogSpace(10.0, 12000.0, 200);
  d.response = spm::sim::FrequencyResponseSiso(spm::test::TruthDiscrete(), 2.0 * std::numbers::pi * d.freq_hz);
  auto start = spm::ident::ToModal(spm::test::TruthDiscrete());
  for (auto& p : start.pairs) { p.omega_n_rad_s *= 1.003; p.zeta *= 1.2; p.residue *= 0.9; }
  for (auto& r : start.reals) r.residue *= 1.1;
  start.delay_samples = 0;
  spm::ident::RefineOptions ro;
  ro.weighting = spm::ident::RefineWeighting::kNone;
  const auto ref = spm::ident::Refine(d, spm::ident::FromModal(start), kDelaySamples, ro);
  EXPECT_EQ(ref.status, spm::ident::RefineStatus::kConverged) << ref.solver.native_name;
  std::vector<std::complex<double>> poles;
  const Eigen::VectorXcd e = ref.g1.A.eigenvalues();
  for (Eigen::Index i = 0; i < e.size(); ++i) poles.push_back(e(i));
  EXPECT_TRUE(spm::test::CompareComplexSets(poles, spm::test::TruthPolesZ(), 1e-8));
  EXPECT_LT(ref.final_cost, 1e-16);
}

// A 12-state stage whose real roll-off pole (11.16 kHz) sits at z = 0.061, nearly a pure
// one-sample lag: ERA at n_s = 12 puts that state on a spurious 60 Hz real pole, and with the
// real pole a free parameter the least-squares fit drove it to z ~ 8.6e4 (a vanishing residue, an
// unstable model: PlacePoles then reported an uncontrollable mode). With p = tanh(theta) a stable
// start stays stable and the fit recovers the truth. (A D(z)-stable candidate of the afm_clqr
// surrogate search, studies/afm_clqr/README.md.)
TEST(RoundTrip, RealPolesOfAStableStartStayInsideTheUnitCircle) {
  auto truth = spm::sim::C2dZoh(
      spm::sim::ZpkToStateSpace(spm::test::UnitDcGainZpk(
          {185.55, 11160.0}, {{350.0, 0.02}, {699.3, 0.03956}, {1000.0, 0.015}, {3839.0, 0.04435}, {8681.0, 0.03264}},
          {335.5}, {{353.85, 0.04463}, {945.6, 0.02598}, {3714.0, 0.3972}})),
      kTs);
  truth.input_delay_samples = kDelaySamples;
  const auto data = NoisyData(7, truth);
  spm::ident::EraOptions eo;
  eo.hankel_rows = eo.hankel_cols = 200;
  eo.order = 12;
  const auto era = spm::ident::EraFromFrf(spm::ident::RemoveDelay(data, kTs, kDelaySamples), kTs, kDelaySamples, eo);
  ASSERT_LT(era.g1.A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  const auto ref = spm::ident::Refine(data, era.g1, kDelaySamples, spm::ident::RefineOptions{});
  EXPECT_NE(ref.status, spm::ident::RefineStatus::kFailed) << ref.solver.native_name;
  EXPECT_LT(ref.g1.A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LE(ref.final_cost, ref.initial_cost);
  spm::ident::FrfData clean = data;
  clean.response = spm::sim::FrequencyResponseSiso(truth, 2.0 * std::numbers::pi * data.freq_hz);
  EXPECT_LT(spm::ident::CompareFrf(ref.g2, clean).rms_rel_error, 0.01);  // below the 40 dB noise
}

TEST(RoundTrip, RefineRejectsBadOptionsAndTooFewPoints) {
  const auto data = NoisyData(1);
  const auto g = spm::test::TruthDiscrete();
  spm::ident::RefineOptions ro;
  ro.order = 20;  // above the start model's 12
  EXPECT_THROW(spm::ident::Refine(data, g, kDelaySamples, ro), spm::InputError);
  ro = {};
  ro.max_freq_hz = 12.0;  // 2 points for 24 parameters
  EXPECT_THROW(spm::ident::Refine(data, g, kDelaySamples, ro), spm::InputError);
  ro = {};
  ro.weighting = spm::ident::RefineWeighting::kNoise;  // needs rel_std
  EXPECT_THROW(spm::ident::Refine(data, g, kDelaySamples, ro), spm::InputError);
  ro = {};
  EXPECT_THROW(spm::ident::Refine(data, g, -1, ro), spm::InputError);
}

}  // namespace
