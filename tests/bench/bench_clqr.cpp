// One N = 400 constrained-LQR solve (Braker & Pao (28)): a stored afm_clqr study move
// (tests/design/data/) and a synthetic 12-state lightly damped G_1 at 25 kHz, by Ipopt
// sparse (states as variables), Ipopt dense (condensed (29)-(30), synthetic only) and the
// structured Riccati interior-point method. Targets (issue 17, target 1): riccati <= 3 ms on the
// study move (today 8.7 ms) and <= 6 ms on the synthetic problem (today 33.8 ms); counters
// target_ms and today_ms (the issue-17 convention), solver iterations (all paths, counter name
// kept), active slew constraints, and for riccati ms_per_iter and mflop_per_iter (counted from
// the operation sizes by the solver).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "spm/design/lq/clqr.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "clqr_stored_move.h"
#include "test_plants.h"

namespace {

using spm::sim::Complex;

spm::design::ClqrProblem BenchProblem() {
  auto g = spm::test::PiezoLikeG1(4e-5, 0);
  // The ZPK cascade in rad/s carries its gain (~1e28) in C; balance the realization by a
  // diagonal similarity (Parlett-Reinsch on [A B; C 0], radix 2) as an identified model would be.
  const auto n = g.A.rows();
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = g.A.col(i).cwiseAbs().sum() - std::abs(g.A(i, i)) + std::abs(g.C(0, i));
      const double r = g.A.row(i).cwiseAbs().sum() - std::abs(g.A(i, i)) + std::abs(g.B(i, 0));
      if (c == 0.0 || r == 0.0) continue;
      const double f = std::exp2(std::round(0.5 * std::log2(r / c)));
      if (f != 1.0) {
        done = false;
        g.A.row(i) /= f;
        g.B.row(i) /= f;
        g.A.col(i) *= f;
        g.C.col(i) *= f;
      }
    }
    if (done) break;
  }
  spm::design::ClqrProblem pb;
  pb.A = g.A;
  pb.B = g.B;
  pb.C = g.C;
  pb.Q = 100.0 * g.C.transpose() * g.C + 1e-4 * Eigen::MatrixXd::Identity(g.NumStates(), g.NumStates());
  pb.R = Eigen::MatrixXd::Constant(1, 1, 1.0);
  pb.x0 = Eigen::VectorXd::Zero(g.NumStates());
  pb.y_ref = 7.0;
  return pb;
}

// Issue 17, target 1 (ms): the targets and the figures measured before the work.
constexpr double kStudyMoveTargetMs = 3.0, kStudyMoveTodayMs = 8.7;
constexpr double kSyntheticTargetMs = 6.0, kSyntheticTodayMs = 33.8;

// Solves (pb, opt) in every iteration; counters: iterations, active slews, all solves Ok, the
// mean solver time per iteration and the solver's flop count per iteration.
void RunClqr(benchmark::State& state, const spm::design::ClqrProblem& pb, const spm::design::ClqrOptions& opt) {
  int iterations = 0, active = 0;
  double mflop = 0.0, ms_per_iter_sum = 0.0;
  int solves = 0;
  bool ok = true;
  for (auto _ : state) {
    const auto sol = spm::design::SolveClqr(pb, opt);
    iterations = sol.solver.iterations;
    active = sol.num_slew_active;
    mflop = sol.mflop_per_iteration;
    ms_per_iter_sum += sol.solve_time_ms / std::max(1, sol.solver.iterations);
    ++solves;
    ok = ok && sol.Ok();
    benchmark::DoNotOptimize(sol.u_bar.data());
  }
  state.counters["ipopt_iterations"] = iterations;
  state.counters["active_slews"] = active;
  state.counters["ok"] = ok ? 1 : 0;
  state.counters["ms_per_iter"] = ms_per_iter_sum / std::max(1, solves);
  if (opt.formulation == spm::design::ClqrFormulation::kRiccati) state.counters["mflop_per_iter"] = mflop;
}

// The issue-17 counters of a benchmark with a target.
void SetTarget(benchmark::State& state, double target_ms, double today_ms) {
  state.counters["target_ms"] = target_ms;
  state.counters["today_ms"] = today_ms;
}

void RunSynthetic(benchmark::State& state, spm::design::ClqrFormulation formulation) {
  spm::design::ClqrOptions opt;
  opt.horizon = 400;
  opt.slew_max_v_per_sample = 0.05;
  opt.formulation = formulation;
  RunClqr(state, BenchProblem(), opt);
}
void BM_ClqrSparseN400(benchmark::State& state) { RunSynthetic(state, spm::design::ClqrFormulation::kSparse); }
void BM_ClqrDenseN400(benchmark::State& state) { RunSynthetic(state, spm::design::ClqrFormulation::kDense); }
void BM_ClqrRiccatiN400(benchmark::State& state) {
  RunSynthetic(state, spm::design::ClqrFormulation::kRiccati);
  SetTarget(state, kSyntheticTargetMs, kSyntheticTodayMs);
}

// An afm_clqr study problem: move 1 of the real-zero scan at 118 Hz (identified model, the
// inverse-LQR weights, slew limit 0.00683 V/sample; tests/design/data/clqr_afm_move1_zero118hz.txt;
// 12 states, N = 400, 71 active slews).
void RunStudyMove(benchmark::State& state, spm::design::ClqrFormulation formulation) {
  auto [pb, opt] = spm::test::LoadStoredClqrMove("clqr_afm_move1_zero118hz.txt");
  opt.formulation = formulation;
  RunClqr(state, pb, opt);
}
void BM_ClqrRiccatiAfmStudyMove(benchmark::State& state) {
  RunStudyMove(state, spm::design::ClqrFormulation::kRiccati);
  SetTarget(state, kStudyMoveTargetMs, kStudyMoveTodayMs);
}
void BM_ClqrSparseAfmStudyMove(benchmark::State& state) { RunStudyMove(state, spm::design::ClqrFormulation::kSparse); }

// The smallest of the repetitions beside the median (the machine is shared).
double MinOf(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

BENCHMARK(BM_ClqrRiccatiAfmStudyMove)->Unit(benchmark::kMillisecond)->Repetitions(9)->ComputeStatistics("min", MinOf)->ReportAggregatesOnly(true);
BENCHMARK(BM_ClqrSparseAfmStudyMove)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_ClqrSparseN400)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_ClqrRiccatiN400)->Unit(benchmark::kMillisecond)->Repetitions(9)->ComputeStatistics("min", MinOf)->ReportAggregatesOnly(true);
BENCHMARK(BM_ClqrDenseN400)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace
