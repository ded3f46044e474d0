#include "spm/design/rc_surrogate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <numbers>

#include "spm/design/rc_tracking.h"
#include "spm/design/repetitive.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"

namespace spm::design {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

void AddPair(double freq_hz, double zeta, sim::ComplexVector& out) {
  const double w = kTwoPi * freq_hz;
  const sim::Complex p(-zeta * w, w * std::sqrt(1.0 - zeta * zeta));
  out.push_back(p);
  out.push_back(std::conj(p));
}

}  // namespace

void RcPlantOptions::Validate() const {
  Require(std::isfinite(dc_gain) && dc_gain > 0.0, "RcPlantOptions::dc_gain", dc_gain, "dc_gain > 0");
  Require(std::isfinite(delay_s) && delay_s >= 0.0, "RcPlantOptions::delay_s", delay_s, "delay_s >= 0");
  Require(pade_order >= 1 && pade_order <= 10, "RcPlantOptions::pade_order", pade_order, "1 <= pade_order <= 10");
  Require(pole_freq_hz.size() == pole_zeta.size(), "RcPlantOptions::pole_zeta", pole_zeta.size(),
          "one damping per pole pair");
  Require(zero_freq_hz.size() == zero_zeta.size(), "RcPlantOptions::zero_zeta", zero_zeta.size(),
          "one damping per zero pair");
  for (double f : pole_freq_hz) Require(std::isfinite(f) && f > 0.0, "RcPlantOptions::pole_freq_hz", f, "frequencies > 0");
  for (double z : pole_zeta) Require(z > 0.0 && z < 1.0, "RcPlantOptions::pole_zeta", z, "0 < zeta < 1");
  for (double f : zero_freq_hz) Require(std::isfinite(f) && f > 0.0, "RcPlantOptions::zero_freq_hz", f, "frequencies > 0");
  for (double z : zero_zeta) Require(z > -1.0 && z < 1.0, "RcPlantOptions::zero_zeta", z, "-1 < zeta < 1");
  Require(zero_freq_hz.size() <= pole_freq_hz.size(), "RcPlantOptions::zero_freq_hz", zero_freq_hz.size(),
          "#zero pairs <= #pole pairs (proper G)");
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "RcPlantOptions::sample_time_s", sample_time_s,
          "sample_time_s > 0");
  Require(std::isfinite(sensor_um_per_v) && sensor_um_per_v > 0.0, "RcPlantOptions::sensor_um_per_v", sensor_um_per_v,
          "sensor_um_per_v > 0");
}

int RcPlantOptions::Order() const {
  return (delay_s > 0.0 ? pade_order : 0) + 2 * static_cast<int>(pole_freq_hz.size());
}

