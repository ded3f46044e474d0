// ERA (Juang & Pappa) from Markov parameters and from FRF data, with the delay states of Braker &
// Pao eqs. (2)-(7). Compared through invariants: poles, Markov parameters, FRF.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/ident/delay.h"
#include "spm/ident/era.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "synthetic_model.h"

namespace {

using spm::test::kDelaySamples;
using spm::test::kTs;

// Markov parameters h_0 = D, h_k = C A^(k-1) B of a delay-free model (computed here).
Eigen::VectorXd Markov(const spm::sim::StateSpace& g, int count) {
  Eigen::VectorXd h(count);
  h(0) = g.D(0, 0);
  Eigen::VectorXd x = g.B.col(0);
  for (int k = 1; k < count; ++k) {
    h(k) = (g.C * x)(0);
    x = g.A * x;
  }
  return h;
}

std::vector<std::complex<double>> PolesOf(const spm::sim::StateSpace& g) {
  const Eigen::VectorXcd e = g.A.eigenvalues();
  return {e.data(), e.data() + e.size()};
}

spm::sim::StateSpace TruthDelayFree() {
  auto g = spm::test::TruthDiscrete();
  g.input_delay_samples = 0;
  return g;
}

// Round-off level of ERA on exact data: SVD of a 100 x 100 Hankel, condition of the poles of
// lightly damped pairs; asked 1e-6 relative by the issue.
constexpr double kPoleTol = 1e-6;
constexpr double kFrfTol = 1e-6;

TEST(Era, ExactMarkovParametersGiveTheTruePolesAndOrder) {
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 100;
  const auto h = Markov(TruthDelayFree(), 201);
  const auto r = spm::ident::EraFromMarkov(h, kTs, kDelaySamples, o);
  EXPECT_EQ(r.order, 12) << r.order_reason;       // the gap criterion finds the 12 states
  EXPECT_EQ(r.numerical_rank, 12);
  EXPECT_TRUE(spm::test::CompareComplexSets(PolesOf(r.g1), spm::test::TruthPolesZ(), kPoleTol));
  // Markov parameters of the realization reproduce the data (h_1 .. h_200).
  EXPECT_TRUE(spm::test::CompareMatrices(Markov(r.g1, 201).tail(200), h.tail(200), 1e-9));
}

TEST(Era, DelayStatesAppendedAsBrakerPaoEquationsTwoToSix) {
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 60;
  o.order = 12;
  const auto r = spm::ident::EraFromMarkov(Markov(TruthDelayFree(), 121), kTs, kDelaySamples, o);
  ASSERT_EQ(r.g2.NumStates(), 12 + kDelaySamples);  // n = n_s + n_d = 21
  EXPECT_EQ(r.g2.input_delay_samples, 0);
  // G_2 = G_1 z^-9: its Markov parameters are those of G_1 shifted by 9 samples.
  const auto h1 = Markov(r.g1, 60), h2 = Markov(r.g2, 69);
  EXPECT_TRUE(spm::test::CompareMatrices(h2.head(kDelaySamples + 1), Eigen::VectorXd::Zero(kDelaySamples + 1), 1e-15));
  EXPECT_TRUE(spm::test::CompareMatrices(h2.tail(59), h1.tail(59), 1e-12));
  // Structure (4)-(6): Phi = [A Psi; 0 S], S the shift, Gamma = e_{n_d}, H = [C 0].
  EXPECT_TRUE(spm::test::CompareMatrices(r.g2.A.topLeftCorner(12, 12), r.g1.A, 0.0));
  EXPECT_TRUE(spm::test::CompareMatrices(r.g2.C.leftCols(12), r.g1.C, 0.0));
  EXPECT_EQ(r.g2.B(20, 0), 1.0);
}

TEST(Era, DenseEvenNoiseFreeGridRecoversPolesAndFrequencyResponse) {
  // Grid f_k = k / (N ts), k = 0..N/2 (0 Hz to Nyquist), the FFT grid itself: no interpolation.
  // The inverse FFT then gives the time-aliased h_k = C A^(k-1) (I - A^N)^-1 B, a realization
  // with the same A, so the poles are exact up to round-off; its residues differ by
  // 1 / (1 - lambda^N), so N is taken large enough that |lambda|^N < 1e-12 for the slowest mode
  // (350 Hz, zeta 0.02: |lambda| = e^{-1.76e-3}, N = 16384 gives e^{-28.8} ~ 3e-13).
  const int N = 16384;
  const auto truth = spm::test::TruthDiscrete();
  spm::ident::FrfData d;
  d.source = "synthetic dense grid";
  d.freq_hz = Eigen::VectorXd::LinSpaced(N / 2 + 1, 0.0, 0.5 / kTs);
  d.response = spm::sim::FrequencyResponseSiso(truth, 2.0 * std::numbers::pi * d.freq_hz);
  const auto free = spm::ident::RemoveDelay(d, kTs, kDelaySamples);
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 150;
  o.fft_length = N;
  o.interpolation = spm::ident::FrfInterpolation::kReIm;
  const auto r = spm::ident::EraFromFrf(free, kTs, kDelaySamples, o);
  EXPECT_EQ(r.order, 12) << r.order_reason;
  EXPECT_TRUE(spm::test::CompareComplexSets(PolesOf(r.g1), spm::test::TruthPolesZ(), kPoleTol));
  const Eigen::VectorXd w = 2.0 * std::numbers::pi * d.freq_hz;
  const Eigen::VectorXcd g2 = spm::sim::FrequencyResponseSiso(r.g2, w);
  const double scale = d.response.cwiseAbs().maxCoeff();
  EXPECT_LE((g2 - d.response).cwiseAbs().maxCoeff() / scale, kFrfTol);
  // Relative to each point as well (the roll-off spans > 40 dB).
  EXPECT_LE(((g2 - d.response).cwiseAbs().array() / d.response.cwiseAbs().array()).maxCoeff(), kFrfTol);
}

TEST(Era, EnergyCriterionTakesTheSmallestOrderReachingTheFraction) {
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 80;
  o.order_criterion = spm::ident::EraOrderCriterion::kEnergy;
  o.energy_fraction = 0.9;
  const auto r = spm::ident::EraFromMarkov(Markov(TruthDelayFree(), 161), kTs, 0, o);
  const Eigen::VectorXd& s = r.hankel_singular_values;
  const double total = s.head(r.numerical_rank).sum();
  EXPECT_GE(s.head(r.order).sum(), 0.9 * total);
  EXPECT_LT(s.head(r.order - 1).sum(), 0.9 * total);
}

TEST(Era, MarkovFromFrfOfAFirstOrderModelOnTheFftGridIsTheAliasedImpulseResponse) {
  // G(z) = b / (z - a): h_k = b a^(k-1) (k >= 1); aliased over N: h_k / (1 - a^N). Closed form.
  const double a = 0.7, b = 0.3;
  const int N = 64;
  spm::ident::FrfData d;
  d.freq_hz = Eigen::VectorXd::LinSpaced(N / 2 + 1, 0.0, 0.5 / kTs);
  d.response.resize(N / 2 + 1);
  for (int k = 0; k <= N / 2; ++k) d.response(k) = b / (std::polar(1.0, 2.0 * std::numbers::pi * k / N) - a);
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 10;
  o.fft_length = N;
  o.interpolation = spm::ident::FrfInterpolation::kReIm;
  const Eigen::VectorXd h = spm::ident::MarkovFromFrf(d, kTs, o);
  ASSERT_EQ(h.size(), N);
  Eigen::VectorXd expect(N);
  expect(0) = b * std::pow(a, N - 1) / (1 - std::pow(a, N));
  for (int k = 1; k < N; ++k) expect(k) = b * std::pow(a, k - 1) / (1 - std::pow(a, N));
  EXPECT_TRUE(spm::test::CompareMatrices(h, expect, 1e-14));
}

TEST(Era, HankelLargerThanTheDataIsAnInputError) {
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 60;
  try {
    spm::ident::EraFromMarkov(Eigen::VectorXd::Ones(100), kTs, 0, o);
    ADD_FAILURE() << "no InputError";
  } catch (const spm::InputError& e) {
    EXPECT_NE(e.Where().find("hankel_rows"), std::string::npos) << e.what();
    EXPECT_NE(e.Value().find("needs 121"), std::string::npos) << e.what();
  }
  spm::ident::EraOptions f;
  f.hankel_rows = f.hankel_cols = 3000;
  f.fft_length = 4096;  // too short for a 3000 x 3000 Hankel
  EXPECT_THROW(f.Validate(), spm::InputError);
}

TEST(Era, OrderAboveTheNumericalRankIsAnInputError) {
  // A 2-state model has a rank-2 Hankel matrix.
  Eigen::VectorXd h(41);
  h(0) = 0;
  for (int k = 1; k < 41; ++k) h(k) = std::pow(0.9, k - 1) - 0.5 * std::pow(-0.6, k - 1);
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 20;
  o.order = 5;
  try {
    spm::ident::EraFromMarkov(h, kTs, 0, o);
    ADD_FAILURE() << "no InputError";
  } catch (const spm::InputError& e) {
    EXPECT_EQ(e.Where(), "EraOptions::order");
    EXPECT_EQ(e.Value(), "5");
  }
  o.order = 2;
  const auto r = spm::ident::EraFromMarkov(h, kTs, 0, o);
  EXPECT_TRUE(spm::test::CompareComplexSets(PolesOf(r.g1), {0.9, -0.6}, 1e-12));
}

TEST(Era, NegativeDelayAndBadOptionsAreInputErrors) {
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 5;
  EXPECT_THROW(spm::ident::EraFromMarkov(Eigen::VectorXd::Ones(20), kTs, -1, o), spm::InputError);
  EXPECT_THROW(spm::ident::EraFromMarkov(Eigen::VectorXd::Ones(20), 0.0, 0, o), spm::InputError);
  spm::ident::EraOptions bad = o;
  bad.energy_fraction = 0.0;
  EXPECT_THROW(bad.Validate(), spm::InputError);
  Eigen::VectorXd h = Eigen::VectorXd::Ones(20);
  h(3) = std::nan("");
  EXPECT_THROW(spm::ident::EraFromMarkov(h, kTs, 0, o), spm::InputError);
}

}  // namespace
