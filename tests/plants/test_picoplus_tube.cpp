// Tests of the AFM piezotube surrogate and its calibration (spm/plants/picoplus_tube.h): Pade
// poles against their closed forms, DC gain and poles of G(s) against the parameters, the
// all-pass property, the objective against hand-computed residuals, the NLopt loop, and the
// truth-plant loop (CVODE) against the exact ZOH loop when the actuator is linear.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "compare_matrices.h"
#include "rc_study_plant.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/plants/truth_loop.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/modal_response.h"
#include "spm/sim/pade.h"

namespace spm::plants {
using namespace spm::design;  // the plants are built from libdesign's controllers
namespace {

constexpr double kPi = std::numbers::pi;
// Closed forms and eigenvalues of small, well-conditioned matrices: a few hundred ulps.
constexpr double kTol = 1e-10;

RcPlantOptions StudyPlant() { return spm::test::AfmRcStudyPlant(); }

// The published facts of Aridogan, Shan & Leang (ASME JDSMC 2009), as [calibration.targets] of
// studies/afm_rc/rc.toml sets them.
RcPlantTargets PaperRcTargets() {
  RcPlantTargets t;
  t.crossover_m2_0_hz = 486.0;   // Sec. 4.4: "approximately 486 Hz" (m2 = 0)
  t.crossover_m2_7_hz = 2000.0;  // Sec. 4.4: "increased to approximately 2000 Hz" (m2 = 7), Fig. 8 inset
  t.crossover_peak_m2 = 9;       // Fig. 8 caption: "A maximum is reached when m2 = 9"
  t.pid_emax_1hz_pct = 1.48;     // Sec. 4.3 / Fig. 7(c): 1.48 % at 1 Hz
  t.pid_emax_25hz_pct = 10.7;    // Sec. 4.3 / Fig. 7(c): 10.70 % at 25 Hz
  t.table1_m2 = {0, 2, 4, 6, 8};                               // Table 1 rows
  t.table1_cutoff_hz = {250.0, 500.0, 1000.0, 2000.0, 4000.0};  // Table 1 columns (Hz)
  t.table1_stable = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1, 1, 1, 0, 0, 1, 1, 1, 1, 1};  // Table 1
  t.table1_krc = 0.4;       // Sec. 4.4: "Simulations were done with krc = 0.4"
  t.table1_scan_hz = 25.0;  // not printed: the study's assumption (the 25 Hz scan, N = 400)
  return t;
}

TEST(RcPlant, HasTheOrderDcGainAndPolesOfItsParameters) {
  const RcPlantOptions p = StudyPlant();
  EXPECT_EQ(p.Order(), 12);
  const sim::StateSpace g = RcPlantContinuous(p);
  EXPECT_EQ(g.NumStates(), 12);
  // DC gain by -C A^-1 B + D (a different path than the ZPK gain normalization).
  EXPECT_NEAR(sim::DcGain(g)(0, 0), p.dc_gain, kTol);
  // ZOH keeps the DC gain.
  EXPECT_NEAR(sim::DcGain(RcPlantDiscrete(p))(0, 0), p.dc_gain, 1e-9);
  // Poles: -zeta w +- j w sqrt(1 - zeta^2) for each pair, plus the 6 Pade poles.
  sim::ComplexVector expected = sim::PadePoles(p.delay_s, 6);
  for (size_t i = 0; i < p.pole_freq_hz.size(); ++i) {
    const double w = 2 * kPi * p.pole_freq_hz[i], z = p.pole_zeta[i];
    expected.emplace_back(-z * w, w * std::sqrt(1 - z * z));
    expected.emplace_back(-z * w, -w * std::sqrt(1 - z * z));
  }
  EXPECT_TRUE(test::CompareComplexSets(sim::Poles(g), expected, 1e-8));
}

TEST(RcPlant, PadeFactorIsAnAllPassWithTheDelayPhase) {
  RcPlantOptions p;
  p.pole_freq_hz.clear();
  p.pole_zeta.clear();
  p.zero_freq_hz.clear();
  p.zero_zeta.clear();
  p.delay_s = 5e-4;
  p.dc_gain = 0.7;
  const sim::StateSpace g = RcPlantContinuous(p);
  Eigen::VectorXd w(3);
  w << 100.0, 1000.0, 2000.0;  // rad/s: omega tau = 0.05, 0.5, 1
  const Eigen::VectorXcd h = sim::FrequencyResponseSiso(g, w);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::abs(h(i)), 0.7, 1e-9);
    // The [6/6] Pade phase error at omega tau <= 1 is below (omega tau)^13 / (12! 13!) ~ 1e-18.
    EXPECT_NEAR(std::arg(h(i)), -w(i) * p.delay_s, 1e-9);
  }
}