sim::ComplexVector PadePoles(double tau_s, int order) {
  Require(std::isfinite(tau_s) && tau_s > 0.0, "PadePoles tau_s", tau_s, "tau_s > 0");
  Require(order >= 1 && order <= 10, "PadePoles order", order, "1 <= order <= 10");
  // Coefficients of the denominator in x = s tau, ascending: c_k = (2n-k)! n! / ((2n)! k! (n-k)!).
  const int n = order;
  std::vector<double> c(n + 1);
  for (int k = 0; k <= n; ++k) {
    double v = 1.0;  // (2n-k)! n! / ((2n)! k! (n-k)!) by products
    for (int i = 0; i < k; ++i) v *= static_cast<double>(n - i) / static_cast<double>((2 * n - i) * (i + 1));
    c[k] = v;
  }
  // Companion matrix of the monic polynomial x^n + (c_{n-1}/c_n) x^{n-1} + ... + c_0/c_n.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) M(i, i - 1) = 1.0;
  for (int i = 0; i < n; ++i) M(i, n - 1) = -c[i] / c[n];
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  sim::ComplexVector poles;
  for (int i = 0; i < n; ++i) {
    sim::Complex x = es.eigenvalues()(i);
    if (std::abs(x.imag()) < 1e-12 * std::abs(x)) x = sim::Complex(x.real(), 0.0);
    poles.push_back(x / tau_s);
  }
  // Exact conjugate pairs (the converters check them to 1e-9).
  for (auto& p : poles) {
    if (p.imag() < 0.0) {
      for (const auto& q : poles) {
        if (q.imag() > 0.0 && std::abs(q - std::conj(p)) < 1e-8 * std::abs(p)) p = std::conj(q);
      }
    }
  }
  std::sort(poles.begin(), poles.end(), [](const sim::Complex& a, const sim::Complex& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return poles;
}

sim::Zpk RcPlantZpk(const RcPlantOptions& plant) {
  plant.Validate();
  sim::Zpk zpk;
  if (plant.delay_s > 0.0) {
    for (const auto& p : PadePoles(plant.delay_s, plant.pade_order)) {
      zpk.poles.push_back(p);
      zpk.zeros.push_back(-p);
    }
  }
  for (size_t i = 0; i < plant.pole_freq_hz.size(); ++i) AddPair(plant.pole_freq_hz[i], plant.pole_zeta[i], zpk.poles);
  for (size_t i = 0; i < plant.zero_freq_hz.size(); ++i) AddPair(plant.zero_freq_hz[i], plant.zero_zeta[i], zpk.zeros);
  sim::Complex k = plant.dc_gain;
  for (const auto& p : zpk.poles) k *= -p;
  for (const auto& z : zpk.zeros) k /= -z;
  zpk.gain = k.real();
  zpk.ts_s = 0.0;
  return zpk;
}

sim::StateSpace RcPlantContinuous(const RcPlantOptions& plant) {
  return sim::ZpkToStateSpace(RcPlantZpk(plant));
}

sim::StateSpace RcPlantDiscrete(const RcPlantOptions& plant) {
  return sim::C2dZoh(RcPlantContinuous(plant), plant.sample_time_s);
}

void RcPlantTargets::Validate() const {
  // Paper values have no default: unset doubles are NaN (every comparison false), ints -1,
  // vectors empty, so each check below also rejects a field the study TOML left out.
  Require(crossover_m2_0_hz > 0.0, "RcPlantTargets::crossover_m2_0_hz", crossover_m2_0_hz,
          "> 0 (required, no default)");
  Require(crossover_m2_7_hz > 0.0, "RcPlantTargets::crossover_m2_7_hz", crossover_m2_7_hz,
          "> 0 (required, no default)");
  Require(crossover_peak_m2 >= 1, "RcPlantTargets::crossover_peak_m2", crossover_peak_m2,
          ">= 1 (required, no default)");
  Require(crossover_m2_max > crossover_peak_m2 && crossover_m2_max >= 7, "RcPlantTargets::crossover_m2_max",
          crossover_m2_max, "crossover_m2_max > crossover_peak_m2 and >= 7");
  Require(pid_emax_1hz_pct > 0.0, "RcPlantTargets::pid_emax_1hz_pct", pid_emax_1hz_pct, "> 0 (required, no default)");
  Require(pid_emax_25hz_pct > 0.0, "RcPlantTargets::pid_emax_25hz_pct", pid_emax_25hz_pct,
          "> 0 (required, no default)");
  Require(!table1_m2.empty(), "RcPlantTargets::table1_m2", table1_m2.size(), "at least one row (required, no default)");
  Require(!table1_cutoff_hz.empty(), "RcPlantTargets::table1_cutoff_hz", table1_cutoff_hz.size(),
          "at least one column (required, no default)");
  Require(table1_stable.size() == table1_m2.size() * table1_cutoff_hz.size(), "RcPlantTargets::table1_stable",
          table1_stable.size(), "one flag per (m2, cutoff) cell");
  for (int m : table1_m2) Require(m >= 0, "RcPlantTargets::table1_m2", m, "m2 >= 0");
  for (double f : table1_cutoff_hz) Require(f > 0.0, "RcPlantTargets::table1_cutoff_hz", f, "cutoff > 0");
  for (int s : table1_stable) Require(s == 0 || s == 1, "RcPlantTargets::table1_stable", s, "flags 0 or 1");
  Require(table1_krc > 0.0, "RcPlantTargets::table1_krc", table1_krc, "krc > 0 (required, no default)");
  Require(table1_scan_hz > 0.0, "RcPlantTargets::table1_scan_hz", table1_scan_hz,
          "scan rate > 0 (required, no default)");
}

void RcPlantCalibrationOptions::Validate() const {
  Require(max_evaluations >= 1, "RcPlantCalibrationOptions::max_evaluations", max_evaluations, ">= 1");
  Require(xtol_rel >= 0.0, "RcPlantCalibrationOptions::xtol_rel", xtol_rel, ">= 0");
  Require(freq_range > 1.0, "RcPlantCalibrationOptions::freq_range", freq_range, "> 1");
  Require(grid_points >= 100, "RcPlantCalibrationOptions::grid_points", grid_points, ">= 100");
  Require(pid_periods >= 3, "RcPlantCalibrationOptions::pid_periods", pid_periods, ">= 3");
  for (double w : {weight_crossover, weight_peak, weight_pid_1hz, weight_pid_25hz, weight_table1}) {
    Require(w >= 0.0, "RcPlantCalibrationOptions::weight_crossover", w, "weights >= 0");
  }
  Require(table1_margin >= 0.0, "RcPlantCalibrationOptions::table1_margin", table1_margin, ">= 0");
}

RcPlantFacts EvaluateRcPlantFacts(const RcPlantOptions& plant, const PidOptions& pid,
                                      const RcPlantTargets& targets, const RcPlantCalibrationOptions& options,
                                      bool exact) {
  targets.Validate();
  options.Validate();
  const sim::StateSpace gp = RcPlantDiscrete(plant);
  const sim::StateSpace T = PidLoopStateSpace(gp, pid);
  RcPlantFacts facts;
  facts.pid_loop_stable = true;
  for (const auto& p : sim::Poles(T)) facts.pid_loop_stable = facts.pid_loop_stable && std::abs(p) < 1.0;
  if (!facts.pid_loop_stable) return facts;
  const double ts = plant.sample_time_s;
  const double nyquist_hz = 0.5 / ts;
  const Eigen::VectorXd omega = NyquistGrid(ts, options.grid_points);
  const auto cross = CrossoverVsM2(T, targets.crossover_m2_max, omega);
  for (const auto& c : cross) facts.crossover_hz.push_back(c.freq_hz.value_or(nyquist_hz));
  facts.crossover_peak_m2 = 0;
  for (size_t m = 1; m < facts.crossover_hz.size(); ++m) {
    if (facts.crossover_hz[m] > facts.crossover_hz[facts.crossover_peak_m2] * (1.0 + 1e-9)) {
      facts.crossover_peak_m2 = static_cast<int>(m);
    }
  }
  // PID errors on the linear loop (eq. (16), last two periods).
  for (double f : {1.0, 25.0}) {
    const int n = SamplesPerPeriod(f, ts);
    const Eigen::VectorXd r = PrefilteredTriangle(1.0, f, ts, options.pid_periods, options.prefilter_cutoff_hz);
    const LoopTrajectory tr = SimulatePidLoop(gp, pid, r);
    const double e = LastPeriodsErrors(tr.y, r, n, 2).e_max_pct;
    (f == 1.0 ? facts.pid_emax_1hz_pct : facts.pid_emax_25hz_pct) = e;
  }
  // Table 1 cells.
  const int n_table = SamplesPerPeriod(targets.table1_scan_hz, ts);
  size_t cell = 0;
  for (int m2 : targets.table1_m2) {
    for (double fc : targets.table1_cutoff_hz) {
      RcOptions rc;
      rc.krc = targets.table1_krc;
      rc.m1 = 0;
      rc.m2 = m2;
      rc.q_cutoff_hz = fc;
      const RcParameters par = MakeRcParameters(rc, n_table, ts);
      const double margin = SmallGainMarginOver(T, par, omega).min_margin;
      facts.table1_margin.push_back(margin);
      const bool paper_stable = targets.table1_stable[cell] == 1;
      facts.table1_small_gain_matches += ((margin > 0.0) == paper_stable) ? 1 : 0;
      if (exact) {
        const RcStability st = ExactStability(T, par);
        facts.table1_exact_stable.push_back(st.stable ? 1 : 0);
        facts.table1_spectral_radius.push_back(st.spectral_radius);
        facts.table1_exact_matches += (st.stable == paper_stable) ? 1 : 0;
      }
      ++cell;
    }
  }
  return facts;
}

bool IsFittedRcFact(const RcPlantCalibrationOptions& options, const std::string& target_key) {
  const std::pair<const char*, double> weights[] = {
      {"crossover_m2_0_hz", options.weight_crossover}, {"crossover_m2_7_hz", options.weight_crossover},
      {"crossover_peak_m2", options.weight_peak},      {"pid_emax_1hz_pct", options.weight_pid_1hz},
      {"pid_emax_25hz_pct", options.weight_pid_25hz},  {"table1_stable", options.weight_table1}};
  for (const auto& [key, weight] : weights) {
    if (target_key == key) return weight > 0.0;
  }
  throw InputError("not a fact of the calibration", "IsFittedRcFact", target_key);
}

double RcPlantObjective(const RcPlantFacts& facts, const RcPlantTargets& targets,
                          const RcPlantCalibrationOptions& options) {
  if (!facts.pid_loop_stable) return 1e6;
  const auto& c = facts.crossover_hz;
  const double f_nyq = *std::max_element(c.begin(), c.end());  // >= every crossover
  const auto sq = [](double x) { return x * x; };
  double j = 0.0;
  j += options.weight_crossover * sq(std::log(c[0] / targets.crossover_m2_0_hz));
  j += options.weight_crossover * sq(std::log(c[7] / targets.crossover_m2_7_hz));
  double peak = 0.0;
  const int pk = targets.crossover_peak_m2;
  for (int m = 0; m < pk; ++m) peak += std::max(0.0, c[m] - c[m + 1]);
  for (size_t m = pk + 1; m < c.size(); ++m) peak += std::max(0.0, c[m] - c[pk]);
  j += options.weight_peak * sq(peak / std::max(f_nyq, 1.0));
  j += options.weight_pid_1hz * sq(std::log(facts.pid_emax_1hz_pct / targets.pid_emax_1hz_pct));
  j += options.weight_pid_25hz * sq(std::log(facts.pid_emax_25hz_pct / targets.pid_emax_25hz_pct));
  for (size_t i = 0; i < facts.table1_margin.size(); ++i) {
    const double m = facts.table1_margin[i];
    const double h = targets.table1_stable[i] == 1 ? std::max(0.0, options.table1_margin - m)
                                                    : std::max(0.0, m + options.table1_margin);
    j += options.weight_table1 * sq(h);
  }
  return j;
}

std::vector<std::string> RcPlantParameterNames(const RcPlantOptions& plant) {
  std::vector<std::string> names{"dc_gain", "delay_s"};
  auto add = [&](const char* field, size_t count) {
    for (size_t i = 0; i < count; ++i) names.push_back(fmt::format("{}.{}", field, i));
  };
  add("pole_freq_hz", plant.pole_freq_hz.size());
  add("pole_zeta", plant.pole_zeta.size());
  add("zero_freq_hz", plant.zero_freq_hz.size());
  add("zero_zeta", plant.zero_zeta.size());
  return names;
}

std::vector<double> RcPlantParameterValues(const RcPlantOptions& plant) {
  std::vector<double> v{plant.dc_gain, plant.delay_s};
  for (const auto* list : {&plant.pole_freq_hz, &plant.pole_zeta, &plant.zero_freq_hz, &plant.zero_zeta}) {
    v.insert(v.end(), list->begin(), list->end());
  }
  return v;
}

int FittedFactCount(const RcPlantCalibrationOptions& options, const RcPlantTargets& targets) {
  int count = 0;
  count += options.weight_crossover > 0.0 ? 2 : 0;
  count += options.weight_peak > 0.0 ? 1 : 0;
  count += options.weight_pid_1hz > 0.0 ? 1 : 0;
  count += options.weight_pid_25hz > 0.0 ? 1 : 0;
  count += options.weight_table1 > 0.0 ? static_cast<int>(targets.table1_stable.size()) : 0;
  return count;
}

namespace {

// Parameter vector: [log dc_gain, log delay, log pole f..., pole zeta..., log zero f..., zero zeta...]
// (the order of RcPlantParameterNames).
std::vector<double> Pack(const RcPlantOptions& p) {
  std::vector<double> x = RcPlantParameterValues(p);
  const size_t np = p.pole_freq_hz.size(), nz = p.zero_freq_hz.size();
  x[0] = std::log(x[0]);
  x[1] = std::log(std::max(x[1], 1e-9));
  for (size_t i = 2; i < 2 + np; ++i) x[i] = std::log(x[i]);                       // pole frequencies
  for (size_t i = 2 + 2 * np; i < 2 + 2 * np + nz; ++i) x[i] = std::log(x[i]);     // zero frequencies
  return x;
}

// Writes coordinate x of Pack's parameter i into p (exp of the log-scaled ones); a zero delay
// stays zero (no all-pass to move).
void SetPacked(RcPlantOptions& p, size_t i, double x) {
  const size_t np = p.pole_freq_hz.size(), nz = p.zero_freq_hz.size();
  if (i == 0) {
    p.dc_gain = std::exp(x);
  } else if (i == 1) {
    if (p.delay_s > 0.0) p.delay_s = std::exp(x);
  } else if (i < 2 + np) {
    p.pole_freq_hz[i - 2] = std::exp(x);
  } else if (i < 2 + 2 * np) {
    p.pole_zeta[i - 2 - np] = x;
  } else if (i < 2 + 2 * np + nz) {
    p.zero_freq_hz[i - 2 - 2 * np] = std::exp(x);
  } else {
    p.zero_zeta[i - 2 - 2 * np - nz] = x;
  }
}

// Indices (into Pack's vector) of the free parameters: every one when `free` is empty. Throws
// InputError naming RcPlantCalibrationOptions::free for an unknown or repeated name.
std::vector<size_t> FreeIndices(const RcPlantOptions& start, const std::vector<std::string>& free) {
  const std::vector<std::string> names = RcPlantParameterNames(start);
  std::vector<size_t> idx;
  if (free.empty()) {
    for (size_t i = 0; i < names.size(); ++i) idx.push_back(i);
    return idx;
  }
  for (const auto& f : free) {
    const auto it = std::find(names.begin(), names.end(), f);
    Require(it != names.end(), "RcPlantCalibrationOptions::free", f,
            fmt::format("a parameter of the plant ({})", fmt::join(names, ", ")));
    const size_t i = static_cast<size_t>(it - names.begin());
    Require(std::find(idx.begin(), idx.end(), i) == idx.end(), "RcPlantCalibrationOptions::free", f, "named once");
    idx.push_back(i);
  }
  return idx;
}

struct CalibrationData {
  const RcPlantOptions* start = nullptr;
  std::vector<size_t> free;     // indices (into Pack's vector) of the optimizer's variables
  const PidOptions* pid = nullptr;
  const RcPlantTargets* targets = nullptr;
  const RcPlantCalibrationOptions* options = nullptr;
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  // The plant with the optimizer's variables x in place of the free parameters; the fixed ones
  // are start's own values, untouched (no log/exp round trip).
  RcPlantOptions Plant(const std::vector<double>& x) const {
    RcPlantOptions p = *start;
    for (size_t k = 0; k < free.size(); ++k) SetPacked(p, free[k], x[k]);
    return p;
  }
};

double CalibrationObjective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  (void)grad;
  auto* d = static_cast<CalibrationData*>(data);
  ++d->evaluations;
  double j = 1e6;
  try {
    const RcPlantOptions p = d->Plant(x);
    j = RcPlantObjective(EvaluateRcPlantFacts(p, *d->pid, *d->targets, *d->options, false), *d->targets,
                           *d->options);
  } catch (const InputError&) {
    j = 1e6;  // a parameter set outside the model's domain (e.g. a resonance above Nyquist)
  }
  if (!std::isfinite(j)) j = 1e6;
  if (j < d->best) {
    d->best = j;
    d->best_x = x;
  }
  return j;
}

}  // namespace

RcPlantCalibration CalibrateRcPlant(const RcPlantOptions& start, const PidOptions& pid,
                                        const RcPlantTargets& targets, const RcPlantCalibrationOptions& options) {
  start.Validate();
  pid.Validate();
  targets.Validate();
  options.Validate();
  const std::vector<size_t> free = FreeIndices(start, options.free);
  const int facts = FittedFactCount(options, targets);
  Require(static_cast<int>(free.size()) <= facts, "RcPlantCalibrationOptions::free",
          fmt::format("{} free parameters", free.size()),
          fmt::format("no more free parameters than fitted facts ({})", facts));
  const std::vector<double> x0 = Pack(start);
  std::vector<double> lo(x0.size()), hi(x0.size());
  const double lr = std::log(options.freq_range);
  size_t i = 0;
  for (; i < 2; ++i) lo[i] = x0[i] - lr, hi[i] = x0[i] + lr;
  const double log_nyq = std::log(0.98 * 0.5 / start.sample_time_s);
  auto freq_bounds = [&](size_t k) {
    lo[k] = x0[k] - lr;
    hi[k] = std::min(x0[k] + lr, std::max(log_nyq, x0[k]));
  };
  for (size_t k = 0; k < start.pole_freq_hz.size(); ++k, ++i) freq_bounds(i);
  for (size_t k = 0; k < start.pole_zeta.size(); ++k, ++i) lo[i] = 0.01, hi[i] = 0.9;
  for (size_t k = 0; k < start.zero_freq_hz.size(); ++k, ++i) freq_bounds(i);
  for (size_t k = 0; k < start.zero_zeta.size(); ++k, ++i) lo[i] = -0.9, hi[i] = 0.9;
  std::vector<double> x_full = x0;
  for (size_t k = 0; k < x_full.size(); ++k) x_full[k] = std::clamp(x_full[k], lo[k], hi[k]);
  std::vector<double> x, lo_free, hi_free;
  for (size_t k : free) {
    x.push_back(x_full[k]);
    lo_free.push_back(lo[k]);
    hi_free.push_back(hi[k]);
  }

  CalibrationData data;
  data.start = &start;
  data.free = free;
  data.pid = &pid;
  data.targets = &targets;
  data.options = &options;
  RcPlantCalibration out;
  {
    std::vector<double> g;
    out.objective_start = CalibrationObjective(x, g, &data);
  }
  nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lo_free);
  opt.set_upper_bounds(hi_free);
  opt.set_min_objective(CalibrationObjective, &data);
  opt.set_maxeval(options.max_evaluations);
  opt.set_xtol_rel(options.xtol_rel);
  nlopt::result code = nlopt::FAILURE;
  double fval = 0.0;
  try {
    code = opt.optimize(x, fval);
  } catch (const nlopt::roundoff_limited&) {
    code = nlopt::ROUNDOFF_LIMITED;
  } catch (const nlopt::forced_stop&) {
    code = nlopt::FORCED_STOP;
  } catch (const std::exception&) {
    code = nlopt::FAILURE;
  }
  out.nlopt_status = static_cast<int>(code);
  out.nlopt_status_name = nlopt_result_to_string(static_cast<nlopt_result>(code));  // NLopt's own names
  out.evaluations = data.evaluations;
  out.plant = data.Plant(data.best_x.empty() ? x : data.best_x);
  out.objective = data.best;
  out.facts = EvaluateRcPlantFacts(out.plant, pid, targets, options, true);
  return out;
}

