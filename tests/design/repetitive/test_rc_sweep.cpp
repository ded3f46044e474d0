// Tests of the RC parameter sweep kernel (spm/design/repetitive/rc_sweep.h).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 1e-4;


// The grid context of the sweep tests: stability counted without the radius, 2 error periods,
// divergence at 1e3 times the reference, converged within 10 %.
RcGridContext CountOnlyContext(const sim::StateSpace& plant, const PidOptions& pid, int grid_points) {
  RcStabilityOptions count_only;
  count_only.compute_radius = false;
  return MakeRcGridContext(plant, pid, grid_points, count_only, 2, 1e3, 0.1);
}

std::vector<RcOptions> SomePoints() {
  std::vector<RcOptions> pts;
  for (double krc : {0.2, 0.4, 1.1}) {
    for (int m1 : {0, 6}) {
      for (double fc : {250.0, 1000.0, 4000.0}) {
        RcOptions o;
        o.krc = krc;
        o.m1 = m1;
        o.m2 = m1 == 0 ? 0 : 7;
        o.q_cutoff_hz = fc;
        pts.push_back(o);
      }
    }
  }
  return pts;
}

TEST(SweepRcLoops, EachPointEqualsTheDirectSimulationAndItsErrors) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const int N = 400;
  const Eigen::VectorXd r =
      ZeroPhaseFilter(ButterworthLowpass2(250.0, kTs), TriangleReference(25.0, 25.0, kTs, 10 * N), true);
  const auto pts = SomePoints();
  const auto res = SweepRcLoops(plant, pid, r, N, pts);
  ASSERT_EQ(res.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const LoopTrajectory t = SimulateRcLoop(plant, pid, pts[i], N, r);
    const bool blew_up = !(t.y.cwiseAbs().maxCoeff() <= 1e3 * r.cwiseAbs().maxCoeff());
    EXPECT_EQ(res[i].diverged, blew_up) << i;
    if (blew_up) continue;
    const TrackingErrors e = LastPeriodsErrors(t.y, r, N);
    // Same recursion, same order: equal up to the summation order of the statistics.
    EXPECT_NEAR(res[i].e_max_pct, e.e_max_pct, 1e-12 * e.e_max_pct) << i;
    EXPECT_NEAR(res[i].e_rms_pct, e.e_rms_pct, 1e-10 * e.e_rms_pct) << i;
    const Eigen::MatrixXd c = ErrorPerCycle(t.y, r, N);
    for (int k = 0; k < c.rows(); ++k) EXPECT_DOUBLE_EQ(res[i].cycle_max_abs_error(k), c(k, 2));
  }
}

TEST(SweepRcLoops, ResultsDoNotDependOnTheThreadCount) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const int N = 200;
  const Eigen::VectorXd r = TriangleReference(25.0, 50.0, kTs, 6 * N);
  const auto pts = SomePoints();
  RcSweepOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  long calls = 0;
  const auto a = SweepRcLoops(plant, pid, r, N, pts, o1);
  const auto b = SweepRcLoops(plant, pid, r, N, pts, o2, [&](long done, long total) {
    ++calls;
    EXPECT_LE(done, total);
  });
  EXPECT_GT(calls, 0);
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(a[i].diverged, b[i].diverged);
    if (!a[i].diverged) {
      EXPECT_EQ(a[i].e_max_pct, b[i].e_max_pct);
      EXPECT_EQ(a[i].e_rms_pct, b[i].e_rms_pct);
    }
  }
}

TEST(SweepRcLoops, DivergenceAgreesWithTheExactStabilityVerdict) {
  // An unstable point (the exact analysis says so) diverges within 20 periods; a point with a
  // spectral radius well below 1 converges.
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const int N = 100;
  const sim::StateSpace T = PidLoopStateSpace(plant, pid);
  RcOptions bad;
  bad.krc = 2.5;
  bad.q_cutoff_hz = 4000.0;
  RcOptions good;
  good.krc = 0.4;
  good.q_cutoff_hz = 250.0;
  const RcStability sb = ExactStability(T, MakeRcParameters(bad, N, kTs));
  const RcStability sg = ExactStability(T, MakeRcParameters(good, N, kTs));
  ASSERT_FALSE(sb.stable);
  ASSERT_TRUE(sg.stable);
  const Eigen::VectorXd r = TriangleReference(1.0, 1.0 / (N * kTs), kTs, 200 * N);
  RcSweepOptions o;
  o.error_periods = 2;
  const auto res = SweepRcLoops(plant, pid, r, N, {bad, good}, o);
  // Growth over 200 periods is about rho^(200 N) >= e^20 for rho > 1.001: far beyond the 1e3 limit.
  ASSERT_GT(sb.spectral_radius, 1.001);
  EXPECT_TRUE(res[0].diverged);
  EXPECT_FALSE(res[1].diverged);
}

