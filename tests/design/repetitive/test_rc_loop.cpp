// Tests of the plug-in RC loop of Aridogan, Shan & Leang (spm/design/repetitive/rc_loop.h): the Q filter
// of eq. (15), the circular buffer of Fig. 11 against the state-space model with its N delay
// states, and the loop of Fig. 2(a).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/simulate.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = std::numbers::pi;
constexpr double kTs = 1e-4;  // 10 kHz, the paper's sampling


// Closed-form evaluation (|z| = 1) of a few rational terms: rounding only.
constexpr double kClosedFormTol = 1e-13;
// Circular buffer vs state-space model simulated by sim::Lsim: the same recursion evaluated in a
// different order; the issue asks 1e-12 (relative to the signal's scale).
constexpr double kImplTol = 1e-12;

TEST(QFilter, HasUnitDcGainAndMinus3dBAtTheCutoff) {
  for (double fc : {50.0, 250.0, 486.0, 1000.0, 2000.0, 4000.0, 4999.0}) {
    const QFilter q = DesignQFilter(fc, kTs);
    EXPECT_NEAR(std::abs(q.a) + std::abs(q.b), 1.0, kClosedFormTol) << fc;
    EXPECT_NEAR(q.a / (1.0 + q.b), 1.0, kClosedFormTol) << fc;  // Q(1)
    const Complex zc = std::polar(1.0, 2 * kPi * fc * kTs);
    EXPECT_NEAR(std::abs(q.a / (zc + q.b)), 1.0 / std::sqrt(2.0), kClosedFormTol) << fc;
    // Monotone low-pass: below the cutoff above 1/sqrt(2), above it below.
    const Complex zl = std::polar(1.0, 2 * kPi * 0.5 * fc * kTs);
    EXPECT_GT(std::abs(q.a / (zl + q.b)), 1.0 / std::sqrt(2.0));
  }
  // 250 Hz at 10 kHz: p = c - sqrt(c^2 - 1), c = 2 - cos(0.05 pi) = 1.0123116594...
  const QFilter q = DesignQFilter(250.0, kTs);
  const double c = 2.0 - std::cos(0.05 * kPi);
  EXPECT_NEAR(-q.b, c - std::sqrt(c * c - 1.0), 1e-12);
  EXPECT_NEAR(-q.b, 0.854911, 1e-6);
}

TEST(QFilter, ResponseAndStateSpaceAgree) {
  const QFilter q = DesignQFilter(250.0, kTs);
  const Eigen::VectorXd w = sim::LogSpace(1.0, kPi / kTs, 50);
  const Eigen::VectorXcd a = QFilterResponse(q, w);
  const Eigen::VectorXcd b = sim::FrequencyResponseSiso(QFilterToStateSpace(q), w);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), kClosedFormTol);
}

TEST(QFilter, CutoffAtOrAboveNyquistIsAnInputError) {
  EXPECT_THROW(DesignQFilter(5000.0, kTs), InputError);
  EXPECT_THROW(DesignQFilter(6000.0, kTs), InputError);
  EXPECT_THROW(DesignQFilter(0.0, kTs), InputError);
  RcOptions rc;
  rc.q_cutoff_hz = 5000.0;
  EXPECT_THROW(rc.ValidateFor(400, kTs), InputError);
}

TEST(RcOptions, PeriodNotAWholeNumberOfSamplesIsAnInputError) {
  EXPECT_EQ(SamplesPerPeriod(25.0, kTs), 400);
  EXPECT_EQ(SamplesPerPeriod(5.0, kTs), 2000);
  EXPECT_EQ(SamplesPerPeriod(10.0, kTs), 1000);
  EXPECT_THROW(SamplesPerPeriod(30.0, kTs), InputError);   // 333.33 samples
  EXPECT_THROW(SamplesPerPeriod(1e4, kTs), InputError);    // N = 1
  EXPECT_THROW(SamplesPerPeriod(-5.0, kTs), InputError);
}