TruthLoopResult SimulateTruthLoop(const sim::StateSpace& plant_continuous, const sim::Actuator* actuator,
                                  const sim::ContinuousSimulatorOptions& cvode, const PidOptions& pid,
                                  const RcOptions* rc, int samples_per_period, const Eigen::VectorXd& r) {
  sim::Validate(plant_continuous, "SimulateTruthLoop plant");
  Require(plant_continuous.NumInputs() == 1 && plant_continuous.NumOutputs() == 1, "SimulateTruthLoop plant",
          plant_continuous.NumInputs(), "SISO plant");
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    Require(std::isfinite(r(k)), "SimulateTruthLoop r", r(k), "finite reference samples");
  }
  PidController pid_law(pid);
  RepetitiveController rc_law;
  if (rc) rc_law = RepetitiveController(*rc, samples_per_period, pid.sample_time_s);
  const Eigen::Index n = r.size();
  TruthLoopResult out;
  LoopTrajectory& tr = out.trajectory;
  tr.y.resize(n);
  tr.e.resize(n);
  tr.u.resize(n);
  tr.c = Eigen::VectorXd::Zero(n);
  sim::ContinuousSimulator simulator(plant_continuous, actuator, cvode);
  const auto law = [&](Eigen::Index k, const Eigen::VectorXd& y, Eigen::VectorXd& u) {
    const double e = r(k) - y(0);
    const double c = rc ? rc_law.Correction() : 0.0;
    if (rc) rc_law.Step(e);
    u(0) = pid_law.Step(e + c);
    tr.y(k) = y(0);
    tr.e(k) = e;
    tr.c(k) = c;
    tr.u(k) = u(0);
  };
  const sim::ContinuousSimulationResult res = simulator.SimulateFeedback(law, n, pid.sample_time_s);
  out.status = res.status;
  out.solver_flag = res.solver_flag;
  out.solver_flag_name = res.solver_flag_name;
  out.cvode_steps = res.num_steps;
  const Eigen::Index done = res.t_s.size();
  if (done < n) {
    tr.y.conservativeResize(done);
    tr.e.conservativeResize(done);
    tr.u.conservativeResize(done);
    tr.c.conservativeResize(done);
  }
  return out;
}

}  // namespace spm::design
