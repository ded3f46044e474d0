#include "spm/sim/swept_sine.h"

#include <algorithm>
#include <cstdint>
#include <fmt/format.h>
#include <numbers>
#include <numeric>
#include <random>

#include "spm/sim/parallel.h"
#include "spm/sim/simulate.h"

namespace spm::sim {

namespace {

// Standard normal samples by Box-Muller on the raw 64-bit stream (portable: no dependence on the
// standard library's distribution implementation).
class NormalStream {
 public:
  explicit NormalStream(std::seed_seq& seq) : gen_(seq) {}
  double Next() {
    if (has_spare_) { has_spare_ = false; return spare_; }
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * std::numbers::pi * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  double Uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace

namespace {

// The samples of one frequency: the (snapped) frequency, settle and record lengths.
struct FrequencyPlan {
  double freq_hz = 0.0;
  Eigen::Index settle = 0;
  Eigen::Index num_record = 0;
};

// Checks freq_hz(i) and sizes its run (InputError naming SweptSine freq_hz[i]).
FrequencyPlan PlanFrequency(Eigen::Index i, double f, const SweptSineOptions& options, double ts) {
  const double nyquist_hz = 0.5 / ts;
  const std::string where = fmt::format("SweptSine freq_hz[{}]", i);
  Require(std::isfinite(f) && f > 0.0 && f < nyquist_hz, where, f,
          fmt::format("0 < freq_hz < Nyquist ({} Hz)", nyquist_hz));
  const double record_samples = std::round(options.num_periods / (f * ts));
  Require(record_samples >= 2.0, where, f, "record of at least 2 samples (num_periods / (f ts) >= 1.5)");
  Require(record_samples < 1e9, where, f, "record shorter than 1e9 samples");
  FrequencyPlan plan;
  plan.num_record = static_cast<Eigen::Index>(record_samples);
  if (options.snap_to_integer_periods) f = options.num_periods / (record_samples * ts);
  Require(f < nyquist_hz, where, f, "snapped frequency below Nyquist");
  plan.freq_hz = f;
  const double settle_s = std::max(options.settle_time_s, options.settle_periods / f);
  // ceil with a relative guard so that an exact multiple of ts is not pushed up by rounding.
  const double settle_exact = settle_s / ts;
  plan.settle = static_cast<Eigen::Index>(std::ceil(settle_exact * (1.0 - 1e-12)));
  return plan;
}

// The record of frequency index i (its noise seeded by {seed, i}: independent of the others).
SweptSineRecord RunFrequency(const StateSpace& sys, Eigen::Index i, const FrequencyPlan& plan,
                             const SweptSineOptions& options, const Actuator* actuator) {
  const double ts = sys.ts_s, f = plan.freq_hz;
  const Eigen::Index settle = plan.settle, num_record = plan.num_record, total = settle + num_record;
  // Command, with the phase reduced modulo one period before scaling by 2 pi.
  Eigen::MatrixXd u(total, 1);
  const double cycles_per_sample = f * ts;
  for (Eigen::Index k = 0; k < total; ++k) {
    const double cycles = std::fmod(cycles_per_sample * static_cast<double>(k), 1.0);
    u(k, 0) = options.amplitude_v * std::sin(2.0 * std::numbers::pi * cycles);
  }
  Eigen::MatrixXd actuator_output;  // v = N[u] with an actuator (else u drives the model)
  if (actuator) {
    actuator_output.resize(total, 1);
    std::unique_ptr<Actuator> a = actuator->Clone();
    a->Reset(0.0);
    for (Eigen::Index k = 0; k < total; ++k) actuator_output(k, 0) = a->Step(u(k, 0), ts);
  }
  const LsimResult sim = Lsim(sys, actuator ? actuator_output : u);

  SweptSineRecord rec;
  rec.freq_hz = f;
  rec.ts_s = ts;
  rec.settle_samples = static_cast<int>(settle);
  rec.t_start_s = static_cast<double>(settle) * ts;
  rec.u = u.col(0).tail(num_record);
  rec.y_clean = sim.y.col(0).tail(num_record);
  rec.y = rec.y_clean;
  if (std::isfinite(options.snr_db)) {
    const double rms = std::sqrt(rec.y_clean.squaredNorm() / static_cast<double>(num_record));
    rec.noise_std = rms / std::pow(10.0, options.snr_db / 20.0);
    std::seed_seq seq{static_cast<std::uint32_t>(options.seed), static_cast<std::uint32_t>(i)};
    NormalStream normal(seq);
    for (Eigen::Index k = 0; k < num_record; ++k) rec.y(k) += rec.noise_std * normal.Next();
  }
  return rec;
}

}  // namespace

std::vector<SweptSineRecord> SweptSine(const StateSpace& sys, const Eigen::VectorXd& freq_hz,
                                       const SweptSineOptions& options, const Actuator* actuator, int threads) {
  options.Validate();
  Require(options.snr_db > -std::numeric_limits<double>::infinity(), "SweptSineOptions::snr_db",
          options.snr_db, "snr_db > -inf");
  Validate(sys, "SweptSine sys");
  Require(sys.IsDiscrete(), "SweptSine sys.ts_s", sys.ts_s, "ts_s > 0 (discrete model)");
  Require(sys.NumInputs() == 1 && sys.NumOutputs() == 1, "SweptSine sys inputs x outputs",
          fmt::format("{}x{}", sys.NumInputs(), sys.NumOutputs()), "SISO model");
  Require(threads >= 0, "SweptSine threads", threads, "threads >= 0 (0 = all cores)");
  // Every frequency is checked before any is simulated (bad input fails fast, in index order).
  std::vector<FrequencyPlan> plans;
  plans.reserve(static_cast<size_t>(freq_hz.size()));
  for (Eigen::Index i = 0; i < freq_hz.size(); ++i) plans.push_back(PlanFrequency(i, freq_hz(i), options, sys.ts_s));
  // Longest records first, so that the workers finish together; each writes its own slot.
  std::vector<long> order(plans.size());
  std::iota(order.begin(), order.end(), 0L);
  std::stable_sort(order.begin(), order.end(), [&plans](long a, long b) {
    return plans[a].settle + plans[a].num_record > plans[b].settle + plans[b].num_record;
  });
  std::vector<SweptSineRecord> records(plans.size());
  ParallelFor(static_cast<long>(order.size()), threads, [&](long j) {
    const long i = order[static_cast<size_t>(j)];
    records[static_cast<size_t>(i)] = RunFrequency(sys, i, plans[static_cast<size_t>(i)], options, actuator);
  });
  return records;
}

}  // namespace spm::sim
