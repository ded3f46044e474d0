// Benchmark of one truth-plant run of the afm_rc rc stage (plants::SimulateTruthLoop): the
// study's G(s) (tests/common/rc_study_plant.h) behind its Prandtl-Ishlinskii hysteresis and
// 13-mode creep (studies/afm_rc/rc.toml [truth.*]), PID + RC with leads (m1 = 6), a +-25 um
// triangle at 25 Hz over 20 periods (8000 samples: one Table 2 truth row; the Fig. 14
// trajectories are 200 periods). Arg(0): truth.integrator = exact_zoh (the study's), Arg(1):
// cvode at the study's [truth.cvode] tolerances (rel 1e-6, abs 1e-9), the path before issue 17's
// work. No issue 17 target of its own (the afm_rc study's 10 s is measured by
// scripts/time_studies.sh), so no target counters.
#include <benchmark/benchmark.h>

#include "rc_study_plant.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/plants/truth_loop.h"

namespace {

using namespace spm;

void BM_RcTruthRun25Hz20Periods(benchmark::State& state) {
  const sim::ContinuousIntegrator integrator =
      state.range(0) == 0 ? sim::ContinuousIntegrator::kExactZoh : sim::ContinuousIntegrator::kCvode;
  const plants::RcPlantOptions p = spm::test::AfmRcStudyPlant();
  const sim::StateSpace g = plants::RcPlantContinuous(p);
  const sim::ActuatorChain actuator = spm::test::AfmRcStudyTruthActuator();
  sim::ContinuousSimulatorOptions cvode;
  cvode.rel_tol = 1e-6;
  cvode.abs_tol = 1e-9;
  const design::PidOptions pid;
  design::RcOptions rc;
  rc.m1 = 6;
  const int n = design::SamplesPerPeriod(25.0, p.sample_time_s);
  const Eigen::VectorXd r = design::PrefilteredTriangle(25.0 / p.sensor_um_per_v, 25.0, p.sample_time_s, 20, 250.0);
  long steps = 0;
  for (auto _ : state) {
    const plants::TruthLoopResult t = plants::SimulateTruthLoop(g, &actuator, cvode, integrator, pid, &rc, n, r);
    steps = t.cvode_steps;
    benchmark::DoNotOptimize(t.trajectory.y.data());
  }
  state.counters["samples"] = static_cast<double>(r.size());
  state.counters["cvode_steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_RcTruthRun25Hz20Periods)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