TEST(RcOptions, LeadsReachingThePeriodOrNonPositiveGainAreInputErrors) {
  RcOptions rc;
  rc.m1 = 300;
  rc.m2 = 100;
  EXPECT_THROW(rc.ValidateFor(400, kTs), InputError);  // m1 + m2 = N
  rc.m2 = 99;
  EXPECT_NO_THROW(rc.ValidateFor(400, kTs));
  rc = RcOptions{};
  rc.krc = 0.0;
  EXPECT_THROW(rc.Validate(), InputError);
  rc.krc = -0.4;
  EXPECT_THROW(RepetitiveController(rc, 400, kTs), InputError);
  rc = RcOptions{};
  rc.m1 = -1;
  EXPECT_THROW(RepetitiveToStateSpace(rc, 400, kTs), InputError);
  int count = 0;
  rc.VisitFields([&](const char*, auto&, const char*, const char*) { ++count; });
  EXPECT_EQ(count, 4);
}

TEST(RepetitiveController, CircularBufferEqualsTheStateSpaceBlockOnRandomErrors) {
  RcOptions rc;
  rc.krc = 0.9;
  rc.m1 = 6;
  rc.m2 = 3;
  rc.q_cutoff_hz = 500.0;
  const int N = 80;
  const sim::StateSpace g = RepetitiveToStateSpace(rc, N, kTs);
  EXPECT_EQ(g.NumStates(), N - rc.m1 + 1);
  std::mt19937 gen(11);
  std::normal_distribution<double> nd;
  const int n = 20 * N;
  Eigen::MatrixXd e(n, 1);
  for (int k = 0; k < n; ++k) e(k, 0) = nd(gen);
  const Eigen::VectorXd ref = sim::Lsim(g, e).y.col(0);
  RepetitiveController ctl(rc, N, kTs);
  Eigen::VectorXd c(n);
  for (int k = 0; k < n; ++k) c(k) = ctl.Step(e(k, 0));
  EXPECT_TRUE(spm::test::CompareMatrices(c, ref, kImplTol));
  // The generator starts empty: the first nonzero correction is s[1] (Q is strictly proper)
  // read through the delay D - m2 = N - m1 - m2, at sample N - m1 - m2 + 1.
  EXPECT_EQ(c.head(N - rc.m1 - rc.m2 + 1).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NE(c(N - rc.m1 - rc.m2 + 1), 0.0);
}

TEST(RepetitiveController, StateSpaceBlockHasTheTransferFunctionOfEq2) {
  // e -> k_rc z^m2 a = k_rc z^m2 H / (1 - H), H = Q z^(m1 - N).
  RcOptions rc;
  rc.krc = 1.1;
  rc.m1 = 6;
  rc.m2 = 7;
  rc.q_cutoff_hz = 1000.0;
  const int N = 40;
  const sim::StateSpace g = RepetitiveToStateSpace(rc, N, kTs);
  const QFilter q = DesignQFilter(rc.q_cutoff_hz, kTs);
  // Frequencies away from the harmonics (where |1 - H| is small and the FRF large).
  Eigen::VectorXd w(4);
  w << 2 * kPi * 137.0, 2 * kPi * 1130.0, 2 * kPi * 2222.0, 2 * kPi * 4100.0;
  const Eigen::VectorXcd f = sim::FrequencyResponseSiso(g, w);
  for (int i = 0; i < w.size(); ++i) {
    const Complex z = std::polar(1.0, w(i) * kTs);
    const Complex h = q.a / (z + q.b) * std::pow(z, rc.m1 - N);
    const Complex ref = rc.krc * std::pow(z, rc.m2) * h / (1.0 - h);
    EXPECT_LT(std::abs(f(i) - ref), 1e-10 * std::max(1.0, std::abs(ref))) << i;
  }
}

TEST(RcControllerResponse, EqualsTheResponseOfTheControllerRealization) {
  // G_c (1 + k_rc z^m2 H / (1 - H)) in closed form against the resolvent of the N - m1 + 3 state
  // RcControllerStateSpace (a different algorithm: Hessenberg solve), at frequencies across the
  // band including ones next to the harmonics k / (N T_s) where |1 - H| is small.
  RcOptions rc;
  rc.krc = 1.1;
  rc.m1 = 6;
  rc.m2 = 7;
  rc.q_cutoff_hz = 1000.0;
  const PidOptions pid;
  const int N = 40;  // harmonics every 250 Hz
  Eigen::VectorXd w(7);
  w << 2 * kPi * 3.0, 2 * kPi * 137.0, 2 * kPi * 250.5, 2 * kPi * 1130.0, 2 * kPi * 2222.0, 2 * kPi * 4100.0,
      2 * kPi * 4999.0;
  const Eigen::VectorXcd closed = RcControllerResponse(pid, rc, N, w);
  const Eigen::VectorXcd ref = sim::FrequencyResponseSiso(RcControllerStateSpace(pid, rc, N), w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    // Resolvent of a 43-state model near its poles on the circle: ~1e-12 relative.
    EXPECT_LT(std::abs(closed(i) - ref(i)), 1e-10 * std::abs(ref(i))) << w(i) / (2 * kPi) << " Hz";
  }
  RcOptions bad = rc;
  bad.m1 = N - rc.m2;  // m1 + m2 = N: not causal
  EXPECT_THROW(RcControllerResponse(pid, bad, N, w), InputError);
}

TEST(RcLoop, CircularBufferLoopEqualsTheStateSpaceLoopOnATriangleScan) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  RcOptions rc;
  rc.krc = 0.4;
  rc.m1 = 6;
  rc.m2 = 2;
  rc.q_cutoff_hz = 250.0;
  const int N = SamplesPerPeriod(100.0, kTs);  // 100 states in the delay line
  const Eigen::VectorXd r =
      ZeroPhaseFilter(ButterworthLowpass2(250.0, kTs), TriangleReference(25.0, 100.0, kTs, 20 * N), true);
  const LoopTrajectory t = SimulateRcLoop(plant, pid, rc, N, r);
  const sim::StateSpace cl = RcLoopStateSpace(plant, pid, rc, N);
  EXPECT_EQ(cl.NumStates(), plant.NumStates() + 2 + N - rc.m1 + 1);
  const sim::LsimResult ref = sim::Lsim(cl, Eigen::MatrixXd(r));
  EXPECT_TRUE(spm::test::CompareMatrices(t.y, Eigen::VectorXd(ref.y.col(0)), kImplTol));
  EXPECT_TRUE(spm::test::CompareMatrices(t.e, Eigen::VectorXd(r - ref.y.col(0)), kImplTol));
}