TEST(RcPlant, InvalidParametersAreRejected) {
  RcPlantOptions p = StudyPlant();
  p.pole_zeta[0] = 1.0;
  EXPECT_THROW(p.Validate(), InputError);
  p = StudyPlant();
  p.zero_zeta.push_back(0.1);
  EXPECT_THROW(p.Validate(), InputError);
  p = StudyPlant();
  p.dc_gain = -1.0;
  EXPECT_THROW(RcPlantZpk(p), InputError);
}

TEST(RcPlantTargets, HaveNoDefaultsSoAnUnsetPaperValueIsRejected) {
  EXPECT_THROW(RcPlantTargets{}.Validate(), InputError);
  EXPECT_NO_THROW(PaperRcTargets().Validate());
  // Each paper value left at its default (NaN, -1 or empty) on its own is rejected, naming its field.
  const RcPlantTargets unset;
  const std::vector<std::pair<std::string, std::function<void(RcPlantTargets&)>>> fields = {
      {"crossover_m2_0_hz", [&](RcPlantTargets& t) { t.crossover_m2_0_hz = unset.crossover_m2_0_hz; }},
      {"crossover_m2_7_hz", [&](RcPlantTargets& t) { t.crossover_m2_7_hz = unset.crossover_m2_7_hz; }},
      {"crossover_peak_m2", [&](RcPlantTargets& t) { t.crossover_peak_m2 = unset.crossover_peak_m2; }},
      {"pid_emax_1hz_pct", [&](RcPlantTargets& t) { t.pid_emax_1hz_pct = unset.pid_emax_1hz_pct; }},
      {"pid_emax_25hz_pct", [&](RcPlantTargets& t) { t.pid_emax_25hz_pct = unset.pid_emax_25hz_pct; }},
      {"table1_m2", [&](RcPlantTargets& t) { t.table1_m2 = unset.table1_m2; }},
      {"table1_cutoff_hz", [&](RcPlantTargets& t) { t.table1_cutoff_hz = unset.table1_cutoff_hz; }},
      {"table1_stable", [&](RcPlantTargets& t) { t.table1_stable = unset.table1_stable; }},
      {"table1_krc", [&](RcPlantTargets& t) { t.table1_krc = unset.table1_krc; }},
      {"table1_scan_hz", [&](RcPlantTargets& t) { t.table1_scan_hz = unset.table1_scan_hz; }},
  };
  for (const auto& [field, reset] : fields) {
    RcPlantTargets t = PaperRcTargets();
    reset(t);
    try {
      t.Validate();
      ADD_FAILURE() << field << " left unset was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.Where(), "RcPlantTargets::" + field);
    }
  }
}

TEST(RcPlantObjective, IsZeroAtTheTargetsAndTheWeightedSumOfResidualsOtherwise) {
  const RcPlantTargets t = PaperRcTargets();
  RcPlantCalibrationOptions o;
  RcPlantFacts f;
  f.pid_loop_stable = true;
  // Increasing up to m2 = 9, below the m2 = 9 value after it; 486 Hz at 0 and 2000 Hz at 7.
  f.crossover_hz = {486.0, 600.0, 800.0, 1000.0, 1200.0, 1500.0, 1800.0, 2000.0, 2200.0, 2500.0, 1000.0, 900.0, 800.0};
  f.pid_emax_1hz_pct = t.pid_emax_1hz_pct;
  f.pid_emax_25hz_pct = t.pid_emax_25hz_pct;
  for (int s : t.table1_stable) f.table1_margin.push_back(s ? 0.5 : -0.5);
  EXPECT_EQ(RcPlantObjective(f, t, o), 0.0);
  // Perturb: 25 Hz error 2x (log residual ln 2), one stable cell at margin 0 (hinge 0.02), m2 = 10
  // above m2 = 9 by 100 Hz (peak residual 100 / max crossover).
  f.pid_emax_25hz_pct *= 2.0;
  f.table1_margin[0] = 0.0;
  const double c9 = f.crossover_hz[9];
  f.crossover_hz[10] = c9 + 100.0;
  const double fmax = c9 + 100.0;
  const double expected = o.weight_pid_25hz * std::log(2.0) * std::log(2.0) + o.weight_table1 * 0.02 * 0.02 +
                          o.weight_peak * (100.0 / fmax) * (100.0 / fmax);
  EXPECT_NEAR(RcPlantObjective(f, t, o), expected, 1e-14);
  f.pid_loop_stable = false;
  EXPECT_EQ(RcPlantObjective(f, t, o), 1e6);
}

