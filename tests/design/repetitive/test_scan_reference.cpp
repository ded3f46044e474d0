// Tests of references, the zero-phase prefilter and the error measures of Aridogan, Shan & Leang
// (spm/design/repetitive/scan_reference.h, tracking_error.h): eqs. (16), (17), section 4.5's prefilter, Fig. 1(b)'s triangle.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "compare_matrices.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/sim/errors.h"

namespace spm::design {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 1e-4;
// Closed forms evaluated in double: a few ulps.
constexpr double kTol = 1e-12;

TEST(TriangleReference, StartsAtTheOffsetAndPeaksAtQuarterPeriods) {
  const int N = 400;
  const Eigen::VectorXd r = TriangleReference(25.0, 25.0, kTs, 3 * N, 1.5);
  EXPECT_NEAR(r(0), 1.5, kTol);
  EXPECT_NEAR(r(N / 4), 26.5, kTol);
  EXPECT_NEAR(r(N / 2), 1.5, kTol);
  EXPECT_NEAR(r(3 * N / 4), -23.5, kTol);
  EXPECT_NEAR(r(10) - r(9), 4.0 * 25.0 / N, kTol);  // slope 4 A / N per sample
  EXPECT_EQ((r.segment(N, N) - r.head(N)).cwiseAbs().maxCoeff(), 0.0);  // bit-identical periods
  EXPECT_THROW(TriangleReference(1.0, 0.0, kTs, 10), InputError);
}

TEST(Butterworth, HasUnitDcGainAndMinus3dBAtTheCutoff) {
  for (double fc : {100.0, 250.0, 1000.0, 4000.0}) {
    const Biquad f = ButterworthLowpass2(fc, kTs);
    EXPECT_NEAR((f.b0 + f.b1 + f.b2) / (1.0 + f.a1 + f.a2), 1.0, kTol);
    Eigen::VectorXd w(1);
    w << 2 * kPi * fc;
    EXPECT_NEAR(std::abs(BiquadResponse(f, kTs, w)(0)), 1.0 / std::sqrt(2.0), kTol) << fc;
    // Butterworth (maximally flat): |H|^2 = 1 / (1 + (tan(w T/2) / tan(w_c T/2))^4).
    w << 2 * kPi * 0.37 * fc;
    const double ratio = std::tan(kPi * 0.37 * fc * kTs) / std::tan(kPi * fc * kTs);
    EXPECT_NEAR(std::norm(BiquadResponse(f, kTs, w)(0)), 1.0 / (1.0 + std::pow(ratio, 4)), kTol);
  }
  EXPECT_THROW(ButterworthLowpass2(5000.0, kTs), InputError);
}

// Least-squares fit of x[k] ~ a sin(w k) + b cos(w k) over [lo, hi): returns (amplitude, phase).
std::pair<double, double> FitSinusoid(const Eigen::VectorXd& x, double w, int lo, int hi) {
  Eigen::MatrixXd M(hi - lo, 2);
  for (int k = lo; k < hi; ++k) {
    M(k - lo, 0) = std::sin(w * k);
    M(k - lo, 1) = std::cos(w * k);
  }
  const Eigen::Vector2d c = M.colPivHouseholderQr().solve(x.segment(lo, hi - lo));
  return {std::hypot(c(0), c(1)), std::atan2(c(1), c(0))};
}

TEST(ZeroPhaseFilter, DelaysASinusoidByZeroInTheInterior) {
  const Biquad f = ButterworthLowpass2(250.0, kTs);
  for (double f_sig : {25.0, 150.0, 250.0, 600.0}) {
    const double w = 2 * kPi * f_sig * kTs;  // rad/sample
    const int n = 8000;
    Eigen::VectorXd x(n);
    for (int k = 0; k < n; ++k) x(k) = std::sin(w * k);
    Eigen::VectorXd wr(1);
    wr << 2 * kPi * f_sig;
    const double gain = std::norm(BiquadResponse(f, kTs, wr)(0));  // |H|^2
    // Non-periodic (reflection) padding: the interior, 1000 samples from the ends.
    const Eigen::VectorXd y = ZeroPhaseFilter(f, x, false);
    const auto [amp, phase] = FitSinusoid(y, w, 1000, n - 1000);
    EXPECT_NEAR(phase, 0.0, 1e-9) << f_sig;
    EXPECT_NEAR(amp, gain, 1e-9) << f_sig;
    // A causal pass has the biquad's phase lag: the zero phase is not trivial.
    const auto [amp1, phase1] = FitSinusoid(FilterForward(f, x), w, 1000, n - 1000);
    EXPECT_GT(std::abs(phase1), 0.01) << f_sig;
    (void)amp1;
  }
}

TEST(ZeroPhaseFilter, PeriodicModeIsExactOnWholePeriodsEverywhere) {
  const Biquad f = ButterworthLowpass2(250.0, kTs);
  const int N = 400;  // 25 Hz
  const double w = 2 * kPi * 3.0 / N;  // third harmonic
  Eigen::VectorXd x(5 * N);
  for (int k = 0; k < x.size(); ++k) x(k) = std::cos(w * k);
  Eigen::VectorXd wr(1);
  wr << w / kTs;
  const double gain = std::norm(BiquadResponse(f, kTs, wr)(0));
  const Eigen::VectorXd y = ZeroPhaseFilter(f, x, true);
  EXPECT_TRUE(spm::test::CompareMatrices(y, Eigen::VectorXd(gain * x), 1e-12));
  // A filtered triangle stays odd-symmetric about its zero crossing at k = 0 (zero phase).
  const Eigen::VectorXd tri = ZeroPhaseFilter(f, TriangleReference(25.0, 25.0, kTs, 2 * N), true);
  EXPECT_NEAR(tri(0), 0.0, 1e-12);
  EXPECT_NEAR(tri(N / 4 - 10), -tri(3 * N / 4 + 10), 1e-12);
  EXPECT_NEAR(tri(10), -tri(2 * N - 10), 1e-12);
}

TEST(TrackingErrors, MaxAndRmsOfAKnownErrorSignal) {
  // y = r + A sin(2 pi k / N) over whole periods with r = 0 in the window: range 2A,
  // e_max = A / 2A = 50 %, e_rms = (A / sqrt 2) / 2A = 35.355 %.
  const int N = 400;
  const double A = 3.0;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(6 * N), y(6 * N);
  for (int k = 0; k < y.size(); ++k) y(k) = A * std::sin(2 * kPi * k / N) * (k < 4 * N ? 5.0 : 1.0);
  const TrackingErrors e = LastPeriodsErrors(y, r, N);
  EXPECT_NEAR(e.e_max_pct, 50.0, kTol * 100);
  EXPECT_NEAR(e.e_rms_pct, 100.0 / (2.0 * std::sqrt(2.0)), kTol * 100);
  EXPECT_NEAR(e.range, 2 * A, kTol);
  // Range from y (eq. (16)), not r: a tracking case with y = r + 0.1 on a triangle of range 50.
  const Eigen::VectorXd tri = TriangleReference(25.0, 25.0, kTs, 4 * N);
  const Eigen::VectorXd yt = tri.array() + 0.1;
  const TrackingErrors et = LastPeriodsErrors(yt, tri, N);
  EXPECT_NEAR(et.e_max_pct, 0.1 / 50.0 * 100.0, kTol);
  EXPECT_NEAR(et.e_rms_pct, 0.1 / 50.0 * 100.0, kTol);
  EXPECT_THROW(LastPeriodsErrors(y.head(N), r.head(N), N), InputError);
}

TEST(TrackingErrors, ErrorPerCycleFollowsAGeometricDecay) {
  const int N = 100;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(8 * N), y(8 * N);
  for (int k = 0; k < y.size(); ++k) y(k) = std::pow(0.5, k / N) * std::sin(2 * kPi * k / N + 0.3);
  const Eigen::MatrixXd c = ErrorPerCycle(y, r, N);
  ASSERT_EQ(c.rows(), 8);
  for (int i = 1; i < 8; ++i) EXPECT_NEAR(c(i, 2) / c(i - 1, 2), 0.5, kTol);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(c(i, 0), 50.0, 0.05);  // per-cycle range (sampled peaks: 1 - cos(pi/N))
}

TEST(TrackingErrors, CycleMaxErrorInPercentOfAFixedRangeScalesTheAbsoluteColumn) {
  // Cycle c has a constant error 0.1 (c + 1) V; with 96 um/V over a 2 x 25 um range the largest
  // error is 100 * 0.1 (c + 1) * 96 / 50 = 19.2 (c + 1) %, whatever the cycle's own range.
  const int N = 10;
  Eigen::VectorXd r(3 * N), y(3 * N);
  for (int k = 0; k < y.size(); ++k) {
    r(k) = std::sin(2 * kPi * k / N);
    y(k) = r(k) + 0.1 * (k / N + 1);
  }
  const std::vector<double> pct = CycleMaxErrorPctOfRange(ErrorPerCycle(y, r, N), 96.0, 50.0);
  ASSERT_EQ(pct.size(), 3u);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(pct[c], 19.2 * (c + 1), 1e-12);
  EXPECT_THROW(CycleMaxErrorPctOfRange(Eigen::MatrixXd::Zero(2, 2), 1.0, 1.0), InputError);
}

}  // namespace
}  // namespace spm::design
