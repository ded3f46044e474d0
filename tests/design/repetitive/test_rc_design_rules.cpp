// Tests of the rules and choices of the RC design that spm-rc applies (Aridogan, Shan & Leang):
// the causality rule m1 + m2 < N, Assumption 2 (a stable loop without RC), the pass band on
// which eqs. (9), (12) are imposed, the best m1 of Fig. 10, the recommended grid point and the
// error reductions of Sec. 5. Expected values are hand examples and closed forms.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <climits>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/sim/errors.h"
#include "spm/sim/interconnect.h"

namespace spm::design {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 1e-4;
// LeadPhaseCrossover bisects to 1e-13 relative (rc_analysis.h); 1e-9 Hz leaves room for rounding.
constexpr double kCrossoverTolHz = 1e-9;
// Closed forms evaluated in double: a few ulps.
constexpr double kClosedFormTol = 1e-14;

sim::StateSpace Discrete(const Eigen::MatrixXd& A) {
  sim::StateSpace g;
  g.A = A;
  g.B = Eigen::MatrixXd::Ones(A.rows(), 1);
  g.C = Eigen::MatrixXd::Ones(1, A.rows());
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = kTs;
  return g;
}

// T(z) = 1/z: |T| = 1, phase -omega T_s, so theta_T = -90 deg at omega T_s = pi / 2 (f = 1/(4 T_s)).
sim::StateSpace UnitDelayT() { return Discrete(Eigen::MatrixXd::Zero(1, 1)); }

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.What() + " | " + e.Where() + " | " + e.Value();
  }
  return "";
}

TEST(LeadsWithinPeriod, HoldsExactlyWhenTheLeadsAreShorterThanAPeriod) {
  EXPECT_TRUE(LeadsWithinPeriod(0, 0, 2));
  EXPECT_TRUE(LeadsWithinPeriod(1, 0, 2));
  EXPECT_FALSE(LeadsWithinPeriod(1, 1, 2));
  EXPECT_TRUE(LeadsWithinPeriod(398, 1, 400));
  EXPECT_FALSE(LeadsWithinPeriod(399, 1, 400));
  EXPECT_FALSE(LeadsWithinPeriod(INT_MAX, INT_MAX, 400));  // no int overflow into a negative sum
}

TEST(LeadsWithinPeriod, ItsRequireNamesTheRuleTheSumAndTheContext) {
  const std::string m = MessageOf([] { RequireLeadsWithinPeriod(6, 394, 400, "sweep.m1", " at scan_hz = 25"); });
  EXPECT_NE(m.find("Violated constraint: m1 + m2 < N"), std::string::npos) << m;
  EXPECT_NE(m.find("sweep.m1"), std::string::npos) << m;
  EXPECT_NE(m.find("m1 + m2 = 400, N = 400 at scan_hz = 25"), std::string::npos) << m;
  EXPECT_NO_THROW(RequireLeadsWithinPeriod(6, 393, 400, "x"));
}

TEST(LeadsWithinPeriod, IsTheRuleOfRcOptionsAndRcParameters) {
  RcOptions o;
  o.m1 = 300;
  o.m2 = 100;
  EXPECT_NE(MessageOf([&] { o.ValidateFor(400, kTs); }).find("m1 + m2 < N (causal delay z^(m1+m2-N)) | rc.m1 | m1 + m2 = 400, N = 400"), std::string::npos);
  o.m2 = 99;
  const RcParameters p = MakeRcParameters(o, 400, kTs);
  RcParameters q = p;
  q.m2 = 100;
  EXPECT_NE(MessageOf([&] { q.Validate(); }).find("m1 + m2 < N (causal delay z^(m1+m2-N)) | rc.m1 | m1 + m2 = 400, N = 400"), std::string::npos);
}

