// The z scan of a height image (afm_zscan.h) against closed forms: the line period in samples;
// a perfect loop (y = r) records the image exactly when the pixels fall on samples; a loop that
// is a pure delay of d samples records a linear line shifted by d samples, an error of
// -slope d / (samples per pixel) on the trace and +slope d / (samples per pixel) on the
// retrace; the loop of an integral controller around b / (z - a) has the roots of
// (z - 1)(z - a) + K T b z as poles; an unstable loop is reported, not simulated.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "spm/sim/afm_zscan.h"
#include "spm/sim/errors.h"
#include "spm/sim/discretize.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/simulate.h"

namespace spm::sim {
namespace {

constexpr double kTs = 4e-5;
// Sums and products of a few numbers of order 100: rounding only.
constexpr double kRoundTol = 1e-10;

TEST(LinePeriodSamples, IsTheWholeNumberOfSamplesOrBadInput) {
  EXPECT_EQ(LinePeriodSamples(25.0, kTs), 1000);
  EXPECT_EQ(LinePeriodSamples(1.0, kTs), 25000);
  EXPECT_THROW(LinePeriodSamples(30.0, kTs), InputError);      // 833.33 samples
  EXPECT_THROW(LinePeriodSamples(10000.0, kTs), InputError);   // 2.5 samples
  EXPECT_THROW(LinePeriodSamples(12500.0, kTs), InputError);   // 2 samples < 4
}

Eigen::MatrixXd Ramp(int rows, int cols, double slope) {
  Eigen::MatrixXd h(rows, cols);
  for (int l = 0; l < rows; ++l) {
    for (int j = 0; j < cols; ++j) h(l, j) = slope * j + 7.0 * l + (l % 2 ? 3.0 : 0.0);
  }
  return h;
}

TEST(SimulateZScan, APerfectLoopRecordsTheImageExactly) {
  const int rows = 6, cols = 9, per_pixel = 3, n = 2 * (cols - 1) * per_pixel;
  Eigen::MatrixXd h = Ramp(rows, cols, 2.5);
  h(2, 4) = -40.0;  // a pit pixel
  const ZScanResult r = SimulateZScan(StaticGain(Eigen::MatrixXd::Ones(1, 1), kTs), h,
                                      Eigen::MatrixXi::Zero(rows, cols), n);
  ASSERT_TRUE(r.stable);
  EXPECT_LT(r.e_max, kRoundTol);
  EXPECT_LT((r.recorded.trace - h).cwiseAbs().maxCoeff(), kRoundTol);
  EXPECT_LT((r.recorded.retrace - h).cwiseAbs().maxCoeff(), kRoundTol);
}

TEST(SimulateZScan, APureDelayShiftsALinearLineBySlopeTimesDelay) {
  const int rows = 4, cols = 9, per_pixel = 5, n = 2 * (cols - 1) * per_pixel, d = 4;
  const double slope = 2.5;
  StateSpace delay = StaticGain(Eigen::MatrixXd::Ones(1, 1), kTs);
  delay.input_delay_samples = d;
  const ZScanResult r = SimulateZScan(delay, Ramp(rows, cols, slope), Eigen::MatrixXi::Zero(rows, cols), n);
  ASSERT_TRUE(r.stable);
  const double shift = slope * d / per_pixel;  // % lag of the delayed reference
  for (int l = 0; l < rows; ++l) {
    // Trace pixel j >= 1 reads r d samples earlier on the same stroke: slope (j - d/pp).
    for (int j = 1; j < cols - 1; ++j) EXPECT_NEAR(r.error.trace(l, j), -shift, kRoundTol) << l << " " << j;
    // Retrace pixel j <= cols - 2 reads r at pixel j + d/pp of the same retrace.
    for (int j = 0; j < cols - 1; ++j) EXPECT_NEAR(r.error.retrace(l, j), shift, kRoundTol) << l << " " << j;
  }
}

TEST(TrackingLoop, HasThePolesOfTheIntegralLoopCharacteristicPolynomial) {
  const double a = 0.9, b = 0.05, K = 1500.0;
  StateSpace g{Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b), Eigen::MatrixXd::Ones(1, 1),
               Eigen::MatrixXd::Zero(1, 1), kTs, 0};
  // C(z) = K T z / (z - 1): A = 1, B = T, C = K, D = K T.
  StateSpace c{Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Constant(1, 1, kTs), Eigen::MatrixXd::Constant(1, 1, K),
               Eigen::MatrixXd::Constant(1, 1, K * kTs), kTs, 0};
  const StateSpace loop = TrackingLoop(g, ErrorFeedbackLaw(c));
  ASSERT_EQ(loop.NumStates(), 2);
  // z^2 - (1 + a - K T b) z + a = 0.
  const double p = 1.0 + a - K * kTs * b;
  const std::complex<double> disc = std::sqrt(std::complex<double>(p * p - 4.0 * a));
  std::vector<std::complex<double>> expected = {(p + disc) / 2.0, (p - disc) / 2.0};
  const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(loop.A).eigenvalues();
  std::vector<std::complex<double>> got(eig.data(), eig.data() + eig.size());
  auto by_im = [](auto x, auto y) { return x.imag() < y.imag(); };
  std::sort(expected.begin(), expected.end(), by_im);
  std::sort(got.begin(), got.end(), by_im);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(std::abs(got[i] - expected[i]), 0.0, 1e-12);
  // Integral action: unit DC gain of r -> y.
  const double dc = (loop.C * (Eigen::MatrixXd::Identity(2, 2) - loop.A).inverse() * loop.B + loop.D)(0, 0);
  EXPECT_NEAR(dc, 1.0, 1e-12);
}

TEST(SimulateZScan, ReportsAnUnstableLoopWithoutSimulatingIt) {
  StateSpace loop{Eigen::MatrixXd::Constant(1, 1, 1.5), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                  Eigen::MatrixXd::Zero(1, 1), kTs, 0};
  const ZScanResult r = SimulateZScan(loop, Ramp(3, 4, 1.0), Eigen::MatrixXi::Zero(3, 4), 12);
  EXPECT_FALSE(r.stable);
  EXPECT_DOUBLE_EQ(r.spectral_radius, 1.5);
  EXPECT_TRUE(std::isnan(r.e_rms));
}

TEST(TrackingLoopWithFeedforward, AddsTheInputDisturbanceChannelGOverOnePlusCG) {
  const double a = 0.9, b = 0.05, K = 1500.0;
  StateSpace g{Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b), Eigen::MatrixXd::Ones(1, 1),
               Eigen::MatrixXd::Zero(1, 1), kTs, 0};
  StateSpace c{Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Constant(1, 1, kTs), Eigen::MatrixXd::Constant(1, 1, K),
               Eigen::MatrixXd::Constant(1, 1, K * kTs), kTs, 0};
  const StateSpace loop = TrackingLoopWithFeedforward(g, ErrorFeedbackLaw(c));
  ASSERT_EQ(loop.NumInputs(), 2);
  // u_ff -> y is G / (1 + C G) = b (z - 1) / ((z - 1)(z - a) + K T b z): at z = 2, closed form.
  const std::complex<double> z = 2.0;
  const std::complex<double> expected = b * (z - 1.0) / ((z - 1.0) * (z - a) + K * kTs * b * z);
  const Eigen::MatrixXcd resolvent = (z * Eigen::MatrixXcd::Identity(2, 2) - loop.A.cast<std::complex<double>>()).inverse();
  const std::complex<double> got = (loop.C.cast<std::complex<double>>() * resolvent *
                                    loop.B.col(1).cast<std::complex<double>>())(0, 0) + loop.D(0, 1);
  EXPECT_NEAR(std::abs(got - expected), 0.0, 1e-12);
  // The r channel is TrackingLoop's.
  const StateSpace plain = TrackingLoop(g, ErrorFeedbackLaw(c));
  const std::complex<double> r_plain = (plain.C.cast<std::complex<double>>() * (z * Eigen::MatrixXcd::Identity(2, 2) -
                                        plain.A.cast<std::complex<double>>()).inverse() * plain.B.cast<std::complex<double>>())(0, 0) + plain.D(0, 0);
  const std::complex<double> r_ff = (loop.C.cast<std::complex<double>>() * resolvent *
                                     loop.B.col(0).cast<std::complex<double>>())(0, 0) + loop.D(0, 0);
  EXPECT_NEAR(std::abs(r_ff - r_plain), 0.0, 1e-12);
}

