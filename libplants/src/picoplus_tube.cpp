#include "spm/plants/picoplus_tube.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/modal_response.h"
#include "spm/sim/nlopt_run.h"
#include "spm/sim/parallel.h"
#include "spm/sim/pade.h"

namespace spm::plants {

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

sim::Zpk RcPlantZpk(const RcPlantOptions& plant) {
  plant.Validate();
  sim::Zpk zpk;
  if (plant.delay_s > 0.0) {
    for (const auto& p : sim::PadePoles(plant.delay_s, plant.pade_order)) {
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

namespace {

// The PID triangles of the facts (Sec. 4.3, Fig. 7(c)): unit triangles at 1 Hz and 25 Hz over
// options.pid_periods periods, prefiltered. They depend on T_s and the options only, not on the
// plant, so a calibration builds them once for all its evaluations.
struct PidTriangles {
  std::array<int, 2> samples_per_period{};  // N of each rate
  std::array<Eigen::VectorXd, 2> r;         // the references, pid_periods N samples each
};
constexpr std::array<double, 2> kPidTriangleHz = {1.0, 25.0};

PidTriangles MakePidTriangles(double ts, const RcPlantCalibrationOptions& options) {
  PidTriangles t;
  for (size_t i = 0; i < kPidTriangleHz.size(); ++i) {
    t.samples_per_period[i] = design::SamplesPerPeriod(kPidTriangleHz[i], ts);
    t.r[i] = design::PrefilteredTriangle(1.0, kPidTriangleHz[i], ts, options.pid_periods, options.prefilter_cutoff_hz);
  }
  return t;
}

// e_max (%) of eq. (16) over the last two periods of the PID loop's response to r from zero
// state: LastPeriodsErrors(SimulatePidLoop(gp, pid, r).y, r, n, 2).e_max_pct bit for bit (the
// same RcLoop steps), keeping only the last 2 n outputs, in `y_tail` (reused: the 1 Hz record
// is 40 000 samples, whose four fresh trajectory vectors per evaluation cost more in page faults
// than the loop itself, issue 17). r is finite (a PrefilteredTriangle).
double PidTriangleEmaxPct(const sim::StateSpace& gp, const design::PidOptions& pid, const Eigen::VectorXd& r, int n,
                          Eigen::VectorXd& y_tail) {
  const Eigen::Index len = 2 * static_cast<Eigen::Index>(n);
  const Eigen::Index first = r.size() - len;  // pid_periods >= 3: first >= n
  design::RcLoop loop(gp, pid);
  for (Eigen::Index k = 0; k < first; ++k) loop.Step(r(k));
  y_tail.resize(len);
  for (Eigen::Index k = 0; k < len; ++k) y_tail(k) = loop.Step(r(first + k));
  return design::LastPeriodsErrors(y_tail, r.tail(len), n, 2).e_max_pct;
}

// Bound on the modal response's relative error estimate (sim::ModalFrequencyResponse) under
// which FactsTOnGrid uses it: 1e-10, the bound issue 17 sets for an exact realization against the
// dense one. On the study's loop the estimate is 4e-11 and the actual difference 3e-12, at the
// top of the band where |T| is small; near the crossovers (|T| ~ 1) it is ~1e-14: the calibrated
// [plant] of studies/afm_rc is unchanged to the bit, the crossovers move by ~1e-13 relative.
constexpr double kModalRelTol = 1e-10;

// T on the grid for the facts: from T's modal form (n complex divisions a point instead of an
// O(n^2) Hessenberg solve, most of an evaluation's frequency-domain cost, issue 17) when its
// error estimate is below kModalRelTol; else design::MakeTOnGrid (the Hessenberg path; also for
// a T with an input delay). The crossovers' bisections evaluate T on the Hessenberg path either way.
design::TOnGrid FactsTOnGrid(const sim::StateSpace& T, const Eigen::VectorXd& omega) {
  if (T.input_delay_samples == 0) {
    const sim::ModalSisoResult modal = sim::MakeModalSiso(T);
    if (modal.Ok()) {
      sim::ModalResponse r = sim::ModalFrequencyResponse(modal.model, omega);
      if (r.max_rel_error <= kModalRelTol) return design::TOnGrid{T, omega, std::move(r.response)};
    }
  }
  return design::MakeTOnGrid(T, omega);
}

// The crossovers of Fig. 8 for m2 = 0..crossover_m2_max (Nyquist where none) and the first
// m2 of their maximum (1e-9 relative), from T on the grid.
void AddCrossovers(const design::TOnGrid& t_grid, const RcPlantTargets& targets, RcPlantFacts& facts) {
  const double nyquist_hz = 0.5 / t_grid.T.ts_s;
  const auto cross = design::CrossoverVsM2(t_grid, targets.crossover_m2_max);
  for (const auto& c : cross) facts.crossover_hz.push_back(c.freq_hz.value_or(nyquist_hz));
  facts.crossover_peak_m2 = 0;
  for (size_t m = 1; m < facts.crossover_hz.size(); ++m) {
    if (facts.crossover_hz[m] > facts.crossover_hz[facts.crossover_peak_m2] * (1.0 + 1e-9)) {
      facts.crossover_peak_m2 = static_cast<int>(m);
    }
  }
}

// The RcParameters of Table 1 cell (m2, fc): k_rc of the targets, m1 = 0, N of its scan rate.
design::RcParameters Table1Cell(const RcPlantTargets& targets, int m2, double fc, double ts) {
  design::RcOptions rc;
  rc.krc = targets.table1_krc;
  rc.m1 = 0;
  rc.m2 = m2;
  rc.q_cutoff_hz = fc;
  return design::MakeRcParameters(rc, design::SamplesPerPeriod(targets.table1_scan_hz, ts), ts);
}

// Table 1 (row-major m2 x cutoff): the small-gain margin of each cell and, when `exact`, its
// exact stability and spectral radius (ExactStability from one RcStabilityCache of T, bit for bit
// the plain call's result; the cells on `threads` workers, each writing its own slot).
void AddTable1(const sim::StateSpace& T, const design::TOnGrid& t_grid, const RcPlantTargets& targets, bool exact,
               int threads, RcPlantFacts& facts) {
  std::vector<design::RcParameters> cells;
  for (int m2 : targets.table1_m2) {
    for (double fc : targets.table1_cutoff_hz) cells.push_back(Table1Cell(targets, m2, fc, T.ts_s));
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    const double margin = design::SmallGainMarginOver(t_grid, cells[i]).min_margin;
    facts.table1_margin.push_back(margin);
    facts.table1_small_gain_matches += ((margin > 0.0) == (targets.table1_stable[i] == 1)) ? 1 : 0;
  }
  if (!exact) return;
  const design::RcStabilityCache cache(T);
  std::vector<design::RcStability> st(cells.size());
  sim::ParallelFor(static_cast<long>(cells.size()), threads,
                   [&](long i) { st[static_cast<size_t>(i)] = design::ExactStability(cache, cells[static_cast<size_t>(i)]); });
  for (size_t i = 0; i < cells.size(); ++i) {
    facts.table1_exact_stable.push_back(st[i].stable ? 1 : 0);
    facts.table1_spectral_radius.push_back(st[i].spectral_radius);
    facts.table1_exact_matches += (st[i].stable == (targets.table1_stable[i] == 1)) ? 1 : 0;
  }
}

// What the evaluations of one calibration share (a class for that state): the PID triangles
// (built at the first evaluation, again only when T_s changes) and the scratch of their loop runs.
// Evaluate(gp, ...) is EvaluateRcModelFacts' result, bit for bit, for any thread count: the
// frequency-domain facts and the PID triangles run as two jobs.
class RcFactsEvaluator {
 public:
  RcFactsEvaluator(const RcPlantTargets& targets, const RcPlantCalibrationOptions& options, int threads)
      : targets_(targets), options_(options), threads_(threads) {}

  RcPlantFacts Evaluate(const sim::StateSpace& gp, const design::PidOptions& pid, bool exact) {
    const sim::StateSpace T = design::PidLoopStateSpace(gp, pid);  // checks gp
    if (!(triangles_ts_ == gp.ts_s)) {
      triangles_ = MakePidTriangles(gp.ts_s, options_);
      triangles_ts_ = gp.ts_s;
    }
    RcPlantFacts facts;
    facts.pid_loop_stable = design::CheckAssumption2(T).holds;
    if (!facts.pid_loop_stable) return facts;
    design::TOnGrid t_grid;
    sim::ParallelFor(2, threads_, [&](long job) {
      if (job == 0) {
        // T on the grid once for the crossovers and every Table 1 cell.
        t_grid = FactsTOnGrid(T, design::NyquistGrid(gp.ts_s, options_.grid_points));
        AddCrossovers(t_grid, targets_, facts);
      } else {
        // PID errors on the linear loop (eq. (16), last two periods).
        facts.pid_emax_1hz_pct = PidTriangleEmaxPct(gp, pid, triangles_.r[0], triangles_.samples_per_period[0], y_tail_);
        facts.pid_emax_25hz_pct = PidTriangleEmaxPct(gp, pid, triangles_.r[1], triangles_.samples_per_period[1], y_tail_);
      }
    });
    // Table 1 cells: not needed by a calibration evaluation (exact = false) that is not fitted on
    // them (weight_table1 = 0, studies/afm_rc): RcPlantObjective's Table 1 terms are then 0 x h^2
    // = 0 each, so leaving them out gives the same objective, bit for bit, at ~60 % less cost.
    if (!exact && options_.weight_table1 == 0.0) return facts;
    AddTable1(T, t_grid, targets_, exact, threads_, facts);
    return facts;
  }

 private:
  const RcPlantTargets& targets_;
  const RcPlantCalibrationOptions& options_;
  int threads_ = 1;
  double triangles_ts_ = std::numeric_limits<double>::quiet_NaN();  // T_s of triangles_ (NaN: none yet)
  PidTriangles triangles_;
  Eigen::VectorXd y_tail_;
};

}  // namespace

RcPlantFacts EvaluateRcPlantFacts(const RcPlantOptions& plant, const design::PidOptions& pid,
                                  const RcPlantTargets& targets, const RcPlantCalibrationOptions& options, bool exact,
                                  int threads) {
  targets.Validate();
  options.Validate();
  return EvaluateRcModelFacts(RcPlantDiscrete(plant), pid, targets, options, exact, threads);
}

RcPlantFacts EvaluateRcModelFacts(const sim::StateSpace& gp, const design::PidOptions& pid,
                                  const RcPlantTargets& targets, const RcPlantCalibrationOptions& options, bool exact,
                                  int threads) {
  targets.Validate();
  options.Validate();
  return RcFactsEvaluator(targets, options, threads).Evaluate(gp, pid, exact);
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

CalibrationTable RcCalibrationTable(const RcPlantFacts& facts, const RcPlantTargets& targets,
                                    const RcPlantCalibrationOptions& options) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CalibrationTable table;
  // target_key: the calibration.targets key whose weight decides whether the row is fitted.
  auto row = [&](const std::string& id, const std::string& fact, const std::string& source, double target,
                 double achieved, const std::string& unit, const std::string& target_key) {
    table.push_back({id, fact, source, target, achieved, unit,
                     IsFittedRcFact(options, target_key) ? "targets." + target_key : ""});
  };
  const auto& c = facts.crossover_hz;
  row("crossover_m2_0_hz", "theta_T crosses -90 deg at m2 = 0", "Sec. 4.4, Fig. 8", targets.crossover_m2_0_hz,
      c.empty() ? nan : c[0], "Hz", "crossover_m2_0_hz");
  row("crossover_m2_7_hz", "theta_T crosses -90 deg at m2 = 7", "Sec. 4.4, Fig. 8 inset", targets.crossover_m2_7_hz,
      c.size() > 7 ? c[7] : nan, "Hz", "crossover_m2_7_hz");
  row("crossover_peak_m2", "the crossover stops growing at this m2", "Fig. 8 caption",
      targets.crossover_peak_m2, facts.crossover_peak_m2, "samples", "crossover_peak_m2");
  row("pid_emax_1hz_pct", "PID triangle e_max at 1 Hz", "Sec. 4.3, Fig. 7(c)", targets.pid_emax_1hz_pct,
      facts.pid_emax_1hz_pct, "%", "pid_emax_1hz_pct");
  row("pid_emax_25hz_pct", "PID triangle e_max at 25 Hz", "Sec. 4.3, Fig. 7(c)", targets.pid_emax_25hz_pct,
      facts.pid_emax_25hz_pct, "%", "pid_emax_25hz_pct");
  const double cells = static_cast<double>(targets.table1_stable.size());
  row("table1_small_gain_matches", "Table 1 cells whose small-gain verdict is the paper's", "Table 1 (25 cells)",
      cells, facts.table1_small_gain_matches, "cells", "table1_stable");
  row("table1_exact_matches", "Table 1 cells whose exact stability is the paper's", "Table 1 (25 cells)", cells,
      facts.table1_exact_matches, "cells", "table1_stable");
  return table;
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
  const design::PidOptions* pid = nullptr;
  const RcPlantTargets* targets = nullptr;
  const RcPlantCalibrationOptions* options = nullptr;
  RcFactsEvaluator* evaluator = nullptr;  // the facts, with what the evaluations share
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
    j = RcPlantObjective(d->evaluator->Evaluate(RcPlantDiscrete(p), *d->pid, false), *d->targets, *d->options);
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

RcPlantCalibration CalibrateRcPlant(const RcPlantOptions& start, const design::PidOptions& pid,
                                    const RcPlantTargets& targets, const RcPlantCalibrationOptions& options,
                                    int threads) {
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
  RcFactsEvaluator evaluator(targets, options, threads);
  data.evaluator = &evaluator;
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
  double fval = 0.0;
  const int start_evaluations = data.evaluations;
  out.solver = sim::RunNlopt(opt, x, fval);
  out.solver.iterations = data.evaluations - start_evaluations;
  out.evaluations = data.evaluations;
  out.plant = data.Plant(data.best_x.empty() ? x : data.best_x);
  out.objective = data.best;
  out.facts = evaluator.Evaluate(RcPlantDiscrete(out.plant), pid, true);
  return out;
}

}  // namespace spm::plants
