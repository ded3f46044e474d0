// Benchmark of the RC sweep kernel (spm/design/repetitive/rc_sweep.h): points per second for 1 and 2
// threads. Issue target: 10 000 points x 20 periods at 25 Hz with 10 kHz sampling (8000
// samples per point, 8e7 sample steps) in < 60 s on 2 cores, i.e. >= 167 points/s.
// Plant: a 12th-order stand-in (the size of the paper's surrogate): a 1 kHz resonance and five
// weak higher modes in parallel, ZOH at 10 kHz.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <thread>
#include <vector>

#include "rc_study_plant.h"
#include "spm/design/repetitive/pid.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/discretize.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/loop_margins.h"
#include "spm/pipeline/loop_margins_json.h"

namespace {

using namespace spm;
constexpr double kPi = std::numbers::pi;
constexpr double kTs = 1e-4;

sim::StateSpace Section(double f_hz, double zeta) {
  const double w = 2 * kPi * f_hz;
  sim::StateSpace c;
  c.A.resize(2, 2);
  c.A << 0.0, w, -w, -2.0 * zeta * w;
  c.B.resize(2, 1);
  c.B << 0.0, w;
  c.C.resize(1, 2);
  c.C << 1.0, 0.0;
  c.D = Eigen::MatrixXd::Zero(1, 1);
  return c;
}

sim::StateSpace TwelfthOrderPlant() {
  // Main 1 kHz mode plus five weak higher modes in parallel (a piezo-tube-like modal sum); the
  // PID loop of eq. (14) is stable with it.
  sim::StateSpace g = Section(1000.0, 0.1);
  const double f[] = {2100.0, 2900.0, 3700.0, 4400.0, 6000.0};
  for (double fi : f) {
    sim::StateSpace m = Section(fi, 0.05);
    m.C *= 0.01;
    g = sim::Parallel(g, m);
  }
  return sim::C2dZoh(g, kTs);
}

void BM_RcSweep(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const int num_points = 40;
  const sim::StateSpace plant = TwelfthOrderPlant();
  const design::PidOptions pid;
  const int N = design::SamplesPerPeriod(25.0, kTs);
  const Eigen::VectorXd r = design::ZeroPhaseFilter(design::ButterworthLowpass2(250.0, kTs),
                                                    design::TriangleReference(25.0, 25.0, kTs, 20 * N), true);
  std::vector<design::RcOptions> pts(num_points);
  for (int i = 0; i < num_points; ++i) {
    pts[i].krc = 0.1 + 0.02 * i;
    pts[i].m1 = i % 10;
    pts[i].m2 = 0;
    pts[i].q_cutoff_hz = 250.0;
  }
  design::RcSweepOptions o;
  o.threads = threads;
  long diverged = 0;
  for (auto _ : state) {
    const auto res = design::SweepRcLoops(plant, pid, r, N, pts, o);
    for (const auto& x : res) diverged += x.diverged;
    benchmark::DoNotOptimize(res.data());
  }
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(num_points) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["sample_steps_per_s"] = benchmark::Counter(
      static_cast<double>(num_points) * 20.0 * N * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["plant_states"] = plant.NumStates();
  state.counters["diverged_points"] = static_cast<double>(diverged) / state.iterations();
}
BENCHMARK(BM_RcSweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();


// The grid sweep of spm-rc ([sweep] of studies/afm_rc/rc.toml) at the size: 10 000 points
// at 25 Hz, 20 periods each, on the calibrated 12th-order surrogate; each point is
// EvaluateRcGridPoint (exact-stability count on |z| = 1, small-gain margin of (5) on 2000
// frequencies, the RC loop simulation of 8000 samples). Target: < 60 s with 2 threads.
constexpr long kGridPoints = 10000;  // 10 m1 x 10 m2 x 10 krc x 10 cutoffs

// Grid point i of the 10 000-point grid (m1 fastest, then m2, krc, cutoff).
design::RcOptions GridPoint(long i) {
  design::RcOptions rc;
  rc.m1 = static_cast<int>(i % 10);
  rc.m2 = static_cast<int>((i / 10) % 10);
  rc.krc = 0.1 + 0.1 * static_cast<double>((i / 100) % 10);
  rc.q_cutoff_hz = 250.0 + 250.0 * static_cast<double>(i / 1000);
  return rc;
}

// Evaluates grid points 0, stride, 2 stride, ... (< kGridPoints) on `threads` threads, two at a
// time (EvaluateRcGridPointPair, as spm-rc's sweep); counts points_per_s and stable_points.
void RunGrid(benchmark::State& state, int threads, long stride) {
  const plants::RcPlantOptions p = spm::test::AfmRcStudyPlant();  // studies/afm_rc/rc.toml
  design::RcStabilityOptions count_only;
  count_only.compute_radius = false;
  const design::RcGridContext ctx =
      design::MakeRcGridContext(plants::RcPlantDiscrete(p), design::PidOptions{}, 2000, count_only, 2, 1e3, 0.1);
  const int N = design::SamplesPerPeriod(25.0, kTs);
  const Eigen::VectorXd r = design::PrefilteredTriangle(25.0 / 96.0, 25.0, kTs, 20, 250.0);
  const long points = (kGridPoints + stride - 1) / stride;
  long stable = 0;
  for (auto _ : state) {
    std::atomic<long> next{0}, n_stable{0};
    auto work = [&] {
      for (long j = next.fetch_add(2); j < points; j = next.fetch_add(2)) {
        if (j + 1 < points) {
          const auto g = design::EvaluateRcGridPointPair(ctx, GridPoint(j * stride), GridPoint((j + 1) * stride), N, r);
          n_stable += static_cast<long>(g[0].stability.stable) + static_cast<long>(g[1].stability.stable);
        } else if (design::EvaluateRcGridPoint(ctx, GridPoint(j * stride), N, r).stability.stable) {
          ++n_stable;
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    stable = n_stable;
  }
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["stable_points"] = static_cast<double>(stable);
}

// Issue 17 target 3: the 10 000-point sweep <= 3 s on two threads; today (the issue): 10.6 s on
// one thread, 5.8 s on two.
constexpr double kGridSweepTargetMs = 3000.0;
constexpr double kGridSweepTodayMs[] = {0.0, 10600.0, 5800.0};  // by thread count

void BM_RcGridSweep10k(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  RunGrid(state, threads, 1);
  state.counters["today_ms"] = kGridSweepTodayMs[threads];
  if (threads == 2) state.counters["target_ms"] = kGridSweepTargetMs;
}
BENCHMARK(BM_RcGridSweep10k)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// Every 25th point of the same grid (400 points, all cutoffs, krc and leads), one thread: a
// quick per-point cost for profiling and before/after comparisons (CPU time per point =
// CPU time / 400).
void BM_RcGridSample400(benchmark::State& state) { RunGrid(state, 1, 25); }
BENCHMARK(BM_RcGridSample400)->Iterations(1)->Unit(benchmark::kSecond);

// The study's calibration targets (studies/afm_rc/rc.toml [calibration.targets]): the values do
// not change what is computed, only where a residual would be.
plants::RcPlantTargets StudyTargets() {
  plants::RcPlantTargets t;
  t.crossover_m2_0_hz = 486.0;
  t.crossover_m2_7_hz = 2000.0;
  t.crossover_peak_m2 = 9;
  t.crossover_m2_max = 12;
  t.pid_emax_1hz_pct = 1.48;
  t.pid_emax_25hz_pct = 10.7;
  t.table1_m2 = {0, 2, 4, 6, 8};
  t.table1_cutoff_hz = {250.0, 500.0, 1000.0, 2000.0, 4000.0};
  t.table1_stable.assign(25, 1);
  t.table1_krc = 0.4;
  t.table1_scan_hz = 25.0;
  return t;
}

// One evaluation of the afm_rc calibration's objective (EvaluateRcPlantFacts without the exact
// stability, as CalibrateRcPlant calls it 1500 times; grid 4000 as rc.toml). Today (lead's
// profile before issue 17's work): the calibration ~220 s for 1500 evaluations, 147 ms each;
// the 20 s study phase of issue 17 would need ~100 times less (about 1.5 ms). That figure is
// derived, not one of the targets, so the benchmark carries no target counters (the
// summary lists the targets only). Arg: threads (the frequency facts beside the PID
// triangles); wall time. Each call also builds the PID triangle references, which a calibration
// builds once for all its evaluations.
void BM_RcCalibrationEvaluation(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const plants::RcPlantOptions p = spm::test::AfmRcStudyPlant();
  const plants::RcPlantTargets t = StudyTargets();
  plants::RcPlantCalibrationOptions o;
  o.grid_points = 4000;
  o.weight_table1 = 0.0;
  double j = 0.0;
  for (auto _ : state) {
    j += plants::RcPlantObjective(plants::EvaluateRcPlantFacts(p, design::PidOptions{}, t, o, false, threads), t, o);
  }
  benchmark::DoNotOptimize(j);
}
BENCHMARK(BM_RcCalibrationEvaluation)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The margins of the PID + RC open loop at N = 400 on the 4000-point [margins] grid, as spm-rc
// computes them (pipeline::LoopMarginsRow with the closed-form design::RcControllerResponse);
// Arg(1): the 403-state realization design::RcControllerStateSpace instead (what spm-rc did
// before issue 17: ~10 s of the afm_rc rc stage, the lead's profile).
void BM_RcMarginsPidRc(benchmark::State& state) {
  const bool realization = state.range(0) == 1;
  const sim::StateSpace gp = plants::RcPlantDiscrete(spm::test::AfmRcStudyPlant());
  const design::PidOptions pid;
  design::RcOptions rc;
  rc.m1 = 6;
  const int N = design::SamplesPerPeriod(25.0, kTs);
  const Eigen::VectorXd grid_hz = sim::LogSpace(1.0, 0.5 / kTs, 4000);
  const sim::LoopResponse closed = [&](const Eigen::VectorXd& f_hz) {
    return design::RcControllerResponse(pid, rc, N, 2.0 * kPi * f_hz);
  };
  for (auto _ : state) {
    const auto row = realization ? pipeline::LoopMarginsRow("pid_rc", design::RcControllerStateSpace(pid, rc, N), gp,
                                                            grid_hz, nullptr, 6.0)
                                 : pipeline::LoopMarginsRow("pid_rc", closed, gp, grid_hz, nullptr, 6.0);
    benchmark::DoNotOptimize(row.size());
  }
  state.counters["grid_points"] = static_cast<double>(grid_hz.size());  // no issue target of its own
}
BENCHMARK(BM_RcMarginsPidRc)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