TEST(RcCalibrationTable, MarksAFactFittedExactlyWhenItsWeightIsPositiveAndLeavesAMissingCrossoverNan) {
  const RcPlantTargets t = PaperRcTargets();
  RcPlantCalibrationOptions o;
  o.weight_crossover = 1.0;
  o.weight_peak = 0.0;
  o.weight_pid_1hz = 0.0;
  o.weight_pid_25hz = 2.0;
  o.weight_table1 = 1.0;
  RcPlantFacts f;
  f.crossover_hz = {480.0, 700.0};  // m2 = 0 and 1 only: no m2 = 7 value
  f.crossover_peak_m2 = 1;
  f.pid_emax_1hz_pct = 0.5;
  f.pid_emax_25hz_pct = 10.0;
  f.table1_small_gain_matches = 20;
  f.table1_exact_matches = 24;
  const CalibrationTable table = RcCalibrationTable(f, t, o);
  ASSERT_EQ(table.size(), 7u);
  // id -> (fitted_field expected from the weights above, target, achieved).
  struct Expected {
    const char* id;
    const char* fitted_field;
    double target, achieved;
  };
  const double cells = static_cast<double>(t.table1_stable.size());
  const Expected expected[] = {
      {"crossover_m2_0_hz", "targets.crossover_m2_0_hz", 486.0, 480.0},
      {"crossover_m2_7_hz", "targets.crossover_m2_7_hz", 2000.0, std::nan("")},
      {"crossover_peak_m2", "", 9.0, 1.0},
      {"pid_emax_1hz_pct", "", t.pid_emax_1hz_pct, 0.5},
      {"pid_emax_25hz_pct", "targets.pid_emax_25hz_pct", t.pid_emax_25hz_pct, 10.0},
      {"table1_small_gain_matches", "targets.table1_stable", cells, 20.0},
      {"table1_exact_matches", "targets.table1_stable", cells, 24.0}};
  for (size_t i = 0; i < table.size(); ++i) {
    SCOPED_TRACE(expected[i].id);
    EXPECT_EQ(table[i].id, expected[i].id);
    EXPECT_EQ(table[i].fitted_field, expected[i].fitted_field);
    EXPECT_EQ(table[i].Fitted(), std::string(expected[i].fitted_field) != "");
    EXPECT_EQ(table[i].target, expected[i].target);
    if (std::isnan(expected[i].achieved)) {
      EXPECT_TRUE(std::isnan(table[i].achieved));
    } else {
      EXPECT_EQ(table[i].achieved, expected[i].achieved);
    }
    EXPECT_FALSE(table[i].fact.empty());
    EXPECT_FALSE(table[i].source.empty());
  }
}

// The facts the study's surrogate is fitted on (Fig. 8, Sec. 4.4): the crossovers within 10 % of
// the printed 486 Hz and 2000 Hz (the fit's tolerance: five free parameters, the other five
// assumed), the peak at m2 = 9, and Assumption 2. Table 1 is held out (a prediction, reported).
TEST(RcPlantFacts, TheStudyPlantMeetsTheFactsItIsFittedOn) {
  const RcPlantFacts f =
      EvaluateRcPlantFacts(StudyPlant(), PidOptions{}, PaperRcTargets(), RcPlantCalibrationOptions{});
  ASSERT_TRUE(f.pid_loop_stable);
  EXPECT_NEAR(f.crossover_hz[0], 486.0, 0.10 * 486.0);
  EXPECT_NEAR(f.crossover_hz[7], 2000.0, 0.10 * 2000.0);
  EXPECT_EQ(f.crossover_peak_m2, 9);
}

