// Identification benchmarks (targets from the ident issue):
//  - ERA of a 1000 x 1000 Hankel matrix (2001 Markov parameters): < 1 s; issue 17 (target 2):
//    <= 0.2 s with the order given or chosen by the gap criterion (partial SVD), today 1090 ms;
//  - FRF estimation of 300 frequencies x 50 000 samples: < 0.5 s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>

#include "spm/ident/era.h"
#include "spm/ident/frf_estimate.h"

namespace {

// Markov parameters of a lightly damped 12-state sum of decaying sinusoids plus a little noise
// (so the Hankel matrix has full numerical rank like measured data).
Eigen::VectorXd BenchMarkov(int count) {
  Eigen::VectorXd h = Eigen::VectorXd::Zero(count);
  const double ts = 4e-5;
  const double f[] = {350, 1000, 2600, 6000, 9500, 80};
  const double z[] = {0.02, 0.015, 0.04, 0.06, 0.08, 1.0};
  std::mt19937_64 gen(1);
  std::normal_distribution<double> nd(0.0, 1e-6);
  for (int k = 1; k < count; ++k) {
    for (int i = 0; i < 6; ++i) {
      const double w = 2 * std::numbers::pi * f[i];
      h(k) += std::exp(-z[i] * w * ts * k) * std::cos(w * ts * k * std::sqrt(std::max(0.0, 1 - z[i] * z[i])));
    }
    h(k) = 1e-2 * h(k) + nd(gen);
  }
  return h;
}

// Issue 17, target 2 (benchmark convention: target and the "today" as counters).
void SetEraCounters(benchmark::State& state, const spm::ident::EraResult& r) {
  state.counters["target_ms"] = 200.0;
  state.counters["today_ms"] = 1090.0;
  state.counters["lanczos_steps"] = r.svd.lanczos_steps;
  state.counters["max_residual_rel"] = r.svd.max_residual_rel;
  state.counters["singular_values"] = static_cast<double>(r.hankel_singular_values.size());
}

// ERA of the 1000 x 1000 Hankel matrix of BenchMarkov with `order` (0: the gap criterion,
// max_order 40, so 41 singular values) and the SVD `svd`.
void RunEra(benchmark::State& state, int order, spm::ident::EraSvd svd) {
  const Eigen::VectorXd h = BenchMarkov(2001);
  spm::ident::EraOptions o;
  o.hankel_rows = o.hankel_cols = 1000;
  o.order = order;
  o.rank_tol = 1e-15;
  o.svd = svd;
  spm::ident::EraResult r;
  for (auto _ : state) {
    r = spm::ident::EraFromMarkov(h, 4e-5, 9, o);
    benchmark::DoNotOptimize(r.g1.A.data());
  }
  if (svd == spm::ident::EraSvd::kAuto) SetEraCounters(state, r);
}

void BM_Era1000x1000(benchmark::State& state) { RunEra(state, 12, spm::ident::EraSvd::kAuto); }
BENCHMARK(BM_Era1000x1000)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_Era1000x1000Gap(benchmark::State& state) { RunEra(state, 0, spm::ident::EraSvd::kAuto); }
BENCHMARK(BM_Era1000x1000Gap)->Unit(benchmark::kMillisecond)->Iterations(3);

// The full SVD (energy criterion, or svd = "full"): no target, the reference of the two above.
void BM_Era1000x1000FullSvd(benchmark::State& state) { RunEra(state, 12, spm::ident::EraSvd::kFull); }
BENCHMARK(BM_Era1000x1000FullSvd)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_FrfEstimate300x50000(benchmark::State& state) {
  const double ts = 4e-5;
  std::vector<spm::ident::SineRecord> recs;
  std::mt19937_64 gen(2);
  std::normal_distribution<double> nd(0.0, 0.01);
  for (int i = 0; i < 300; ++i) {
    const double f = 10.0 * std::pow(1200.0, i / 299.0);
    spm::ident::SineRecord r{f, ts, Eigen::VectorXd(50000), Eigen::VectorXd(50000)};
    for (int k = 0; k < 50000; ++k) {
      const double t = k * ts;
      r.u(k) = std::sin(2 * std::numbers::pi * f * t);
      r.y(k) = 0.5 * std::sin(2 * std::numbers::pi * f * t - 0.3) + nd(gen);
    }
    recs.push_back(std::move(r));
  }
  for (auto _ : state) {
    auto e = spm::ident::EstimateFrf(recs);
    benchmark::DoNotOptimize(e.frf.response.data());
  }
}
BENCHMARK(BM_FrfEstimate300x50000)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
