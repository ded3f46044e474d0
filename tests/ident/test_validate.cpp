// Validation figures, modal and zero tables and the stability / minimum-phase flags.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/ident/validate.h"
#include "spm/sim/errors.h"
#include "spm/sim/discretize.h"
#include "spm/sim/frequency_response.h"
#include "synthetic_model.h"

namespace {

using spm::test::kTs;

spm::ident::FrfData DataOf(const spm::sim::StateSpace& g, const Eigen::VectorXd& f, double gain = 1.0) {
  spm::ident::FrfData d;
  d.source = "model";
  d.freq_hz = f;
  d.response = gain * spm::sim::FrequencyResponseSiso(g, 2.0 * std::numbers::pi * f);
  return d;
}

// Controllable canonical form of num(z)/den(z) (monic den of degree n, num of degree < n),
// built here so that its poles and zeros are known by construction.
spm::sim::StateSpace Canonical(const std::vector<std::complex<double>>& zeros,
                               const std::vector<std::complex<double>>& poles, double gain) {
  auto poly = [](const std::vector<std::complex<double>>& roots) {
    std::vector<std::complex<double>> c = {1.0};  // descending powers
    for (auto r : roots) {
      c.push_back(0.0);
      for (size_t i = c.size() - 1; i > 0; --i) c[i] -= r * c[i - 1];
    }
    return c;
  };
  const auto den = poly(poles), num = poly(zeros);
  const int n = static_cast<int>(poles.size());
  spm::sim::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, 1);
  s.C = Eigen::MatrixXd::Zero(1, n);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  for (int j = 0; j < n; ++j) s.A(0, j) = -den[j + 1].real();
  for (int i = 1; i < n; ++i) s.A(i, i - 1) = 1.0;
  s.B(0, 0) = 1.0;
  const int m = static_cast<int>(zeros.size());
  for (int j = 0; j <= m; ++j) s.C(0, n - 1 - m + j) = gain * num[j].real();
  s.ts_s = kTs;
  return s;
}

TEST(Validate, ModelAgainstItsOwnResponseHasZeroError) {
  const auto g = spm::test::TruthDiscrete();
  const auto fit = spm::ident::CompareFrf(g, DataOf(g, spm::sim::LogSpace(10, 12000, 100)));
  EXPECT_LT(fit.rms_mag_error_db, 1e-10);
  EXPECT_LT(fit.rms_rel_error, 1e-10);
  EXPECT_EQ(fit.points, 100);
}

TEST(Validate, TenPercentGainErrorIsTwentyLogOnePointOneDecibel) {
  const auto g = spm::test::TruthDiscrete();
  spm::ident::FitOptions o;
  o.max_freq_hz = 5000.0;
  const auto fit = spm::ident::CompareFrf(g, DataOf(g, spm::sim::LogSpace(10, 12000, 100), 1.0 / 1.1), o);
  EXPECT_NEAR(fit.rms_mag_error_db, 20.0 * std::log10(1.1), 1e-10);
  EXPECT_NEAR(fit.max_mag_error_db, 20.0 * std::log10(1.1), 1e-10);
  EXPECT_NEAR(fit.rms_rel_error, 0.1, 1e-10);
  EXPECT_LT(fit.points, 100);
}

TEST(Validate, CoherenceWeightsThePoints) {
  // Two points: errors 0 and +6.0206 dB (factor 2); weights 3 and 1 -> RMS sqrt(1/4) * 6.02 dB.
  spm::sim::StateSpace g = Canonical({}, {0.5}, 1.0);
  auto d = DataOf(g, Eigen::Vector2d(100.0, 200.0));
  d.response(1) /= 2.0;
  d.coherence = Eigen::Vector2d(0.75, 0.25);
  const auto fit = spm::ident::CompareFrf(g, d);
  EXPECT_NEAR(fit.rms_mag_error_db, 0.5 * 20.0 * std::log10(2.0), 1e-10);
  EXPECT_NEAR(fit.max_mag_error_freq_hz, 200.0, 0.0);
}