// The loop of RcLoop::Step with the plant update written as the plain row sums
// x_next(i) = B(i) u + sum_j A(i, j) x(j), j = 0..n-1 in order (the arithmetic RcLoop had before
// it summed rows with the same span in pairs; the zeros it skips add +-0, which leaves a sum's
// value unchanged). Plant without feedthrough.
Eigen::VectorXd ScalarRowSumLoop(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc, int N,
                                 const Eigen::VectorXd& r) {
  PidController c(pid);
  RepetitiveController q(rc, N, pid.sample_time_s);
  const int n = static_cast<int>(plant.NumStates());
  std::vector<double> x(n, 0.0), xn(n, 0.0);
  Eigen::VectorXd y(r.size());
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    double cx = 0.0;
    for (int i = 0; i < n; ++i) cx += plant.C(0, i) * x[i];
    y(k) = cx;
    const double e = r(k) - cx;
    const double corr = q.Step(e);
    const double u = c.Step(e + corr);
    for (int i = 0; i < n; ++i) {
      double acc = plant.B(i, 0) * u;
      for (int j = 0; j < n; ++j) acc += plant.A(i, j) * x[j];
      xn[i] = acc;
    }
    x.swap(xn);
  }
  return y;
}

TEST(RcLoop, PairedRowSumsEqualThePlainRowSumsBitForBit) {
  // A series realization (block lower triangular, as the studies' modal plants): rows with the
  // same nonzero span form pairs, the first-order section's row and the 2 x 2 blocks around it
  // do not, so both of Step's paths run. Exact equality, sample by sample.
  sim::StateSpace lag;
  lag.A = Eigen::MatrixXd::Constant(1, 1, -2.0 * kPi * 3000.0);
  lag.B = Eigen::MatrixXd::Constant(1, 1, 2.0 * kPi * 3000.0);
  lag.C = Eigen::MatrixXd::Constant(1, 1, 1.0);
  lag.D = Eigen::MatrixXd::Zero(1, 1);
  const sim::StateSpace lag_d = sim::C2dZoh(lag, kTs);
  sim::StateSpace plant = test::RcStandInPlant(900.0, 0.1, kTs);
  plant = sim::Series(plant, lag_d);
  plant = sim::Series(plant, test::RcStandInPlant(2100.0, 0.05, kTs));
  plant = sim::Series(plant, test::RcStandInPlant(3700.0, 0.05, kTs));
  ASSERT_EQ(plant.NumStates(), 7);
  const PidOptions pid;
  RcOptions rc;
  rc.krc = 0.8;
  rc.m1 = 4;
  rc.m2 = 3;
  rc.q_cutoff_hz = 1000.0;
  const int N = 100;
  const Eigen::VectorXd r =
      ZeroPhaseFilter(ButterworthLowpass2(250.0, kTs), TriangleReference(25.0, 100.0, kTs, 20 * N), true);
  const LoopTrajectory t = SimulateRcLoop(plant, pid, rc, N, r);
  const Eigen::VectorXd ref = ScalarRowSumLoop(plant, pid, rc, N, r);
  ASSERT_GT(ref.cwiseAbs().maxCoeff(), 1.0);  // the loop tracks the +-25 scan
  long differ = 0;
  for (Eigen::Index k = 0; k < r.size(); ++k) differ += t.y(k) != ref(k);
  EXPECT_EQ(differ, 0);
}