TEST(Assumption2, HoldsForRealAndComplexPolesInsideTheUnitCircle) {
  const Assumption2Check real = CheckAssumption2(Discrete(Eigen::Vector2d(0.5, -0.9).asDiagonal()));
  EXPECT_TRUE(real.holds);
  EXPECT_NEAR(real.spectral_radius, 0.9, kClosedFormTol);
  // 0.95 times a rotation by 1 rad: the pair 0.95 e^{+-j}.
  Eigen::Matrix2d rot;
  rot << std::cos(1.0), -std::sin(1.0), std::sin(1.0), std::cos(1.0);
  const Assumption2Check pair = CheckAssumption2(Discrete(0.95 * rot));
  EXPECT_TRUE(pair.holds);
  EXPECT_NEAR(pair.spectral_radius, 0.95, kClosedFormTol);
  const Assumption2Check none = CheckAssumption2(sim::StaticGain(Eigen::MatrixXd::Constant(1, 1, 2.0), kTs));
  EXPECT_TRUE(none.holds);
  EXPECT_EQ(none.spectral_radius, 0.0);
}

TEST(Assumption2, FailsForAPoleOnOrOutsideTheCircleAndItsRequireSaysSo) {
  const Assumption2Check out = CheckAssumption2(Discrete(Eigen::Vector2d(0.5, 1.25).asDiagonal()));
  EXPECT_FALSE(out.holds);
  EXPECT_NEAR(out.spectral_radius, 1.25, kClosedFormTol);
  EXPECT_FALSE(CheckAssumption2(Discrete(Eigen::MatrixXd::Constant(1, 1, -1.0))).holds);
  const std::string m =
      MessageOf([] { RequireAssumption2(Discrete(Eigen::Vector2d(0.5, 1.25).asDiagonal()), "pid"); });
  EXPECT_NE(m.find("Violated constraint: Assumption 2"), std::string::npos) << m;
  EXPECT_NE(m.find("| pid | spectral radius 1.25"), std::string::npos) << m;
  EXPECT_NO_THROW(RequireAssumption2(Discrete(Eigen::MatrixXd::Constant(1, 1, 0.5)), "pid"));
}

TEST(KrcPassBand, IsTheQCutoffWhenItLiesBelowTheCrossover) {
  // Grid f_i = 5 i Hz (1001 points to 5 kHz); the band below 252.5 Hz holds i = 1..50.
  const Eigen::VectorXd omega = NyquistGrid(kTs, 1001);
  const KrcPassBand band = KrcPassBandOf(UnitDelayT(), 0, 252.5, omega);
  EXPECT_EQ(band.band_hz, 252.5);
  ASSERT_EQ(band.omega.size(), 50);
  EXPECT_NEAR(band.omega(0), 2 * kPi * 5.0, 1e-9);
  EXPECT_NEAR(band.omega(49), 2 * kPi * 250.0, 1e-9);
}

TEST(KrcPassBand, IsCappedAtTheNinetyDegreeCrossoverOfTheLead) {
  // 1/z crosses -90 deg at 1/(4 T_s) = 2500 Hz; grid f_i = i 5000/999 Hz puts 499 points below it.
  const Eigen::VectorXd omega = NyquistGrid(kTs, 1000);
  const KrcPassBand band = KrcPassBandOf(UnitDelayT(), 0, 4000.0, omega);
  EXPECT_NEAR(band.band_hz, 2500.0, kCrossoverTolHz);
  EXPECT_EQ(band.omega.size(), 499);
}

TEST(KrcPassBand, ReachesNyquistWhenTheLeadCancelsThePhase) {
  // z^1 T = 1: the phase is 0 everywhere, no crossover; the band is min(q_cutoff, 1/(2 T_s)).
  const Eigen::VectorXd omega = NyquistGrid(kTs, 1001);
  EXPECT_EQ(KrcPassBandOf(UnitDelayT(), 1, 4000.0, omega).band_hz, 4000.0);
  EXPECT_EQ(KrcPassBandOf(UnitDelayT(), 1, 9000.0, omega).band_hz, 5000.0);
}