TEST(SweepRcLoops, InvalidPointsAreReportedWithTheirIndex) {
  const sim::StateSpace plant = test::RcStandInPlant();
  auto pts = SomePoints();
  pts[3].m1 = 500;
  const Eigen::VectorXd r = TriangleReference(1.0, 25.0, kTs, 4000);
  try {
    SweepRcLoops(plant, PidOptions{}, r, 400, pts);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(e.Where().find("points[3]"), std::string::npos) << e.what();
  }
}

TEST(CyclesToConverge, CountsTheCyclesBeforeTheErrorStaysNearItsLastValue) {
  Eigen::VectorXd c(6);
  c << 5.0, 3.0, 1.2, 0.95, 1.05, 1.0;  // within 10 % of 1.0 from index 3 on (1.2 is not)
  EXPECT_EQ(CyclesToConverge(c, 0.1), 3);
  EXPECT_EQ(CyclesToConverge(c, 0.25), 2);  // 1.2 <= 1.25
  EXPECT_EQ(CyclesToConverge(Eigen::VectorXd::Ones(4), 0.1), 0);
  EXPECT_EQ(CyclesToConverge(Eigen::VectorXd(), 0.1), -1);
  EXPECT_THROW(CyclesToConverge(c, 0.0), InputError);
}

TEST(EvaluateRcGridPoint, AgreesWithTheSeparateAnalysisAndSimulationCalls) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const RcGridContext ctx = CountOnlyContext(plant, pid, 2000);
  const int n = SamplesPerPeriod(25.0, kTs);
  const Eigen::VectorXd r = PrefilteredTriangle(1.0, 25.0, kTs, 6, 250.0);
  for (double fc : {250.0, 2000.0}) {
    RcOptions rc;
    rc.m1 = 3;
    rc.q_cutoff_hz = fc;
    const RcGridPointResult g = EvaluateRcGridPoint(ctx, rc, n, r);
    const RcParameters par = MakeRcParameters(rc, n, kTs);
    const sim::StateSpace T = PidLoopStateSpace(plant, pid);
    // The margin from the stored response equals SmallGainMarginOver's (same formula, same grid).
    EXPECT_NEAR(g.small_gain_margin, SmallGainMarginOver(T, par, ctx.omega).min_margin, 1e-12);
    // The count-only stability agrees with the full analysis (which also brackets the radius).
    const RcStability full = ExactStability(T, par);
    EXPECT_EQ(g.stability.stable, full.stable);
    EXPECT_EQ(g.stability.unstable_poles, full.unstable_poles);
    EXPECT_TRUE(std::isnan(g.stability.spectral_radius));
    RcLoop loop(plant, pid, rc, n);
    const RcSweepResult s = RunSweepPoint(loop, r, n, 2, 1e3);
    EXPECT_EQ(g.simulation.e_max_pct, s.e_max_pct);
    EXPECT_EQ(g.cycles_to_converge, s.diverged ? -1 : CyclesToConverge(s.cycle_max_abs_error, 0.1));
  }
}

TEST(EvaluateRcGridPoint, SmallGainMarginEqualsThePlainLoopBitForBit) {
  // EvaluateRcGridPoint finds the minimum of 1 - |Q| |1 - k_rc z^m2 T| from the squared moduli
  // and evaluates only the candidates with std::abs; SmallGainMarginOver takes the plain minimum
  // of that expression with std::abs at every frequency: the same number, exactly.
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const RcGridContext ctx = CountOnlyContext(plant, pid, 2000);
  const sim::StateSpace T = PidLoopStateSpace(plant, pid);
  const int n = SamplesPerPeriod(50.0, kTs);
  const Eigen::VectorXd r = PrefilteredTriangle(1.0, 50.0, kTs, 2, 250.0);
  for (const RcOptions& rc : SomePoints()) {
    const RcGridPointResult g = EvaluateRcGridPoint(ctx, rc, n, r);
    EXPECT_EQ(g.small_gain_margin, SmallGainMarginOver(T, MakeRcParameters(rc, n, kTs), ctx.omega).min_margin)
        << "krc " << rc.krc << " m1 " << rc.m1 << " cutoff " << rc.q_cutoff_hz;
  }
}

