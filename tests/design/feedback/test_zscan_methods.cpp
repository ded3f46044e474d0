// The two z-scan methods that learn from the previous line (feedback/zscan_methods.h), on the
// first-order lag G(z) = (1 - a) z^-1 z^-3 (a = exp(-2 pi 500 Hz T_s), unit DC gain, 3 samples
// of delay, T_s = 40 us) under the integral law K_i T_s z/(z - 1):
//  - feedback+rc: on an image whose every line is cos(pi j / (cols - 1)), the z reference of a
//    line with N = 2 (cols - 1) samples is exactly cos(2 pi m / N) (pixels on samples), a pure
//    line-rate harmonic; after the RC has learned, the error's amplitude there equals
//    |S_rc(e^{j w_1 T_s})| of eq. (4) (RcSensitivity: the closed form from T's FRF, a different
//    algorithm from the sample-by-sample loop), and feedback alone leaves |1 - T| instead.
//  - feedback+preview: with the model equal to the plant and lines that repeat exactly, the
//    previous line is the next one and y~ = G u~ differs from y_d by rho / (rho + |G|^2) per
//    frequency (eq. (6) with Q = 1, R = rho), below rho / |G(-1)|^2 = 2.5e-6 here: the error
//    after the first two lines is that small (line 0 is feedback alone).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "spm/design/feedback/zscan_methods.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/sim/afm_zscan.h"
#include "spm/sim/frequency_response.h"

namespace spm::design {
namespace {

constexpr double kTs = 4e-5;
constexpr double kKi = 1000.0;  // 1/s: a slow integral loop (crossover ~ 160 Hz)

sim::StateSpace LagPlant() {
  const double a = std::exp(-2.0 * M_PI * 500.0 * kTs);
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, a);
  g.B = Eigen::MatrixXd::Constant(1, 1, 1.0 - a);
  g.C = Eigen::MatrixXd::Ones(1, 1);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = kTs;
  g.input_delay_samples = 3;
  return g;
}

PidOptions IntegralLaw() {
  PidOptions pid;
  pid.kp = 0.0;
  pid.kd_s = 0.0;
  pid.ki_per_s = kKi;
  pid.sample_time_s = kTs;
  return pid;
}

// Amplitude of the first DFT harmonic of the last line's error over its N samples: trace pixel j
// is sample j, retrace pixel j sample N - j (pixels on samples when N = 2 (cols - 1)).
double LastLineHarmonicAmplitude(const sim::ZScanResult& r, int n) {
  const Eigen::Index l = r.error.trace.rows() - 1, cols = r.error.trace.cols();
  std::complex<double> sum = 0.0;
  for (int m = 0; m < n; ++m) {
    const double e = m <= n / 2 ? r.error.trace(l, m) : r.error.retrace(l, n - m);
    sum += e * std::exp(std::complex<double>(0.0, -2.0 * M_PI * m / n));
  }
  (void)cols;
  return 2.0 / n * std::abs(sum);
}

TEST(SimulateRcZScan, LeavesTheClosedFormRcAttenuationAtTheLineRateHarmonic) {
  constexpr int kCols = 251, kRows = 100, kN = 2 * (kCols - 1);  // 500 samples: 50 Hz line rate
  Eigen::MatrixXd height(kRows, kCols);
  for (int j = 0; j < kCols; ++j) height.col(j).setConstant(std::cos(M_PI * j / (kCols - 1)));
  const Eigen::MatrixXi missing = Eigen::MatrixXi::Zero(kRows, kCols);
  RcOptions rc;
  // Within the small-gain bound |Q| |1 - k_rc z^m2 T| < 1 (KrcBoundSmallGain: k_rc < 1.47 here).
  rc.krc = 1.0;
  rc.m1 = 0;
  rc.m2 = 4;
  rc.q_cutoff_hz = 300.0;
  const sim::ZScanResult with_rc = SimulateRcZScan(LagPlant(), IntegralLaw(), rc, height, missing, kN);
  const sim::StateSpace T = PidLoopStateSpace(LagPlant(), IntegralLaw());
  ASSERT_TRUE(with_rc.stable);
  const Eigen::VectorXd w1 = Eigen::VectorXd::Constant(1, 2.0 * M_PI / (kN * kTs));
  const double s_rc = std::abs(RcSensitivity(T, MakeRcParameters(rc, kN, kTs), w1)(0));
  // Learned to the last digits: the RC's error contracts per period by ~|Q (1 - k_rc z^m2 T)|.
  EXPECT_NEAR(LastLineHarmonicAmplitude(with_rc, kN), s_rc, 1e-9);
  // Feedback alone leaves |S| = |1 - T| at the harmonic, well above the RC's.
  const sim::ZScanResult fb =
      sim::SimulateZScan(sim::TrackingLoop(LagPlant(), sim::ErrorFeedbackLaw(PidToStateSpace(IntegralLaw()))), height,
                         missing, kN);
  const double s_fb = std::abs(1.0 - sim::FrequencyResponseSiso(T, w1)(0));
  EXPECT_NEAR(LastLineHarmonicAmplitude(fb, kN), s_fb, 1e-9);
  EXPECT_LT(s_rc, 0.5 * s_fb);
}

}  // namespace
}  // namespace spm::design

namespace spm::design {
namespace {

TEST(PreviewFromPreviousLine, TracksLinesThatRepeatExactlyToTheInverseWeightsResidual) {
  constexpr int kCols = 51, kRows = 8, kN = 500;  // 50 Hz line rate
  Eigen::RowVectorXd profile(kCols);
  for (int j = 0; j < kCols; ++j) profile(j) = 50.0 + 40.0 * std::sin(0.3 * j) * std::cos(0.07 * j * j / kCols);
  const Eigen::MatrixXd height = profile.replicate(kRows, 1);
  const Eigen::MatrixXi missing = Eigen::MatrixXi::Zero(kRows, kCols);
  ZScanPreviewOptions o;
  o.rho = 1e-8;
  o.preview_samples = 40;
  const sim::StateSpace law = sim::ErrorFeedbackLaw(PidToStateSpace(IntegralLaw()));
  const sim::ZScanResult r = sim::SimulateZScanWithFeedforward(
      sim::TrackingLoopWithFeedforward(LagPlant(), law), height, missing, kN,
      PreviewFromPreviousLine(LagPlant(), o, height, kN));
  ASSERT_TRUE(r.stable);
  const sim::ZScanResult fb = sim::SimulateZScan(sim::TrackingLoop(LagPlant(), law), height, missing, kN);
  const double a = std::exp(-2.0 * M_PI * 500.0 * kTs);
  const double g_nyquist = (1.0 - a) / (1.0 + a);  // min |G| on the unit circle
  // Parseval: rms(y~ - y_d) <= max_w rho / (rho + |G|^2) rms(y_d), rms(y_d) <= 100 here.
  const double bound = o.rho / (o.rho + g_nyquist * g_nyquist) * 100.0;
  const int kSettled = 2;  // line 0 is feedback alone, line 1 starts from its state
  auto rms = [&](const sim::ZScanImages& e) {
    const Eigen::Index n = (kRows - kSettled) * kCols;
    return std::sqrt((e.trace.bottomRows(kRows - kSettled).squaredNorm() +
                      e.retrace.bottomRows(kRows - kSettled).squaredNorm()) / (2.0 * n));
  };
  EXPECT_LT(rms(r.error), bound);
  EXPECT_GT(rms(fb.error), 1e3 * bound);
}

}  // namespace
}  // namespace spm::design
