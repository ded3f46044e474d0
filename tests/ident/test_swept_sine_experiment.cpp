// The simulated swept-sine experiment (ident::SweptSineExperiment, used by spm-ident [experiment]
// and spm-lqr): on a noise-free first-order plant with input delay, the measured FRF is the
// closed form G(e^{j w ts}) e^{-j w n_d ts} at the frequencies the experiment used; the grid is
// log or even as asked; bad grids and truths are bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "spm/ident/swept_sine_experiment.h"
#include "spm/sim/errors.h"

namespace {

constexpr double kTs = 4e-5;
constexpr double kA = 0.5, kB = 0.25;  // x[k+1] = a x[k] + b u[k - n_d], y = x: G(z) = b / (z - a)
constexpr int kDelay = 3;
// A noise-free estimate: rounding in sums of ~1e4 terms (~1e-12), and a transient 0.5^settle
// samples (>= 500 samples here: nil), asked 1e-9.
constexpr double kExactTol = 1e-9;

spm::sim::StateSpace FirstOrder() {
  spm::sim::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, kA);
  g.B = Eigen::MatrixXd::Constant(1, 1, kB);
  g.C = Eigen::MatrixXd::Constant(1, 1, 1.0);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = kTs;
  g.input_delay_samples = kDelay;
  return g;
}

std::complex<double> ClosedForm(double f_hz) {
  const double theta = 2.0 * std::numbers::pi * f_hz * kTs;
  return kB / (std::polar(1.0, theta) - kA) * std::polar(1.0, -theta * kDelay);
}

spm::sim::SweptSineOptions NoiseFree() {
  spm::sim::SweptSineOptions sine;
  sine.settle_time_s = 500 * kTs;
  sine.num_periods = 8;
  return sine;
}

TEST(SweptSineExperiment, MeasuresTheClosedFormResponseOfADelayedFirstOrderPlant) {
  const spm::ident::ExcitationGrid grid{20.0, 10000.0, 25, false};
  const spm::ident::FrfEstimate est =
      spm::ident::SweptSineExperiment(FirstOrder(), grid, NoiseFree(), spm::ident::FrfEstimateOptions{});
  ASSERT_EQ(est.frf.freq_hz.size(), 25);
  ASSERT_EQ(est.frf.coherence.size(), 25);  // num_blocks = 4 (default) gives a coherence
  for (Eigen::Index k = 0; k < est.frf.freq_hz.size(); ++k) {
    const double f = est.frf.freq_hz(k);
    const std::complex<double> g = ClosedForm(f);
    EXPECT_LE(std::abs(est.frf.response(k) - g) / std::abs(g), kExactTol) << f << " Hz";
    EXPECT_NEAR(est.frf.coherence(k), 1.0, kExactTol) << f << " Hz";
  }
}

TEST(SweptSineExperiment, UsesTheLogOrEvenGridAskedForUpToTheSnapToWholePeriods) {
  for (bool even : {false, true}) {
    const spm::ident::ExcitationGrid grid{100.0, 5000.0, 11, even};
    const spm::ident::FrfEstimate est =
        spm::ident::SweptSineExperiment(FirstOrder(), grid, NoiseFree(), spm::ident::FrfEstimateOptions{});
    ASSERT_EQ(est.frf.freq_hz.size(), 11);
    for (int k = 0; k < 11; ++k) {
      const double asked = even ? 100.0 + k * (5000.0 - 100.0) / 10.0 : 100.0 * std::pow(50.0, k / 10.0);
      // Snapped to P / (N ts) with N = round(n), n = P / (f ts): |f' - f| / f = |N - n| / N <= 0.5 / (n - 0.5).
      const double n = NoiseFree().num_periods / (asked * kTs);
      EXPECT_LE(std::abs(est.frf.freq_hz(k) - asked) / asked, 0.5 / (n - 0.5) + 1e-12)
          << (even ? "even " : "log ") << k;
    }
  }
}

TEST(SweptSineExperiment, AFrequencyAtOrAboveNyquistIsBadInputNamingTheGrid) {
  const spm::ident::ExcitationGrid grid{10.0, 0.5 / kTs, 5, false};
  try {
    spm::ident::SweptSineExperiment(FirstOrder(), grid, NoiseFree(), spm::ident::FrfEstimateOptions{});
    FAIL() << "no error";
  } catch (const spm::InputError& e) {
    EXPECT_EQ(e.Where(), "ExcitationGrid::freq_max_hz");
  }
}

TEST(SweptSineExperiment, AContinuousTruthOrAnEmptyGridIsBadInput) {
  spm::sim::StateSpace continuous = FirstOrder();
  continuous.ts_s = 0.0;
  continuous.input_delay_samples = 0;
  const spm::ident::ExcitationGrid grid{10.0, 1000.0, 5, false};
  EXPECT_THROW(spm::ident::SweptSineExperiment(continuous, grid, NoiseFree(), {}), spm::InputError);
  const spm::ident::ExcitationGrid one_point{10.0, 1000.0, 1, false};
  EXPECT_THROW(spm::ident::SweptSineExperiment(FirstOrder(), one_point, NoiseFree(), {}), spm::InputError);
}

}  // namespace
