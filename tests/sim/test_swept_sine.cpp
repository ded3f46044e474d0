// Simulated swept sine: exact steady-state records, SNR of the added noise, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "spm/sim/actuators.h"
#include "spm/sim/errors.h"
#include "spm/sim/swept_sine.h"

namespace {

using namespace spm::sim;

// Steady state of a settled record: the transient a^settle = 0.8^200 ~ 4e-20 is below rounding;
// what remains is the rounding of a few hundred recursion steps.
constexpr double kSteadyStateTol = 1e-12;

// First-order model G(z) z^-nd = b z^-nd / (z - a).
StateSpace FirstOrderWithDelay(double a, double b, double ts, int nd) {
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Constant(1, 1, a);
  sys.B = Eigen::MatrixXd::Constant(1, 1, b);
  sys.C = Eigen::MatrixXd::Ones(1, 1);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  sys.ts_s = ts;
  sys.input_delay_samples = nd;
  return sys;
}

double Rms(const Eigen::VectorXd& x) { return std::sqrt(x.squaredNorm() / x.size()); }

TEST(SweptSine, NoiseFreeRecordIsTheExactSteadyStateSineOfTheFirstOrderModel) {
  const double a = 0.8, b = 0.2, ts = 1e-3;
  const int nd = 3;
  SweptSineOptions options;
  options.amplitude_v = 0.7;
  options.settle_time_s = 0.2;  // 200 samples
  options.settle_periods = 2;
  options.num_periods = 5;
  Eigen::VectorXd freqs(3);
  freqs << 10.0, 55.5, 230.0;
  const auto records = SweptSine(FirstOrderWithDelay(a, b, ts, nd), freqs, options);
  ASSERT_EQ(records.size(), 3u);
  for (const auto& rec : records) {
    const double w = 2.0 * std::numbers::pi * rec.freq_hz;
    const std::complex<double> z = std::polar(1.0, w * ts);
    const std::complex<double> g = b * std::pow(z, -nd) / (z - a);  // independent of the code
    // Record holds exactly num_periods periods in an integer number of samples.
    EXPECT_NEAR(rec.u.size() * rec.freq_hz * ts, options.num_periods, 1e-9);
    EXPECT_GE(rec.settle_samples, 200);
    EXPECT_DOUBLE_EQ(rec.t_start_s, rec.settle_samples * ts);
    for (Eigen::Index k = 0; k < rec.u.size(); ++k) {
      const double t = (rec.settle_samples + k) * ts;
      EXPECT_NEAR(rec.u(k), 0.7 * std::sin(w * t), kSteadyStateTol);
      EXPECT_NEAR(rec.y(k), 0.7 * std::abs(g) * std::sin(w * t + std::arg(g)), kSteadyStateTol)
          << rec.freq_hz << " Hz, k " << k;
    }
    EXPECT_EQ(rec.y, rec.y_clean);
    EXPECT_EQ(rec.noise_std, 0.0);
  }
}

TEST(SweptSine, NoiseSnrMatchesTheRequestedDecibelsWithinSamplingError) {
  // N = 10000 noise samples: the sample RMS has relative standard deviation 1/sqrt(2N) = 0.7 %,
  // i.e. 0.06 dB; 5 sigma = 0.31 dB.
  constexpr double kSnrSamplingTolDb = 0.31;
  SweptSineOptions options;
  options.num_periods = 100;
  options.settle_periods = 5;
  options.snr_db = 20.0;
  Eigen::VectorXd freqs(2);
  freqs << 10.0, 40.0;  // 10000 and 2500 samples
  const auto records = SweptSine(FirstOrderWithDelay(0.9, 0.1, 1e-3, 0), freqs, options);
  const auto& rec = records[0];
  ASSERT_EQ(rec.y.size(), 10000);
  const Eigen::VectorXd noise = rec.y - rec.y_clean;
  const double snr = 20.0 * std::log10(Rms(rec.y_clean) / Rms(noise));
  EXPECT_NEAR(snr, 20.0, kSnrSamplingTolDb);
  EXPECT_NEAR(rec.noise_std, Rms(rec.y_clean) / 10.0, 1e-15);
  EXPECT_NEAR(noise.mean(), 0.0, 5.0 * rec.noise_std / std::sqrt(10000.0));
}

TEST(SweptSine, SameSeedGivesIdenticalRecordsAndAnotherSeedDoesNot) {
  SweptSineOptions options;
  options.snr_db = 30.0;
  options.seed = 42;
  Eigen::VectorXd freqs(2);
  freqs << 20.0, 80.0;
  const StateSpace sys = FirstOrderWithDelay(0.9, 0.1, 1e-3, 2);
  const auto first = SweptSine(sys, freqs, options);
  const auto second = SweptSine(sys, freqs, options);
  options.seed = 43;
  const auto third = SweptSine(sys, freqs, options);
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].y, second[i].y);  // bit-identical
    EXPECT_EQ(first[i].u, second[i].u);
    EXPECT_NE(first[i].y, third[i].y);
  }
  EXPECT_NE((first[0].y - first[0].y_clean).head(50), (first[1].y - first[1].y_clean).head(50));
}