TEST(RcLoop, PlantWithFeedthroughAndInputDelayMatchesTheStateSpaceLoop) {
  sim::StateSpace plant = test::RcStandInPlant(800.0, 0.2, kTs);
  plant.D(0, 0) = 0.05;
  plant.input_delay_samples = 2;
  const PidOptions pid;
  RcOptions rc;
  rc.krc = 0.3;
  rc.m1 = 3;
  rc.m2 = 1;
  rc.q_cutoff_hz = 300.0;
  const int N = 50;
  const Eigen::VectorXd r = TriangleReference(1.0, 1.0 / (N * kTs), kTs, 10 * N);
  const LoopTrajectory t = SimulateRcLoop(plant, pid, rc, N, r);
  const sim::LsimResult ref = sim::Lsim(RcLoopStateSpace(plant, pid, rc, N), Eigen::MatrixXd(r));
  EXPECT_TRUE(spm::test::CompareMatrices(t.y, Eigen::VectorXd(ref.y.col(0)), kImplTol));
}

TEST(RcLoop, PidLoopWithoutRcEqualsItsStateSpaceModel) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const int N = 400;
  const Eigen::VectorXd r = TriangleReference(25.0, 25.0, kTs, 5 * N);
  const LoopTrajectory t = SimulatePidLoop(plant, pid, r);
  const sim::LsimResult ref = sim::Lsim(PidLoopStateSpace(plant, pid), Eigen::MatrixXd(r));
  EXPECT_TRUE(spm::test::CompareMatrices(t.y, Eigen::VectorXd(ref.y.col(0)), kImplTol));
  EXPECT_EQ(t.c.cwiseAbs().maxCoeff(), 0.0);
}

TEST(RcLoop, RcAgreesWithPidDuringTheFirstPeriodAndThenReducesTheError) {
  // Section 5: "the action of the repetitive controller is delayed by one scan period".
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  RcOptions rc;
  rc.krc = 0.4;
  rc.m1 = 6;
  const int N = 400;  // 25 Hz
  const Eigen::VectorXd r =
      ZeroPhaseFilter(ButterworthLowpass2(250.0, kTs), TriangleReference(25.0, 25.0, kTs, 20 * N), true);
  const LoopTrajectory with_rc = SimulateRcLoop(plant, pid, rc, N, r);
  const LoopTrajectory without = SimulatePidLoop(plant, pid, r);
  const int quiet = N - rc.m1 - rc.m2;
  EXPECT_EQ((with_rc.y.head(quiet) - without.y.head(quiet)).cwiseAbs().maxCoeff(), 0.0);
  const TrackingErrors e_rc = LastPeriodsErrors(with_rc.y, r, N);
  const TrackingErrors e_pid = LastPeriodsErrors(without.y, r, N);
  EXPECT_LT(e_rc.e_max_pct, 0.5 * e_pid.e_max_pct);
  const Eigen::MatrixXd per_cycle = ErrorPerCycle(with_rc.y, r, N);
  EXPECT_LT(per_cycle(19, 2), per_cycle(1, 2));
}

}  // namespace
}  // namespace spm::design
