// FRF estimation from sine records: a noise-free sine through a known first-order model gives
// G(e^{j w ts}) in closed form; noise shows in the per-point noise figure and the coherence.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/ident/frf_estimate.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/swept_sine.h"
#include "synthetic_model.h"

namespace {

using spm::ident::SineRecord;
constexpr double kTs = 4e-5;
constexpr double kA = 0.9, kB = 0.25;  // y[k+1] = a y[k] + b u[k], G(z) = b / (z - a)

// Noise-free record of the first-order model driven by u[k] = sin(w k ts) from rest (simulated
// here by its difference equation, not by the library).
SineRecord FirstOrderRecord(double f_hz, int n) {
  SineRecord r{f_hz, kTs, Eigen::VectorXd(n), Eigen::VectorXd(n)};
  double y = 0.0;
  for (int k = 0; k < n; ++k) {
    r.u(k) = std::sin(2.0 * std::numbers::pi * f_hz * kTs * k);
    r.y(k) = y;
    y = kA * y + kB * r.u(k);
  }
  return r;
}

std::complex<double> FirstOrderG(double f_hz) {
  return kB / (std::polar(1.0, 2.0 * std::numbers::pi * f_hz * kTs) - kA);
}

// Settling: 0.9^600 ~ 3e-28, far below the 1e-9 tolerance.
constexpr double kSettleS = 600 * kTs;
// Tolerance of a noise-free estimate: rounding in sums of ~1e4 terms (~1e-12), asked 1e-9.
constexpr double kExactTol = 1e-9;

TEST(FrfEstimate, NoiseFreeSineThroughFirstOrderModelGivesClosedFormResponse) {
  std::vector<SineRecord> recs;
  // Frequencies chosen NOT to hold an integer number of periods in integer samples.
  const std::vector<double> f = {13.7, 101.3, 777.7, 3141.59, 11111.1};
  for (double fk : f) recs.push_back(FirstOrderRecord(fk, 20000));
  spm::ident::FrfEstimateOptions o;
  o.settle_time_s = kSettleS;
  const auto est = spm::ident::EstimateFrf(recs, o);
  ASSERT_EQ(est.frf.freq_hz.size(), 5);
  for (int k = 0; k < 5; ++k) {
    const auto g = FirstOrderG(f[k]);
    EXPECT_LE(std::abs(est.frf.response(k) - g) / std::abs(g), kExactTol) << f[k] << " Hz";
    EXPECT_LE(est.rel_std(k), kExactTol);
    EXPECT_NEAR(est.frf.coherence(k), 1.0, kExactTol);
    EXPECT_EQ(est.periods(k) % o.num_blocks, 0);
  }
}

TEST(FrfEstimate, ConstantOffsetOnTheInputIsRemovedByTheOffsetFit) {
  // u = sin + 0.3: y gets the DC response 0.3 b / (1 - a) once settled; both offsets drop out.
  SineRecord r{250.0, kTs, Eigen::VectorXd(12000), Eigen::VectorXd(12000)};
  double y = 0.0;
  for (int k = 0; k < 12000; ++k) {
    r.u(k) = std::sin(2.0 * std::numbers::pi * 250.0 * kTs * k) + 0.3;
    r.y(k) = y;
    y = kA * y + kB * r.u(k);
  }
  spm::ident::FrfEstimateOptions o;
  o.settle_time_s = kSettleS;
  const auto est = spm::ident::EstimateFrf({r}, o);
  EXPECT_LE(std::abs(est.frf.response(0) - FirstOrderG(250.0)) / std::abs(FirstOrderG(250.0)), kExactTol);
}

TEST(FrfEstimate, FirstFourierCoefficientOverWholePeriodsIsTheExactSum) {
  // theta = 2 pi / 50: 40 periods in 2000 samples exactly; X = (2/n) sum x e^{-j theta k}.
  const int n = 2000;
  const double theta = 2.0 * std::numbers::pi / 50.0;
  Eigen::VectorXd x(n);
  std::mt19937_64 gen(7);
  std::normal_distribution<double> nd;
  for (int k = 0; k < n; ++k) x(k) = nd(gen);
  std::complex<double> sum = 0;
  for (int k = 0; k < n; ++k) sum += x(k) * std::polar(1.0, -theta * k);
  const auto X = spm::ident::FirstFourierCoefficient(x.data(), n, theta, false);
  EXPECT_LE(std::abs(X - 2.0 / n * sum), 1e-12 * std::abs(sum) / n * 2);
}

TEST(FrfEstimate, NoiseShowsInRelativeStdAndCoherence) {
  auto r = FirstOrderRecord(500.0, 40000);
  std::mt19937_64 gen(3);
  std::normal_distribution<double> nd(0.0, 0.05);
  for (int k = 0; k < r.y.size(); ++k) r.y(k) += nd(gen);
  spm::ident::FrfEstimateOptions o;
  o.settle_time_s = kSettleS;
  o.num_blocks = 8;
  const auto est = spm::ident::EstimateFrf({r}, o);
  const auto g = FirstOrderG(500.0);
  // Least squares on n_b samples: Re and Im of Y each have variance 2 sigma^2 / n_b, so the
  // complex error of one block estimate has RMS 2 sigma / sqrt(n_b) (|U| = 1 exactly).
  const double n_b = est.samples(0) / 8.0;
  const double expected_rel_std = 2.0 * 0.05 / std::sqrt(n_b) / std::abs(g);
  EXPECT_GT(est.rel_std(0), 0.5 * expected_rel_std);
  EXPECT_LT(est.rel_std(0), 2.0 * expected_rel_std);
  EXPECT_LT(est.frf.coherence(0), 1.0);
  EXPECT_GT(est.frf.coherence(0), 0.99);
  // The whole-record estimate is within 4 standard errors (rel_std / sqrt(8)).
  EXPECT_LT(std::abs(est.frf.response(0) - g) / std::abs(g), 4.0 * expected_rel_std / std::sqrt(8.0));
}

TEST(FrfEstimate, SimulatedSweptSineThroughDelayedPlantRecoversItsFrequencyResponse) {
  const auto plant = spm::test::TruthDiscrete();
  const Eigen::VectorXd f = spm::sim::LogSpace(50.0, 10000.0, 12);
  spm::sim::SweptSineOptions so;
  so.settle_periods = 10;
  so.num_periods = 40;
  // The 350 Hz mode decays as e^{-zeta w t} = e^{-44 t}: 0.8 s of settling gives e^{-35} ~ 6e-16.
  so.settle_time_s = 0.8;
  const auto recs = spm::sim::SweptSine(plant, f, so);
  const auto est = spm::ident::EstimateFrf(recs);
  ASSERT_EQ(est.frf.freq_hz.size(), 12);
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(plant, 2.0 * std::numbers::pi * est.frf.freq_hz);
  for (int k = 0; k < 12; ++k) {
    EXPECT_LE(std::abs(est.frf.response(k) - g(k)) / std::abs(g(k)), kExactTol) << est.frf.freq_hz(k) << " Hz";
  }
}

TEST(FrfEstimate, BadRecordsThrowInputErrorNamingTheRecord) {
  auto good = FirstOrderRecord(100.0, 5000);
  auto expect_where = [](std::vector<SineRecord> recs, const std::string& part,
                         spm::ident::FrfEstimateOptions o = {}) {
    try {
      spm::ident::EstimateFrf(recs, o);
      ADD_FAILURE() << "no InputError for " << part;
    } catch (const spm::InputError& e) {
      EXPECT_NE(e.Where().find(part), std::string::npos) << e.what();
    }
  };
  expect_where({}, "records");
  auto short_rec = FirstOrderRecord(100.0, 600);  // 2.4 periods < 4 blocks
  expect_where({short_rec}, "records[0]");
  auto nyq = good;
  nyq.freq_hz = 12500.0;
  expect_where({good, nyq}, "records[1].freq_hz");
  auto nan = good;
  nan.freq_hz = 200.0;
  nan.y(17) = std::nan("");
  expect_where({good, nan}, "records[1].y[17]");
  auto sizes = good;
  sizes.y.conservativeResize(100);
  expect_where({sizes}, "records[0]");
  expect_where({good, good}, "records[1].freq_hz");
  spm::ident::FrfEstimateOptions bad;
  bad.num_blocks = 0;
  expect_where({good}, "FrfEstimateOptions::num_blocks", bad);
}

}  // namespace