TEST(KrcPassBand, BoundsAreEquationNineAndTwelveAtTheBandsUpperEnd) {
  // For T = 1/z, m2 = 0: k_rc < 2 cos(omega T_s) / (1 + gamma), smallest at the top of the band
  // (250 Hz, the last grid point below 252.5 Hz).
  const Eigen::VectorXd omega = NyquistGrid(kTs, 1001);
  const KrcPassBandBounds b = KrcBoundsOverPassBand(UnitDelayT(), 0, 252.5, omega, 0.2);
  const double k9 = 2.0 * std::cos(2 * kPi * 250.0 * kTs);
  EXPECT_EQ(b.m2, 0);
  EXPECT_EQ(b.band_hz, 252.5);
  EXPECT_EQ(b.gamma, 0.2);
  EXPECT_NEAR(b.eq9.krc_max, k9, 1e-12);
  EXPECT_NEAR(b.eq9.at_freq_hz, 250.0, 1e-9);
  EXPECT_NEAR(b.eq12.krc_max, k9 / 1.2, 1e-12);
  EXPECT_TRUE(b.eq9.satisfiable);
}

RcSweepResult Point(double e_max_pct, bool diverged = false) {
  RcSweepResult r;
  r.e_max_pct = e_max_pct;
  r.diverged = diverged;
  return r;
}

TEST(ChooseM1, PicksTheSmallestErrorThatDidNotDivergeAndNormalizesByTheLargest) {
  const double inf = std::numeric_limits<double>::infinity();
  const M1Choice c = ChooseM1({Point(5.0), Point(3.0), Point(inf, true), Point(2.0), Point(4.0)});
  EXPECT_EQ(c.best_m1, 3);
  EXPECT_EQ(c.worst_e_max_pct, 5.0);
  ASSERT_EQ(c.e_max_normalized.size(), 5u);
  EXPECT_DOUBLE_EQ(c.e_max_normalized[0], 1.0);
  EXPECT_DOUBLE_EQ(c.e_max_normalized[1], 0.6);
  EXPECT_EQ(c.e_max_normalized[2], inf);
  EXPECT_DOUBLE_EQ(c.e_max_normalized[3], 0.4);
  EXPECT_DOUBLE_EQ(c.e_max_normalized[4], 0.8);
}

TEST(ChooseM1, TakesTheFirstOfATieAndNoneWhenEveryPointDiverged) {
  EXPECT_EQ(ChooseM1({Point(2.0), Point(2.0)}).best_m1, 0);
  const M1Choice none = ChooseM1({Point(1.0, true), Point(2.0, true)});
  EXPECT_EQ(none.best_m1, -1);
  EXPECT_EQ(none.worst_e_max_pct, 0.0);
  EXPECT_TRUE(std::isnan(none.e_max_normalized[0]));
}

TEST(BestStableGridPoint, IsTheSmallestErrorAmongStablePointsThatDidNotDiverge) {
  const std::vector<GridPointOutcome> p = {
      {true, false, 3.0}, {false, false, 1.0}, {true, true, 0.5}, {true, false, 2.0}, {true, false, 2.0}};
  EXPECT_EQ(BestStableGridPoint(p), 3);
  EXPECT_EQ(BestStableGridPoint({{false, false, 1.0}, {true, true, 1.0}}), -1);
  EXPECT_EQ(BestStableGridPoint({}), -1);
}

TEST(ErrorReductionPct, IsTheDropInPercentOfTheErrorBefore) {
  EXPECT_EQ(ErrorReductionPct(4.0, 1.0), 75.0);
  EXPECT_EQ(ErrorReductionPct(2.0, 3.0), -50.0);
  EXPECT_EQ(ErrorReductionPct(2.0, 2.0), 0.0);
}

}  // namespace
}  // namespace spm::design