TEST(EvaluateRcGridPointPair, EachResultEqualsTheSinglePointEvaluationBitForBit) {
  // The pair steps two loops in the lanes of one register (RcLoopPair): each lane does the
  // single loop's arithmetic, so every field equals EvaluateRcGridPoint's exactly, also when one
  // of the two diverges first and the other goes on alone (krc = 1.9, 2.5 diverge at different
  // samples on this loop; 0.2 does not).
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const RcGridContext ctx = CountOnlyContext(plant, pid, 500);
  const int n = SamplesPerPeriod(50.0, kTs);
  const Eigen::VectorXd r = PrefilteredTriangle(1.0, 50.0, kTs, 8, 250.0);
  std::vector<RcOptions> pts = SomePoints();
  for (double krc : {1.9, 2.5}) {
    RcOptions o;
    o.krc = krc;
    o.m1 = 0;
    o.q_cutoff_hz = 4000.0;
    pts.push_back(o);
  }
  int diverged = 0, converged = 0;
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    for (size_t j : {i + 1, pts.size() - 1 - i}) {
      if (j == i) continue;
      const auto pair = EvaluateRcGridPointPair(ctx, pts[i], pts[j], n, r);
      const RcGridPointResult singles[2] = {EvaluateRcGridPoint(ctx, pts[i], n, r), EvaluateRcGridPoint(ctx, pts[j], n, r)};
      for (int l = 0; l < 2; ++l) {
        const RcGridPointResult& a = pair[l];
        const RcGridPointResult& b = singles[l];
        EXPECT_EQ(a.stability.stable, b.stability.stable);
        EXPECT_EQ(a.small_gain_margin, b.small_gain_margin);
        EXPECT_EQ(a.simulation.diverged, b.simulation.diverged);
        EXPECT_EQ(a.simulation.e_max_pct, b.simulation.e_max_pct);
        EXPECT_EQ(a.simulation.e_rms_pct, b.simulation.e_rms_pct);
        EXPECT_EQ(a.simulation.max_abs_error, b.simulation.max_abs_error);
        ASSERT_EQ(a.simulation.cycle_max_abs_error.size(), b.simulation.cycle_max_abs_error.size());
        for (Eigen::Index c = 0; c < a.simulation.cycle_max_abs_error.size(); ++c) {
          EXPECT_EQ(a.simulation.cycle_max_abs_error(c), b.simulation.cycle_max_abs_error(c));
        }
        EXPECT_EQ(a.cycles_to_converge, b.cycles_to_converge);
        diverged += b.simulation.diverged;
        converged += !b.simulation.diverged;
      }
    }
  }
  EXPECT_GT(diverged, 2);    // pairs with one or two diverging lanes ran
  EXPECT_GT(converged, 20);
}

TEST(RcLoopPair, LoopsWithDifferentPlantsAreAnInputError) {
  const PidOptions pid;
  RcLoop a(test::RcStandInPlant(1000.0), pid);
  RcLoop b(test::RcStandInPlant(1200.0), pid);
  EXPECT_THROW(RcLoopPair(a, b), InputError);
}

TEST(EvaluateRcGridPoint, ContextCachesGiveBitIdenticalResults) {
  // The context's tables (T on the counting circle per M0, |Q| per cutoff, the lead per m2) hold
  // the very values each point would compute, so every field matches the uncached evaluation
  // exactly (a stronger check than the 1e-12 the sweep requires; shards and thread counts are
  // compared bit for bit).
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const RcGridContext cached = CountOnlyContext(plant, pid, 500);
  RcGridContext plain = cached;
  plain.stability_cache = RcStabilityCache();
  plain.margin_tables = nullptr;
  const int n = SamplesPerPeriod(50.0, kTs);
  const Eigen::VectorXd r = PrefilteredTriangle(1.0, 50.0, kTs, 4, 250.0);
  for (int pass = 0; pass < 2; ++pass) {  // builds the tables, then reuses them
    for (const RcOptions& rc : SomePoints()) {
      const RcGridPointResult a = EvaluateRcGridPoint(cached, rc, n, r);
      const RcGridPointResult b = EvaluateRcGridPoint(plain, rc, n, r);
      EXPECT_EQ(a.stability.stable, b.stability.stable);
      EXPECT_EQ(a.stability.decided, b.stability.decided);
      EXPECT_EQ(a.stability.unstable_poles, b.stability.unstable_poles);
      EXPECT_EQ(a.stability.evaluations, b.stability.evaluations);
      EXPECT_EQ(a.small_gain_margin, b.small_gain_margin);
      EXPECT_EQ(a.simulation.diverged, b.simulation.diverged);
      EXPECT_EQ(a.simulation.e_max_pct, b.simulation.e_max_pct);
      EXPECT_EQ(a.simulation.e_rms_pct, b.simulation.e_rms_pct);
      EXPECT_EQ(a.cycles_to_converge, b.cycles_to_converge);
    }
  }
  EXPECT_GT(cached.stability_cache.TableSamples(), 0);
}

}  // namespace
}  // namespace spm::design