TEST(Validate, ModalTableOfTheSyntheticPlantListsItsContinuousModes) {
  const auto rows = spm::ident::ModalTable(spm::test::TruthDiscrete());
  ASSERT_EQ(rows.size(), 7u);  // 5 pairs + 2 real poles, delay is input_delay_samples (no states)
  std::vector<double> f_pairs, z_pairs;
  for (const auto& r : rows) {
    if (r.is_pair) { f_pairs.push_back(r.freq_hz); z_pairs.push_back(r.damping); }
  }
  ASSERT_EQ(f_pairs.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(f_pairs[i], spm::test::TruthPairs()[i].freq_hz, 1e-8 * f_pairs[i]);
    EXPECT_NEAR(z_pairs[i], spm::test::TruthPairs()[i].zeta, 1e-8);
  }
  EXPECT_NEAR(rows[0].freq_hz, 80.0, 1e-8);  // real pole at 80 Hz
  EXPECT_NEAR(rows[0].damping, 1.0, 1e-12);
  for (const auto& r : rows) EXPECT_FALSE(r.unstable);
}

TEST(Validate, ZerosOutsideTheUnitCircleAndUnstablePolesAreFlagged) {
  const auto g = Canonical({0.5, 2.0}, {0.3, -0.4, 0.8}, 1.5);
  const auto rep = spm::ident::ValidateModel(g, DataOf(g, spm::sim::LogSpace(10, 12000, 50)));
  ASSERT_EQ(rep.zeros.size(), 2u);
  EXPECT_TRUE(rep.non_minimum_phase);
  EXPECT_FALSE(rep.unstable);
  std::vector<std::complex<double>> z = {rep.zeros[0].zero_z, rep.zeros[1].zero_z};
  EXPECT_TRUE(spm::test::CompareComplexSets(z, {0.5, 2.0}, 1e-10));
  // Residue of b(z)/a(z) at p = 0.8: 1.5 (0.8 - 0.5)(0.8 - 2) / ((0.8 - 0.3)(0.8 + 0.4)).
  double r08 = 0;
  for (const auto& m : rep.modes) if (std::abs(m.pole_z - 0.8) < 1e-9) r08 = m.residue_magnitude;
  EXPECT_NEAR(r08, std::abs(1.5 * 0.3 * -1.2 / (0.5 * 1.2)), 1e-10);
  const auto u = Canonical({0.5}, {1.1, 0.2}, 1.0);
  const auto rep_u = spm::ident::ValidateModel(u, DataOf(u, spm::sim::LogSpace(10, 12000, 50)));
  EXPECT_TRUE(rep_u.unstable);
  EXPECT_FALSE(rep_u.non_minimum_phase);
  EXPECT_NEAR(rep_u.spectral_radius, 1.1, 1e-12);
}

TEST(Validate, EmptyBandIsAnInputError) {
  const auto g = Canonical({}, {0.5}, 1.0);
  spm::ident::FitOptions o;
  o.min_freq_hz = 20000;
  o.max_freq_hz = 30000;
  EXPECT_THROW(spm::ident::CompareFrf(g, DataOf(g, spm::sim::LogSpace(10, 12000, 50)), o), spm::InputError);
  o.max_freq_hz = 100;  // below min
  EXPECT_THROW(spm::ident::CompareFrf(g, DataOf(g, spm::sim::LogSpace(10, 12000, 50)), o), spm::InputError);
}

}  // namespace

namespace {
TEST(Validate, ModalTableOfTheModelWithDelayStatesKeepsTheResiduesDividedByLambdaToTheDelay) {
  // G_2 = G_1 z^-9: residue at lambda is R_1 lambda^-9 (the Jordan block at z = 0 is skipped).
  auto g1 = spm::test::TruthDiscrete();
  g1.input_delay_samples = 0;
  auto delayed = g1;
  delayed.input_delay_samples = 9;
  const auto g2 = spm::sim::AppendDelayStates(delayed);
  const auto r1 = spm::ident::ModalTable(g1), r2 = spm::ident::ModalTable(g2);
  ASSERT_EQ(r1.size(), r2.size());
  for (size_t i = 0; i < r1.size(); ++i) {
    EXPECT_NEAR(r2[i].freq_hz, r1[i].freq_hz, 1e-6 * r1[i].freq_hz);
    EXPECT_NEAR(r2[i].residue_magnitude, r1[i].residue_magnitude / std::pow(std::abs(r1[i].pole_z), 9),
                1e-6 * r1[i].residue_magnitude);
  }
}
}  // namespace
