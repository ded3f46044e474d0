// FRF of a 22-state model (11 lightly damped modes, the size of the Braker & Pao model with
// its delay states) at 5000 frequencies: one Hessenberg reduction, then O(n^2) per frequency.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>

#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"

namespace {

spm::sim::StateSpace TwentyTwoStateModel() {
  spm::sim::Zpk z;
  for (int k = 0; k < 11; ++k) {
    const double wn = 100.0 * (k + 1), zeta = 0.01;
    const spm::sim::Complex p(-zeta * wn, wn * std::sqrt(1 - zeta * zeta));
    z.poles.push_back(p);
    z.poles.push_back(std::conj(p));
    if (k < 10) {
      const spm::sim::Complex q(-zeta * wn, 1.05 * wn);
      z.zeros.push_back(q);
      z.zeros.push_back(std::conj(q));
    }
  }
  z.gain = 1e4;
  return spm::sim::ZpkToStateSpace(z);
}

void BM_FrequencyResponse22States5000Freqs(benchmark::State& state) {
  const spm::sim::StateSpace sys = TwentyTwoStateModel();
  const Eigen::VectorXd w = spm::sim::LogSpace(1.0, 1e4, 5000);
  for (auto _ : state) {
    auto r = spm::sim::FrequencyResponse(sys, w);
    benchmark::DoNotOptimize(r.data());
  }
  state.SetItemsProcessed(state.iterations() * w.size());
}
BENCHMARK(BM_FrequencyResponse22States5000Freqs)->Unit(benchmark::kMillisecond);

}  // namespace