TEST(SimulateZScanWithFeedforward, WithZeroFeedforwardRecordsWhatSimulateZScanRecords) {
  const double a = 0.9, b = 0.05, K = 1500.0;
  StateSpace g{Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b), Eigen::MatrixXd::Ones(1, 1),
               Eigen::MatrixXd::Zero(1, 1), kTs, 2};
  StateSpace c{Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Constant(1, 1, kTs), Eigen::MatrixXd::Constant(1, 1, K),
               Eigen::MatrixXd::Constant(1, 1, K * kTs), kTs, 0};
  const Eigen::MatrixXd h = Ramp(5, 11, 2.0);
  const Eigen::MatrixXi missing = Eigen::MatrixXi::Zero(5, 11);
  const ZScanResult plain = SimulateZScan(TrackingLoop(g, ErrorFeedbackLaw(c)), h, missing, 40);
  const ZScanResult ff = SimulateZScanWithFeedforward(TrackingLoopWithFeedforward(g, ErrorFeedbackLaw(c)), h, missing, 40,
                                                      [](int) { return Eigen::VectorXd::Zero(41).eval(); });
  ASSERT_TRUE(plain.stable && ff.stable);
  EXPECT_NEAR((ff.recorded.trace - plain.recorded.trace).cwiseAbs().maxCoeff(), 0.0, kRoundTol);
  EXPECT_NEAR((ff.recorded.retrace - plain.recorded.retrace).cwiseAbs().maxCoeff(), 0.0, kRoundTol);
}