TEST(CalibrateRcPlant, NeverReturnsAWorseObjectiveThanItsStart) {
  RcPlantOptions start = StudyPlant();
  start.pole_freq_hz[0] = 650.0;  // moved off the calibrated value
  RcPlantCalibrationOptions o;
  o.max_evaluations = 6;
  o.grid_points = 1000;
  o.pid_periods = 3;
  const RcPlantCalibration c = CalibrateRcPlant(start, PidOptions{}, PaperRcTargets(), o);
  EXPECT_GT(c.solver.native_code, 0) << c.solver.native_name;
  EXPECT_LE(c.objective, c.objective_start);
  EXPECT_LE(c.evaluations, o.max_evaluations + 1);
  // The objective reported is the objective of the returned plant (recomputed independently).
  const RcPlantFacts f = EvaluateRcPlantFacts(c.plant, PidOptions{}, PaperRcTargets(), o, false);
  EXPECT_NEAR(RcPlantObjective(f, PaperRcTargets(), o), c.objective, 1e-12 * std::max(1.0, c.objective));
}

TEST(EvaluateRcPlantFacts, LeavesOutTheTable1CellsOfACalibrationNotFittedOnThemWithTheSameObjective) {
  RcPlantCalibrationOptions o;
  o.grid_points = 1000;
  o.pid_periods = 3;
  o.weight_table1 = 0.0;  // Table 1 held out, as in studies/afm_rc
  const RcPlantFacts loop = EvaluateRcPlantFacts(StudyPlant(), PidOptions{}, PaperRcTargets(), o, false);
  const RcPlantFacts full = EvaluateRcPlantFacts(StudyPlant(), PidOptions{}, PaperRcTargets(), o, true);
  EXPECT_TRUE(loop.table1_margin.empty());
  EXPECT_EQ(full.table1_margin.size(), PaperRcTargets().table1_stable.size());
  EXPECT_EQ(RcPlantObjective(loop, PaperRcTargets(), o), RcPlantObjective(full, PaperRcTargets(), o));
}

// The facts from the evaluator a calibration shares (PID triangles built once, only the last two
// periods kept, T on the grid in modal form, one RcStabilityCache for the Table 1 cells, jobs on
// worker threads) are the facts of the plain primitives (the path before issue 17's work) for 1
// and 2 threads: SimulatePidLoop + LastPeriodsErrors and ExactStability(T, cell) without a cache
// bit for bit, CrossoverVsM2 on T (the Hessenberg path on the grid) within kModalCrossoverTol.
TEST(EvaluateRcPlantFacts, EqualsThePlainPrimitivesForOneAndTwoThreads) {
  // The grid response enters a crossover only through the phase at the grid point before it
  // (the bisection evaluates T on the Hessenberg path): |T| ~ 1 there, the modal form's error a
  // few eps kappa(V) ~ 1e-13 (kappa 90).
  constexpr double kModalCrossoverTol = 1e-12;
  RcPlantCalibrationOptions o;
  o.grid_points = 1000;
  o.pid_periods = 3;
  RcPlantTargets t = PaperRcTargets();
  t.table1_m2 = {8};  // two cells of Table 1 (each ExactStability ~0.1 s)
  t.table1_cutoff_hz = {250.0, 4000.0};
  t.table1_stable = {1, 1};
  const sim::StateSpace gp = RcPlantDiscrete(StudyPlant());
  const PidOptions pid;
  const sim::StateSpace T = PidLoopStateSpace(gp, pid);
  const auto cross = CrossoverVsM2(T, t.crossover_m2_max, NyquistGrid(gp.ts_s, o.grid_points));
  const auto emax = [&](double f) {
    const Eigen::VectorXd r = PrefilteredTriangle(1.0, f, gp.ts_s, o.pid_periods, o.prefilter_cutoff_hz);
    return LastPeriodsErrors(SimulatePidLoop(gp, pid, r).y, r, SamplesPerPeriod(f, gp.ts_s), 2).e_max_pct;
  };
  std::vector<double> radius;
  for (int m2 : t.table1_m2) {
    for (double fc : t.table1_cutoff_hz) {
      RcOptions rc;
      rc.krc = t.table1_krc;
      rc.m2 = m2;
      rc.q_cutoff_hz = fc;
      radius.push_back(ExactStability(T, MakeRcParameters(rc, SamplesPerPeriod(t.table1_scan_hz, gp.ts_s), gp.ts_s))
                           .spectral_radius);
    }
  }
  for (int threads : {1, 2}) {
    const RcPlantFacts f = EvaluateRcPlantFacts(StudyPlant(), pid, t, o, true, threads);
    ASSERT_EQ(f.crossover_hz.size(), cross.size());
    for (size_t m = 0; m < cross.size(); ++m) {
      EXPECT_NEAR(f.crossover_hz[m], cross[m].freq_hz.value(), kModalCrossoverTol * cross[m].freq_hz.value()) << m;
    }
    EXPECT_EQ(f.pid_emax_1hz_pct, emax(1.0));
    EXPECT_EQ(f.pid_emax_25hz_pct, emax(25.0));
    EXPECT_EQ(f.table1_spectral_radius, radius);
  }
}