TEST(SweptSine, RecordsDoNotDependOnTheThreadCount) {
  // Each frequency is run on its own (noise seeded by {seed, index}), longest first: two
  // workers give the one-worker records bit for bit, in the frequencies' order.
  SweptSineOptions options;
  options.snr_db = 30.0;
  Eigen::VectorXd freqs(5);
  freqs << 80.0, 5.0, 40.0, 20.0, 10.0;
  const StateSpace sys = FirstOrderWithDelay(0.9, 0.1, 1e-3, 2);
  const auto one = SweptSine(sys, freqs, options, nullptr, 1);
  const auto two = SweptSine(sys, freqs, options, nullptr, 2);
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].freq_hz, two[i].freq_hz);
    EXPECT_EQ(one[i].y, two[i].y);
    EXPECT_EQ(one[i].y_clean, two[i].y_clean);
  }
  EXPECT_NEAR(two[1].freq_hz, 5.0, 1e-9);
  // A bad frequency anywhere fails before any record is simulated, with its index.
  freqs(3) = 600.0;
  try {
    SweptSine(sys, freqs, options, nullptr, 2);
    ADD_FAILURE() << "no throw";
  } catch (const spm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("freq_hz[3]"), std::string::npos) << e.what();
  }
}

TEST(SweptSine, ActuatorNonlinearityIsAppliedBeforeTheModel) {
  StateSpace gain;
  gain.A.resize(0, 0);
  gain.B.resize(0, 1);
  gain.C.resize(1, 0);
  gain.D = Eigen::MatrixXd::Ones(1, 1);
  gain.ts_s = 1e-3;
  SaturationOptions sat_options;
  sat_options.u_max_v = 0.5;
  Saturation sat(sat_options);
  Eigen::VectorXd freqs(1);
  freqs << 25.0;
  const auto rec = SweptSine(gain, freqs, {}, &sat)[0];
  EXPECT_NEAR(rec.y.maxCoeff(), 0.5, 1e-15);
  EXPECT_NEAR(rec.y.minCoeff(), -0.5, 1e-15);
  EXPECT_NEAR(rec.u.maxCoeff(), 1.0, 1e-2);
}

TEST(SweptSine, RejectsFrequenciesAtOrAboveNyquistAndContinuousModels) {
  const StateSpace sys = FirstOrderWithDelay(0.9, 0.1, 1e-3, 0);
  Eigen::VectorXd freqs(1);
  freqs << 500.0;
  EXPECT_THROW(SweptSine(sys, freqs), spm::InputError);
  freqs << -1.0;
  EXPECT_THROW(SweptSine(sys, freqs), spm::InputError);
  StateSpace continuous = sys;
  continuous.ts_s = 0.0;
  freqs << 10.0;
  EXPECT_THROW(SweptSine(continuous, freqs), spm::InputError);
}

}  // namespace