// The scan by sim::Lsim line by line (the implementation before issue 17's lean stepping): the
// state at sample N of each line's Lsim trajectory starts the next line.
ZScanResult ScanByLsim(const StateSpace& loop_in, const Eigen::MatrixXd& h, const Eigen::MatrixXi& missing, int n,
                       const ZScanFeedforward& ff) {
  const StateSpace loop = AppendDelayStates(loop_in);
  Eigen::VectorXd x;
  auto line = [&](int l, const Eigen::VectorXd& r) -> Eigen::VectorXd {
    Eigen::MatrixXd u(r.size(), loop.NumInputs());
    u.col(0) = r;
    if (ff) u.col(1) = ff(l);
    if (l == 0) {
      const Eigen::VectorXd u0 = u.row(0).transpose();
      x = (Eigen::MatrixXd::Identity(loop.NumStates(), loop.NumStates()) - loop.A).partialPivLu().solve(loop.B * u0);
    }
    const LsimResult sim = Lsim(loop, u, x);
    x = sim.x.row(n).transpose();
    return sim.y.col(0);
  };
  return ScanWithLineSimulator(line, h, missing, n, 0.0);
}

TEST(SimulateZScan, RecordsBitForBitWhatALineByLineLsimRecords) {
  // A 2-state plant with a 2-sample input delay under a PI law: 6 loop states.
  StateSpace g{(Eigen::MatrixXd(2, 2) << 1.2, -0.5, 1.0, 0.0).finished(), (Eigen::MatrixXd(2, 1) << 1.0, 0.0).finished(),
               (Eigen::MatrixXd(1, 2) << 0.08, 0.06).finished(), Eigen::MatrixXd::Zero(1, 1), kTs, 2};
  StateSpace c{Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Constant(1, 1, kTs), Eigen::MatrixXd::Constant(1, 1, 500.0),
               Eigen::MatrixXd::Constant(1, 1, 0.2 + 500.0 * kTs), kTs, 0};
  Eigen::MatrixXd h = Ramp(6, 13, 1.5);
  h(2, 5) = -4.0;  // a step inside a line
  const Eigen::MatrixXi missing = Eigen::MatrixXi::Zero(6, 13);
  const StateSpace loop = TrackingLoop(g, ErrorFeedbackLaw(c));
  const ZScanResult fast = SimulateZScan(loop, h, missing, 48);
  const ZScanResult ref = ScanByLsim(loop, h, missing, 48, nullptr);
  ASSERT_TRUE(fast.stable);
  EXPECT_TRUE(fast.recorded.trace == ref.recorded.trace);
  EXPECT_TRUE(fast.recorded.retrace == ref.recorded.retrace);
  EXPECT_EQ(fast.e_rms, ref.e_rms);

  const StateSpace loop_ff = TrackingLoopWithFeedforward(g, ErrorFeedbackLaw(c));
  const ZScanFeedforward ff = [](int l) { return Eigen::VectorXd::LinSpaced(49, 0.1 * l, -0.2 * l).eval(); };
  const ZScanResult fast_ff = SimulateZScanWithFeedforward(loop_ff, h, missing, 48, ff);
  const ZScanResult ref_ff = ScanByLsim(loop_ff, h, missing, 48, ff);
  ASSERT_TRUE(fast_ff.stable);
  EXPECT_TRUE(fast_ff.recorded.trace == ref_ff.recorded.trace);
  EXPECT_TRUE(fast_ff.recorded.retrace == ref_ff.recorded.retrace);
}

}  // namespace
}  // namespace spm::sim