// The modal response the facts use for T on the grid (sim::ModalFrequencyResponse) against the
// Hessenberg path (FrequencyResponseSiso) on the study's PID loop: within 1e-10 relative (the
// brief's bound for a faster exact realization), within its own estimate, and the estimate under
// the 1e-10 at which the facts accept it (else they fall back to the Hessenberg path).
TEST(ModalFrequencyResponse, OfTheStudyPidLoopMatchesTheHessenbergPath) {
  const sim::StateSpace gp = RcPlantDiscrete(StudyPlant());
  const sim::StateSpace T = PidLoopStateSpace(gp, PidOptions{});
  const Eigen::VectorXd omega = NyquistGrid(gp.ts_s, 4000);
  const sim::ModalSisoResult m = sim::MakeModalSiso(T);
  ASSERT_TRUE(m.Ok()) << m.message;
  const sim::ModalResponse r = sim::ModalFrequencyResponse(m.model, omega);
  const Eigen::VectorXcd h = sim::FrequencyResponseSiso(T, omega);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < omega.size(); ++i) worst = std::max(worst, std::abs(r.response(i) - h(i)) / std::abs(h(i)));
  // Recorded: kappa_1(V) 90 (after balancing), estimate 4.1e-11, actual 3.4e-12 (at the top of
  // the band, where |T| is small and the terms cancel).
  EXPECT_LT(worst, 1e-10);
  EXPECT_LE(worst, r.max_rel_error);
  EXPECT_LT(r.max_rel_error, 1e-10);
}

TEST(CalibrateRcPlant, MovesOnlyTheFreeParametersAndKeepsTheOthersToTheBit) {
  RcPlantOptions start = StudyPlant();
  start.dc_gain *= 1.2;  // off the calibrated value
  RcPlantCalibrationOptions o;
  o.max_evaluations = 8;
  o.grid_points = 1000;
  o.pid_periods = 3;
  o.free = {"dc_gain", "pole_zeta.0"};
  const RcPlantCalibration c = CalibrateRcPlant(start, PidOptions{}, PaperRcTargets(), o);
  EXPECT_LE(c.objective, c.objective_start);
  EXPECT_EQ(c.plant.delay_s, start.delay_s);
  EXPECT_EQ(c.plant.pole_freq_hz, start.pole_freq_hz);
  EXPECT_EQ(c.plant.pole_zeta[1], start.pole_zeta[1]);
  EXPECT_EQ(c.plant.pole_zeta[2], start.pole_zeta[2]);
  EXPECT_EQ(c.plant.zero_freq_hz, start.zero_freq_hz);
  EXPECT_EQ(c.plant.zero_zeta, start.zero_zeta);
}

TEST(CalibrateRcPlant, RejectsAnUnknownFreeParameterAndMoreFreeParametersThanFittedFacts) {
  RcPlantCalibrationOptions o;
  o.max_evaluations = 1;
  o.free = {"pole_freq_hz.7"};  // the study plant has three pole pairs
  EXPECT_THROW(CalibrateRcPlant(StudyPlant(), PidOptions{}, PaperRcTargets(), o), InputError);
  // Fitted on the crossovers, the peak and the PID errors only (5 facts): all 10 parameters free
  // is underdetermined, 5 is the most.
  o.weight_table1 = 0.0;
  o.free = {};
  EXPECT_EQ(FittedFactCount(o, PaperRcTargets()), 5);
  EXPECT_THROW(CalibrateRcPlant(StudyPlant(), PidOptions{}, PaperRcTargets(), o), InputError);
  EXPECT_EQ(RcPlantParameterNames(StudyPlant()).size(), 10u);
  // The values line up with the names: "zero_zeta.0" is the last, "pole_freq_hz.0" the third.
  const std::vector<double> v = RcPlantParameterValues(StudyPlant());
  ASSERT_EQ(v.size(), 10u);
  EXPECT_EQ(v[2], StudyPlant().pole_freq_hz[0]);
  EXPECT_EQ(v[9], StudyPlant().zero_zeta[0]);
}

