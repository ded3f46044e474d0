// Speed targets of the preview stage (Zou & Devasia STM x axis, rho = 1/400, 250 Hz raster):
//  - one preview sweep of 60 T_p values for one axis: < 1 s (with and without the one-time
//    bounded solutions of eq. (19));
//  - the root locus with 2000 rho values: < 1 s; issue 17 (target 3): <= 50 ms, today 211 ms.
#include <benchmark/benchmark.h>

#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/sim/conversions.h"

namespace {

using namespace spm;

sim::StateSpace StmX() {
  sim::Zpk z;  // eq. (26)
  z.gain = 29.28;
  z.zeros = {{9.274, 41.659}, {9.274, -41.659}, {-2.484, 30.434}, {-2.484, -30.434}};
  z.poles = {{-0.188, 31.326}, {-0.188, -31.326}, {-0.857, 24.570}, {-0.857, -24.570}, {-7.263, 0}, {-3.198, 0}};
  return sim::ZpkToStateSpace(z);
}

void BM_PreviewSweep60Values(benchmark::State& state) {
  const sim::StateSpace g = StmX();
  const design::OptimalInverse inv =
      design::DesignOptimalInverse(g, design::ZouDevasiaWeights(design::WeightOptions{}), 1.0 / 400.0);
  const design::StableUnstableSplit split = design::SplitStableUnstable(inv.g_opt);
  const design::RasterTrajectory r = design::RasterScan(design::TrajectoryOptions{});
  const design::PreviewEngine engine(g, split, r.x);
  const std::vector<double> tp = design::DefaultPreviewTimesMs();
  for (auto _ : state) {
    benchmark::DoNotOptimize(design::SweepPreview(engine, tp));
  }
}
BENCHMARK(BM_PreviewSweep60Values)->Unit(benchmark::kMillisecond);

void BM_PreviewDesignSplitEngineAndSweep(benchmark::State& state) {
  const sim::StateSpace g = StmX();
  const design::RasterTrajectory r = design::RasterScan(design::TrajectoryOptions{});
  const std::vector<double> tp = design::DefaultPreviewTimesMs();
  for (auto _ : state) {
    const design::OptimalInverse inv =
        design::DesignOptimalInverse(g, design::ZouDevasiaWeights(design::WeightOptions{}), 1.0 / 400.0);
    const design::StableUnstableSplit split = design::SplitStableUnstable(inv.g_opt);
    const design::PreviewEngine engine(g, split, r.x);
    benchmark::DoNotOptimize(design::SweepPreview(engine, tp));
  }
}
BENCHMARK(BM_PreviewDesignSplitEngineAndSweep)->Unit(benchmark::kMillisecond);

// Argument: worker threads for the base grid (RootLocusOptions::threads). The target line is the
// two-thread run (this 2-core machine, as the RC sweep's); the one-thread figure is printed beside
// it. Wall time.
void BM_RootLocus2000Rho(benchmark::State& state) {
  const sim::StateSpace g = StmX();
  const design::InverseWeights w = design::ZouDevasiaWeights(design::WeightOptions{});
  design::RootLocusOptions o;
  o.num_rho = 2000;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(design::ComputeRootLocus(g, w, o));
  }
  if (o.threads == 2) {
    state.counters["target_ms"] = 50.0;   // issue 17, target 3
    state.counters["today_ms"] = 211.0;   // issue 17's figure before the work
  }
}
BENCHMARK(BM_RootLocus2000Rho)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