// The loop of the truth-loop tests: the study's G(s), the PID of eq. (14), RC with leads
// (m1 = 6), a +-25 um triangle (0.26 V at 96 um/V) at 25 Hz (N = 400) over 3 periods; CVODE at
// rel 1e-10, abs 1e-13.
struct TruthLoopCase {
  RcPlantOptions plant = StudyPlant();
  PidOptions pid;
  RcOptions rc = [] {
    RcOptions o;
    o.m1 = 6;
    return o;
  }();
  int n = 400;
  Eigen::VectorXd r = PrefilteredTriangle(0.26, 25.0, 1e-4, 3, 250.0);
  sim::ContinuousSimulatorOptions cv = [] {
    sim::ContinuousSimulatorOptions o;
    o.rel_tol = 1e-10;
    o.abs_tol = 1e-13;
    return o;
  }();
  TruthLoopResult Run(const sim::Actuator& act, sim::ContinuousIntegrator integrator) const {
    TruthLoopResult t = SimulateTruthLoop(RcPlantContinuous(plant), &act, cv, integrator, pid, &rc, n, r);
    EXPECT_EQ(t.status, sim::SimulationStatus::kSuccess);
    EXPECT_EQ(t.trajectory.y.size(), r.size());
    return t;
  }
};

TEST(SimulateTruthLoop, WithALinearActuatorEqualsTheExactZohLoop) {
  const TruthLoopCase loop;
  sim::PrandtlIshlinskiiOptions identity;  // a single play of threshold 0 and weight 1: v = u
  identity.thresholds_v = {0.0};
  identity.weights = {1.0};
  const sim::PrandtlIshlinskiiHysteresis act(identity);
  const TruthLoopResult t = loop.Run(act, sim::ContinuousIntegrator::kCvode);
  const LoopTrajectory d = SimulateRcLoop(RcPlantDiscrete(loop.plant), loop.pid, loop.rc, loop.n, loop.r);
  // ZOH is exact for a held input: the only difference is CVODE's tolerance (1e-10 relative on
  // states of size ~0.3 V, accumulated over 1200 samples of a stable loop).
  EXPECT_LT((t.trajectory.y - d.y).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((t.trajectory.c - d.c).cwiseAbs().maxCoeff(), 1e-7);
  // The exact sampled-data integrator is that loop up to round-off (RcPlantDiscrete's own ZOH of
  // the same G(s), the loop run by design::RcLoop instead of the simulator's sample loop).
  const TruthLoopResult e = loop.Run(act, sim::ContinuousIntegrator::kExactZoh);
  EXPECT_EQ(e.cvode_steps, 0);
  EXPECT_LT((e.trajectory.y - d.y).cwiseAbs().maxCoeff(), 1e-11);
  EXPECT_LT((e.trajectory.c - d.c).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(SimulateTruthLoop, ExactZohAgreesWithCvodeBehindTheStudysHysteresisAndCreep) {
  // The actuator of studies/afm_rc/rc.toml [truth.hysteresis], [truth.creep] (plays of 0.15-0.5 V,
  // 1 % creep per decade over 13 modes): two independent integrations of one model.
  const TruthLoopCase loop;
  const sim::ActuatorChain act = spm::test::AfmRcStudyTruthActuator();
  const TruthLoopResult c = loop.Run(act, sim::ContinuousIntegrator::kCvode);
  const TruthLoopResult e = loop.Run(act, sim::ContinuousIntegrator::kExactZoh);
  // CVODE's global error at 1e-10 relative over 1200 restarts, as in the linear case above.
  EXPECT_LT((e.trajectory.y - c.trajectory.y).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((e.trajectory.u - c.trajectory.u).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_GT((e.trajectory.y - c.trajectory.y).cwiseAbs().maxCoeff(), 0.0);  // two computations
}

}  // namespace
}  // namespace spm::plants
