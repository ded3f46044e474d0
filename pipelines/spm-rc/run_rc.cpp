// spm-rc (no subcommand) and `spm-rc calibrate`: only calls into libdesign/libsim; this file
// arranges their results into results.json and the CSV figures.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <numbers>
#include <thread>

#include "rc_stage.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/pipeline/fields.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/parallel.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

std::vector<double> ToStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

/// "5", "12.5": the label of a scan rate in file and row names.
std::string HzLabel(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", f);
  return buf;
}

/// Re-throws a library InputError of an RcOptions check (where "RcOptions::<field>", "rc.<field>"
/// or a bare name) naming the config key of `section`.
[[noreturn]] void RethrowRc(const InputError& e, const pipeline::Config& cfg, const std::string& section,
                            const std::string& fallback_key) {
  const std::string& w = e.Where();
  if (const auto pos = w.find("::"); pos != std::string::npos) {
    throw e.WithWhere(cfg.Where(section + "." + w.substr(pos + 2)));
  }
  if (w.rfind("rc.", 0) == 0) throw e.WithWhere(cfg.Where(section + "." + w.substr(3)));
  throw e.WithWhere(cfg.Where(fallback_key));
}

int CheckedSamples(const pipeline::Config& cfg, double f, double ts, const std::string& key) {
  try {
    return design::SamplesPerPeriod(f, ts);
  } catch (const InputError& e) {
    throw e.WithWhere(cfg.Where(key));
  }
}

/// The three controllers of Table 2: PID, RC (m1 = m2 = 0) and RC with the leads of [rc].
struct Controller {
  std::string name;   // "PID", "RC", "RC+leads"
  std::string label;  // "pid", "rc", "rc_leads"
  bool has_rc;
  design::RcOptions rc;
};

std::vector<Controller> Controllers(const design::RcOptions& rc) {
  design::RcOptions plain = rc;
  plain.m1 = 0;
  plain.m2 = 0;
  return {{"PID", "pid", false, rc}, {"RC", "rc", true, plain}, {"RC+leads", "rc_leads", true, rc}};
}

/// One tracking simulation (linear or truth).
struct TrackingCase {
  const Controller* controller;
  double scan_hz;
  bool truth;
  int n;
  int periods;
  Eigen::VectorXd r;  // sensor V
  Eigen::VectorXd y;  // sensor V
  plants::TruthLoopResult truth_result;
};

void RunCase(const StageInputs& in, const sim::StateSpace& gp, const sim::StateSpace& gc, const sim::Actuator& act,
             TrackingCase& c) {
  const design::RcOptions* rc = c.controller->has_rc ? &c.controller->rc : nullptr;
  if (c.truth) {
    c.truth_result = plants::SimulateTruthLoop(gc, &act, in.cvode, in.pid, rc, c.n, c.r);
    c.y = c.truth_result.trajectory.y;
    if (c.truth_result.status != sim::SimulationStatus::kSuccess) {
      throw NumericalError("CVODE failed on the truth plant",
                           fmt::format("{} at {} Hz", c.controller->name, HzLabel(c.scan_hz)),
                           c.truth_result.solver_flag_name);
    }
  } else {
    c.y = rc ? design::SimulateRcLoop(gp, in.pid, *rc, c.n, c.r).y : design::SimulatePidLoop(gp, in.pid, c.r).y;
  }
}

// What a value tied to the published fact `target_key` (a key of calibration.targets) is: fitted
// when the calibration is fitted on that fact (its weight > 0), else derived from the fitted
// surrogate, a held-out prediction (value_kind.h).
Json& SetFactKind(Json& row, const plants::RcPlantCalibrationOptions& calibration, const std::string& target_key) {
  return plants::IsFittedRcFact(calibration, target_key)
             ? pipeline::SetKind(row, pipeline::ValueKind::kFitted, "calibration.targets." + target_key)
             : pipeline::SetKind(row, pipeline::ValueKind::kDerived);
}

// The crossover of Fig. 8 at m2 speaks of the fact it was fitted on: m2 = 0 and 7 of the two
// printed crossovers, the peak and its neighbours (where the crossover stops growing) of the peak.
Json& SetCrossoverKind(Json& row, int m2, const plants::RcPlantCalibrationOptions& calibration,
                       const plants::RcPlantTargets& targets) {
  if (m2 == 0) return SetFactKind(row, calibration, "crossover_m2_0_hz");
  if (m2 == 7) return SetFactKind(row, calibration, "crossover_m2_7_hz");
  if (std::abs(m2 - targets.crossover_peak_m2) <= 1) return SetFactKind(row, calibration, "crossover_peak_m2");
  return pipeline::SetKind(row, pipeline::ValueKind::kDerived);
}

// The calibration's target-versus-achieved table ("table", one row per fact with its kind) and
// the targets keyed by fact ("targets", the table's paper column in the report).
Json CalibrationTable(const plants::RcPlantFacts& f, const plants::RcPlantTargets& t,
                      const plants::RcPlantCalibrationOptions& calibration) {
  Json rows = Json::array(), targets = Json::object();
  auto row = [&](const std::string& fact, const std::string& source, double target, double achieved) {
    targets[fact] = target;
    Json r = Json::object();
    r["fact"] = fact;
    r["source"] = source;
    r["target"] = target;
    r["achieved"] = achieved;
    SetFactKind(r, calibration, fact.rfind("table1_", 0) == 0 ? "table1_stable" : fact);
    rows.push_back(r);
  };
  row("crossover_m2_0_hz", "Sec. 4.4, Fig. 8", t.crossover_m2_0_hz, f.crossover_hz.empty() ? NAN : f.crossover_hz[0]);
  row("crossover_m2_7_hz", "Sec. 4.4, Fig. 8 inset", t.crossover_m2_7_hz,
      f.crossover_hz.size() > 7 ? f.crossover_hz[7] : NAN);
  row("crossover_peak_m2", "Fig. 8 caption", t.crossover_peak_m2, f.crossover_peak_m2);
  row("pid_emax_1hz_pct", "Sec. 4.3, Fig. 7(c)", t.pid_emax_1hz_pct, f.pid_emax_1hz_pct);
  row("pid_emax_25hz_pct", "Sec. 4.3, Fig. 7(c)", t.pid_emax_25hz_pct, f.pid_emax_25hz_pct);
  row("table1_small_gain_matches", "Table 1 (25 cells)", static_cast<double>(t.table1_stable.size()),
      f.table1_small_gain_matches);
  row("table1_exact_matches", "Table 1 (25 cells)", static_cast<double>(t.table1_stable.size()),
      f.table1_exact_matches);
  return {{"table", rows}, {"targets", targets}};
}

Json BoundJson(const design::KrcBound& b) {
  Json j = Json::object();
  j["krc_max"] = b.krc_max;
  j["at_freq_hz"] = b.at_freq_hz;
  j["satisfiable"] = b.satisfiable;
  return j;
}

// The k_rc bounds of eqs. (9) and (12) for a lead m2 over the pass band of Q (below its cutoff,
// where |Q| ~ 1 and eq. (6) applies), capped at the +-90 deg crossover of m2, beyond which eq. (10)
// fails: {m2, band_hz, eq9, gamma, eq12}.
Json KrcBoundJson(const sim::StateSpace& T, int m2, double q_cutoff_hz, const Eigen::VectorXd& omega, double ts,
                  double gamma) {
  const design::PhaseCrossover c = design::LeadPhaseCrossover(T, m2, omega);
  const double band_hz = std::min(q_cutoff_hz, c.freq_hz.value_or(0.5 / ts));
  std::vector<double> w_band;
  for (Eigen::Index i = 1; i < omega.size(); ++i) {
    if (omega(i) / (2 * std::numbers::pi) < band_hz) w_band.push_back(omega(i));
  }
  const Eigen::VectorXd wb = Eigen::Map<const Eigen::VectorXd>(w_band.data(), static_cast<Eigen::Index>(w_band.size()));
  Json kb = Json::object();
  kb["m2"] = m2;
  kb["band_hz"] = band_hz;
  kb["eq9"] = BoundJson(design::KrcBoundEq9(T, m2, wb, 0.0));
  kb["gamma"] = gamma;
  kb["eq12"] = BoundJson(design::KrcBoundEq9(T, m2, wb, gamma));
  return kb;
}

// The RC settings of the [fig9] cases (the other RcOptions fields from [rc]).
std::vector<design::RcOptions> Fig9Points(const StageInputs& in) {
  std::vector<design::RcOptions> points;
  for (size_t i = 0; i < in.fig9.cases.size(); ++i) {
    design::RcOptions p = in.rc;
    p.m1 = in.fig9.m1[i];
    p.m2 = in.fig9.m2[i];
    p.krc = in.fig9.krc[i];
    p.q_cutoff_hz = in.fig9.q_cutoff_hz[i];
    points.push_back(p);
  }
  return points;
}

// Fig. 9: e_max / e_rms of eqs. (16)-(17) of each [fig9] case on the linear surrogate (the
// triangle of [tracking] at fig9.scan_hz, last tracking.error_periods periods), with the eq. (9)
// bound of its k_rc over its Q pass band (k_rc / bound < 1: eq. (9) holds). Rows derived.
Json Fig9Table(const StageInputs& in, const sim::StateSpace& gp, const sim::StateSpace& T, const Eigen::VectorXd& omega,
               const std::vector<design::RcOptions>& points, int n, int threads) {
  const double ts = in.plant.sample_time_s;
  const Eigen::VectorXd r = design::PrefilteredTriangle(in.tracking.amplitude_um / in.plant.sensor_um_per_v,
                                                        in.fig9.scan_hz, ts, in.fig9.periods,
                                                        in.tracking.prefilter_cutoff_hz);
  design::RcSweepOptions so;
  so.error_periods = in.tracking.error_periods;
  so.threads = threads;
  const auto res = design::SweepRcLoops(gp, in.pid, r, n, points, so);
  Json rows = Json::array();
  for (size_t i = 0; i < points.size(); ++i) {
    const Json bound = KrcBoundJson(T, points[i].m2, points[i].q_cutoff_hz, omega, ts, in.analysis.gamma);
    const double krc_max = bound["eq9"]["krc_max"].get<double>();
    Json row = {{"case", in.fig9.cases[i]},      {"m1", points[i].m1},
                {"m2", points[i].m2},            {"krc", points[i].krc},
                {"q_cutoff_hz", points[i].q_cutoff_hz}, {"e_max_pct", res[i].e_max_pct},
                {"e_rms_pct", res[i].e_rms_pct}, {"diverged", res[i].diverged},
                {"diverged_flag", res[i].diverged ? 1 : 0},
                {"krc_max_eq9", krc_max},        {"krc_over_bound_eq9", points[i].krc / krc_max},
                {"band_hz", bound["band_hz"]}};
    rows.push_back(pipeline::SetKind(row, pipeline::ValueKind::kDerived));
  }
  return {{"scan_hz", in.fig9.scan_hz}, {"periods", in.fig9.periods}, {"table", rows}};
}

// The reductions of e_max that Sec. 5 states, from the Table 2 cases of one plant (truth when it
// was simulated): per scan rate, RC against PID, RC + leads against RC and against PID, each
// 100 (e_before - e_after) / e_before (%). Rows derived; labels "RC vs PID 5 Hz" and so on.
Json ReductionTable(const std::vector<TrackingCase>& cases, bool truth, int error_periods) {
  std::map<std::pair<double, std::string>, double> e_max;
  std::vector<double> rates;
  for (const auto& c : cases) {
    if (c.truth != truth) continue;
    e_max[{c.scan_hz, c.controller->name}] = design::LastPeriodsErrors(c.y, c.r, c.n, error_periods).e_max_pct;
    if (std::find(rates.begin(), rates.end(), c.scan_hz) == rates.end()) rates.push_back(c.scan_hz);
  }
  const std::pair<const char*, const char*> pairs[] = {{"RC", "PID"}, {"RC+leads", "RC"}, {"RC+leads", "PID"}};
  Json rows = Json::array();
  for (double f : rates) {
    for (const auto& [after, before] : pairs) {
      const double b = e_max.at({f, before}), a = e_max.at({f, after});
      Json row = {{"pair", fmt::format("{} vs {} {} Hz", after, before, HzLabel(f))},
                  {"scan_hz", f},
                  {"reduction_pct", 100.0 * (b - a) / b}};
      rows.push_back(pipeline::SetKind(row, pipeline::ValueKind::kDerived));
    }
  }
  return {{"plant", truth ? "truth" : "linear"}, {"table", rows}};
}

// Each calibration parameter as written in [plant] beside what the calibration from
// [calibration.start] returns (kind check): a hand-pasted [plant] that is not the calibration's
// result shows as a relative difference beyond the digits written into [plant].
Json PlantCheck(const plants::RcPlantOptions& written, const plants::RcPlantOptions& calibrated) {
  const std::vector<std::string> names = plants::RcPlantParameterNames(written);
  const std::vector<double> w = plants::RcPlantParameterValues(written);
  const std::vector<double> c = plants::RcPlantParameterValues(calibrated);
  Json rows = Json::array();
  for (size_t i = 0; i < names.size() && i < w.size() && i < c.size(); ++i) {
    Json row = {{"parameter", names[i]}, {"written", w[i]}, {"calibrated", c[i]},
                {"rel_diff", std::abs(w[i] - c[i]) / std::max(std::abs(c[i]), 1e-300)}};
    rows.push_back(pipeline::SetKind(row, pipeline::ValueKind::kCheck));
  }
  return rows;
}

std::string PlantToml(const plants::RcPlantOptions& p) { return pipeline::OptionsToToml("plant", p); }

}  // namespace

StageInputs LoadInputs(const pipeline::CommonOptions& options) {
  StageInputs in{options.LoadConfig()};
  auto& cfg = in.config;
  cfg.AllowFreeform("paper");
  cfg.AllowFreeform("study");
  cfg.Bind("plant", in.plant);
  cfg.Bind("pid", in.pid);
  cfg.Bind("rc", in.rc);
  cfg.Bind("stability", in.stability);
  cfg.Bind("calibration.targets", in.targets);
  cfg.Bind("calibration", in.calibration);
  if (cfg.HasSection("calibration.start")) cfg.Bind("calibration.start", in.calibration_start.emplace());
  cfg.Bind("tracking", in.tracking);
  cfg.Bind("analysis", in.analysis);
  cfg.Bind("m1_sweep", in.m1_sweep);
  cfg.Bind("fig9", in.fig9);
  cfg.Bind("sweep", in.sweep);
  cfg.Bind("truth.hysteresis", in.hysteresis);
  cfg.Bind("truth.creep", in.creep);
  cfg.Bind("truth.cvode", in.cvode);
  cfg.CheckAllConsumed();
  if (std::abs(in.pid.sample_time_s - in.plant.sample_time_s) > 1e-12 * in.plant.sample_time_s) {
    throw InputError("Violated constraint: pid.sample_time_s equals plant.sample_time_s", cfg.Where("pid.sample_time_s"),
                     ErrorValue(in.pid.sample_time_s));
  }
  return in;
}

std::unique_ptr<sim::Actuator> MakeTruthActuator(const StageInputs& in) {
  std::vector<std::unique_ptr<sim::Actuator>> el;
  el.push_back(std::make_unique<sim::PrandtlIshlinskiiHysteresis>(in.hysteresis));
  el.push_back(std::make_unique<sim::LogCreep>(in.creep));
  return std::make_unique<sim::ActuatorChain>(std::move(el));
}

void RunMain(const pipeline::CommonOptions& options, const std::string& shard_text) {
  StageInputs in = LoadInputs(options);
  const auto& cfg = in.config;
  const bool sharded = !shard_text.empty();
  const ShardSpec shard = sharded ? ParseShard(shard_text) : ShardSpec{};
  const int threads = options.Threads();
  const double ts = in.plant.sample_time_s;
  const double sensor = in.plant.sensor_um_per_v;

  // Models and Assumption 2.
  const sim::StateSpace gc = plants::RcPlantContinuous(in.plant);
  const sim::StateSpace gp = plants::RcPlantDiscrete(in.plant);
  const sim::StateSpace T = design::PidLoopStateSpace(gp, in.pid);
  double pid_radius = 0.0;
  for (const auto& p : sim::Poles(T)) pid_radius = std::max(pid_radius, std::abs(p));
  if (!(pid_radius < 1.0)) {
    throw InputError("Violated constraint: Assumption 2, the PID loop without RC is asymptotically stable "
                     "(closed-loop spectral radius < 1)",
                     cfg.Where("pid"), fmt::format("spectral radius {}", pid_radius));
  }

  // Every input check before any work (nothing is written on bad input).
  const int n_analysis = CheckedSamples(cfg, in.analysis.scan_hz, ts, "analysis.scan_hz");
  std::vector<int> n_track;
  for (double f : in.tracking.scan_hz) {
    const int n = CheckedSamples(cfg, f, ts, "tracking.scan_hz");
    n_track.push_back(n);
    try {
      in.rc.ValidateFor(n, ts);
    } catch (const InputError& e) {
      RethrowRc(e, cfg, "rc", "rc");
    }
  }
  try {
    in.rc.ValidateFor(n_analysis, ts);
  } catch (const InputError& e) {
    RethrowRc(e, cfg, "rc", "rc");
  }
  const int n_traj = CheckedSamples(cfg, in.tracking.trajectory_scan_hz, ts, "tracking.trajectory_scan_hz");
  const int n_m1 = CheckedSamples(cfg, in.m1_sweep.scan_hz, ts, "m1_sweep.scan_hz");
  if (in.m1_sweep.m1_max + in.rc.m2 >= n_m1) {
    throw InputError("Violated constraint: m1 + m2 < N (causal delay z^(m1+m2-N))", cfg.Where("m1_sweep.m1_max"),
                     fmt::format("m1_max + m2 = {}, N = {}", in.m1_sweep.m1_max + in.rc.m2, n_m1));
  }
  const std::vector<design::RcOptions> fig9_points = Fig9Points(in);
  const int n_fig9 = fig9_points.empty() ? 0 : CheckedSamples(cfg, in.fig9.scan_hz, ts, "fig9.scan_hz");
  Require(fig9_points.empty() || in.fig9.periods > in.tracking.error_periods, cfg.Where("fig9.periods"),
          in.fig9.periods, "periods > tracking.error_periods");
  for (const auto& p : fig9_points) {
    try {
      p.ValidateFor(n_fig9, ts);
    } catch (const InputError& e) {
      RethrowRc(e, cfg, "fig9", "fig9.cases");
    }
  }
  for (double fc : in.targets.table1_cutoff_hz) {
    Require(fc < 0.5 / ts, cfg.Where("calibration.targets.table1_cutoff_hz"), fc, "cutoff below Nyquist");
  }
  for (int m2 : in.targets.table1_m2) {
    Require(m2 < n_analysis, cfg.Where("calibration.targets.table1_m2"), m2, "m2 < N");
  }
  if (in.sweep.enabled) ValidateSweep(in);
  Require(!sharded || in.sweep.enabled, cfg.Where("sweep.enabled"), "false", "sweep.enabled with --shard");

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-rc", cfg.Resolved());

  if (sharded) {
    // One deterministic slice of the sweep only (spm-rc merge joins the slices).
    const long total = in.sweep.Points();
    Json sh = Json::object();
    sh["index"] = shard.index;
    sh["count"] = shard.count;
    sh["begin"] = total * shard.index / shard.count;
    sh["end"] = total * (shard.index + 1) / shard.count;
    sh["grid_points"] = total;
    results["shard"] = sh;
    const std::string csv = RunSweepRows(in, shard, threads, options.quiet);
    results["sweep"] = SweepSummary(csv);
    out.AddFile("sweep.csv", csv);
    out.Commit(results);
    return;
  }

  // --- Plant, PID (eq. (14)).
  results["plant_model"] = pipeline::ModelToJson(gp);
  {
    Json pl = Json::object();
    pl["order"] = in.plant.Order();
    pl["dc_gain_v_per_v"] = sim::DcGain(gp)(0, 0);
    pl["sensor_um_per_v"] = sensor;
    pl["continuous_poles_rad_per_s"] = pipeline::ComplexListToJson(sim::Poles(gc));
    pl["continuous_model"] = pipeline::ModelToJson(gc);
    results["plant"] = pl;
  }
  {
    Json pid = Json::object();
    pid["kp"] = in.pid.kp;
    pid["ki"] = in.pid.ki_per_s;
    pid["kd"] = in.pid.kd_s;
    pid["sample_time_s"] = ts;
    pid["formula"] = fmt::format(
        "G_c(z) = Kp + Ki Ts z/(z-1) + Kd (z-1)/(Ts z), Ts = {} s (eq. (14) with the sample time explicit: Ki in 1/s, "
        "Kd in s)",
        ts);
    pid["closed_loop_spectral_radius"] = pid_radius;
    results["pid"] = pid;
  }
  pipeline::Progress progress("spm-rc", "analysis and tracking", 6, options.quiet);
  long step = 0;

  // --- Crossovers (Fig. 8) and the phase curves.
  const Eigen::VectorXd omega = design::NyquistGrid(ts, in.analysis.grid_points);
  const auto cross = design::CrossoverVsM2(T, in.analysis.m2_max, omega);
  {
    Json cj = Json::array();
    pipeline::CsvTable csv{{"m2", "crossover_hz"}, {{}, {}}};
    for (size_t m = 0; m < cross.size(); ++m) {
      Json r = Json::object();
      r["m2"] = m;
      r["hz"] = cross[m].freq_hz ? Json(*cross[m].freq_hz) : Json(nullptr);
      r["boundary_deg"] = cross[m].boundary_deg;
      SetCrossoverKind(r, static_cast<int>(m), in.calibration, in.targets);
      cj.push_back(r);
      csv.columns[0].push_back(static_cast<double>(m));
      csv.columns[1].push_back(cross[m].freq_hz.value_or(NAN));
    }
    results["crossover_hz"] = cj;
    out.AddCsv("crossover_vs_m2.csv", csv);
    pipeline::CsvTable ph{{"freq_hz"}, {{}}};
    for (Eigen::Index i = 1; i < omega.size(); ++i) ph.columns[0].push_back(omega(i) / (2 * std::numbers::pi));
    for (int m2 = 0; m2 <= in.analysis.m2_max; m2 += in.analysis.phase_m2_step) {
      const Eigen::VectorXd phase = design::LeadPhaseDeg(T, m2, omega);
      ph.header.push_back(fmt::format("theta_m2_{}_deg", m2));
      ph.columns.push_back(ToStd(phase.tail(phase.size() - 1)));
    }
    out.AddCsv("phase_theta_t.csv", ph);
  }
  progress.Update(++step);

  // --- k_rc bounds (eqs. (9), (12)) over the pass band of Q (below rc.q_cutoff_hz, where
  // |Q| ~ 1 and eq. (6) applies; capped at the crossover of [rc].m2, beyond which eq. (10) fails).
  {
    const design::RcParameters par = design::MakeRcParameters(in.rc, n_analysis, ts);
    Json kb = KrcBoundJson(T, in.rc.m2, in.rc.q_cutoff_hz, omega, ts, in.analysis.gamma);
    kb["small_gain_with_q"] = BoundJson(design::KrcBoundSmallGain(T, par, omega));
    kb["krc"] = in.rc.krc;
    kb["krc_satisfies_eq9"] = in.rc.krc < kb["eq9"]["krc_max"].get<double>();
    results["krc_bound"] = kb;
    const design::SmallGainMargin sg = design::SmallGainMarginOver(T, par, omega);
    pipeline::CsvTable sgc{{"freq_hz", "margin"}, {{}, {}}};
    for (Eigen::Index i = 0; i < omega.size(); ++i) {
      sgc.columns[0].push_back(omega(i) / (2 * std::numbers::pi));
      sgc.columns[1].push_back(sg.margin(i));
    }
    out.AddCsv("small_gain_margin.csv", sgc);
  }

  // --- Calibration facts and Table 1 (exact and small-gain stability).
  const plants::RcPlantFacts facts = plants::EvaluateRcPlantFacts(in.plant, in.pid, in.targets, in.calibration, true);
  {
    results["calibration"] = CalibrationTable(facts, in.targets, in.calibration);
    Json rows = Json::array();
    size_t cell = 0;
    for (int m2 : in.targets.table1_m2) {
      for (double fc : in.targets.table1_cutoff_hz) {
        Json r = Json::object();
        r["cell"] = fmt::format("m2={} fc={}", m2, HzLabel(fc));
        r["m2"] = m2;
        r["cutoff_hz"] = fc;
        r["small_gain_stable"] = facts.table1_margin[cell] > 0.0;
        r["exact_stable"] = facts.table1_exact_stable[cell] == 1;
        r["spectral_radius"] = facts.table1_spectral_radius[cell];
        r["small_gain_margin"] = facts.table1_margin[cell];
        r["exact_stable_flag"] = facts.table1_exact_stable[cell];
        r["small_gain_stable_flag"] = facts.table1_margin[cell] > 0.0 ? 1 : 0;
        r["paper_stable_flag"] = in.targets.table1_stable[cell];
        SetFactKind(r, in.calibration, "table1_stable");
        rows.push_back(r);
        ++cell;
      }
    }
    Json st = Json::object();
    st["krc"] = in.targets.table1_krc;
    st["samples_per_period"] = n_analysis;
    st["table"] = rows;
    st["exact_matches"] = facts.table1_exact_matches;
    st["small_gain_matches"] = facts.table1_small_gain_matches;
    results["stability"] = st;
  }
  progress.Update(++step);

  // --- Tracking (Table 2, Fig. 12): linear and truth, three controllers, each scan rate.
  const std::vector<Controller> ctrls = Controllers(in.rc);
  const auto actuator = MakeTruthActuator(in);
  std::vector<TrackingCase> cases;
  for (size_t s = 0; s < in.tracking.scan_hz.size(); ++s) {
    const double f = in.tracking.scan_hz[s];
    const Eigen::VectorXd r = design::PrefilteredTriangle(in.tracking.amplitude_um / sensor, f, ts,
                                                          in.tracking.periods, in.tracking.prefilter_cutoff_hz);
    for (bool truth : {false, true}) {
      if (truth && !in.tracking.truth) continue;
      for (const auto& c : ctrls) cases.push_back(TrackingCase{&c, f, truth, n_track[s], in.tracking.periods, r, {}, {}});
    }
  }
  // The trajectory file's runs (truth, 200 periods at 25 Hz).
  std::vector<TrackingCase> traj;
  if (in.tracking.trajectory_periods > 0) {
    const Eigen::VectorXd r =
        design::PrefilteredTriangle(in.tracking.amplitude_um / sensor, in.tracking.trajectory_scan_hz, ts,
                                    in.tracking.trajectory_periods, in.tracking.prefilter_cutoff_hz);
    for (const auto& c : ctrls) {
      traj.push_back(TrackingCase{&c, in.tracking.trajectory_scan_hz, true, n_traj, in.tracking.trajectory_periods, r,
                                  {}, {}});
    }
  }
  // Fig. 13: the offset scan (truth plant, tracking.periods at the trajectory scan rate).
  std::vector<TrackingCase> offset;
  if (in.tracking.offset_um != 0.0 && in.tracking.truth) {
    const Eigen::VectorXd r = design::PrefilteredTriangle(
        in.tracking.amplitude_um / sensor, in.tracking.trajectory_scan_hz, ts, in.tracking.periods,
        in.tracking.prefilter_cutoff_hz, in.tracking.offset_um / sensor);
    for (const auto& c : ctrls) {
      offset.push_back(TrackingCase{&c, in.tracking.trajectory_scan_hz, true, n_traj, in.tracking.periods, r, {}, {}});
    }
  }
  {
    std::vector<TrackingCase*> all;
    for (auto& c : traj) all.push_back(&c);  // longest first
    for (auto& c : offset) all.push_back(&c);
    for (auto& c : cases) all.push_back(&c);
    pipeline::Progress tp("spm-rc", "tracking simulations", static_cast<long>(all.size()), options.quiet);
    std::mutex mu;
    std::atomic<long> done{0};
    sim::ParallelFor(static_cast<long>(all.size()), threads, [&](long i) {
      RunCase(in, gp, gc, *actuator, *all[static_cast<size_t>(i)]);
      const long d = ++done;
      std::lock_guard<std::mutex> lock(mu);
      tp.Update(d);
    });
    tp.Finish();
  }
  {
    Json rows = Json::array();
    pipeline::CsvTable conv{{"cycle"}, {{}}};
    for (int k = 0; k < in.tracking.periods; ++k) conv.columns[0].push_back(k + 1);
    for (const auto& c : cases) {
      const design::TrackingErrors e = design::LastPeriodsErrors(c.y, c.r, c.n, in.tracking.error_periods);
      Json r = Json::object();
      const std::string plant = c.truth ? "truth" : "linear";
      r["case"] = fmt::format("{} {} Hz {}", c.controller->name, HzLabel(c.scan_hz), plant);
      r["controller"] = c.controller->name;
      r["scan_hz"] = c.scan_hz;
      r["plant"] = plant;
      r["e_max_pct"] = e.e_max_pct;
      r["e_rms_pct"] = e.e_rms_pct;
      r["max_abs_error_um"] = e.max_abs_error * sensor;
      pipeline::SetKind(r, pipeline::ValueKind::kDerived);  // Table 2 is held out of every calibration
      rows.push_back(r);
      // Convergence: max |e| per cycle in % of the reference range 2 A.
      const Eigen::MatrixXd pc = design::ErrorPerCycle(c.y, c.r, c.n);
      conv.header.push_back(fmt::format("{}_{}hz_{}_max_error_pct", c.controller->label, HzLabel(c.scan_hz), plant));
      std::vector<double> col;
      for (Eigen::Index k = 0; k < pc.rows(); ++k) {
        col.push_back(100.0 * pc(k, 2) * sensor / (2.0 * in.tracking.amplitude_um));
      }
      conv.columns.push_back(col);
    }
    Json tr = Json::object();
    tr["amplitude_um"] = in.tracking.amplitude_um;
    tr["error_periods"] = in.tracking.error_periods;
    tr["periods"] = in.tracking.periods;
    tr["table"] = rows;
    tr["reductions"] = ReductionTable(cases, in.tracking.truth, in.tracking.error_periods);
    tr["error_per_cycle_csv"] = "tracking_error_per_cycle.csv";
    results["tracking"] = tr;
    out.AddCsv("tracking_error_per_cycle.csv", conv);
    // Fig. 12: error over time per scan rate (truth when simulated, else linear).
    for (double f : in.tracking.scan_hz) {
      const bool truth = in.tracking.truth;
      pipeline::CsvTable fig{{"t_s", "x_ref_um"}, {{}, {}}};
      bool first = true;
      for (const auto& c : cases) {
        if (c.scan_hz != f || c.truth != truth) continue;
        if (first) {
          for (Eigen::Index k = 0; k < c.r.size(); ++k) {
            fig.columns[0].push_back(static_cast<double>(k) * ts);
            fig.columns[1].push_back(c.r(k) * sensor);
          }
          first = false;
        }
        fig.header.push_back("e_" + c.controller->label + "_um");
        fig.columns.push_back(ToStd((c.r - c.y) * sensor));
      }
      out.AddCsv(fmt::format("tracking_errors_{}hz.csv", HzLabel(f)), fig);
    }
  }
  if (!offset.empty()) {
    pipeline::CsvTable t{{"t_s", "x_ref_um", "x_pid_um", "x_rc_um", "x_rc_leads_um"}, {{}, {}, {}, {}, {}}};
    const Eigen::VectorXd& r = offset[0].r;
    for (Eigen::Index k = 0; k < r.size(); ++k) {
      t.columns[0].push_back(static_cast<double>(k) * ts);
      t.columns[1].push_back(r(k) * sensor);
    }
    for (size_t i = 0; i < 3; ++i) t.columns[2 + i] = ToStd(offset[i].y * sensor);
    const std::string name = fmt::format("tracking_offset_{}hz.csv", HzLabel(in.tracking.trajectory_scan_hz));
    out.AddCsv(name, t);
    Json oj = Json::object();
    oj["csv"] = name;
    oj["offset_um"] = in.tracking.offset_um;
    oj["scan_hz"] = in.tracking.trajectory_scan_hz;
    oj["plant"] = "truth";
    Json rows = Json::array();
    for (const auto& c : offset) {
      const design::TrackingErrors e = design::LastPeriodsErrors(c.y, c.r, c.n, in.tracking.error_periods);
      Json r2 = Json::object();
      r2["controller"] = c.controller->name;
      r2["e_max_pct"] = e.e_max_pct;
      r2["e_rms_pct"] = e.e_rms_pct;
      rows.push_back(r2);
    }
    oj["table"] = rows;
    results["offset_scan"] = oj;
  }
  if (!traj.empty()) {
    pipeline::CsvTable t{{"t_s", "x_ref_um", "x_pid_um", "x_rc_um", "x_rc_leads_um"}, {{}, {}, {}, {}, {}}};
    const Eigen::VectorXd& r = traj[0].r;
    for (Eigen::Index k = 0; k < r.size(); ++k) {
      t.columns[0].push_back(static_cast<double>(k) * ts);
      t.columns[1].push_back(r(k) * sensor);
    }
    for (size_t i = 0; i < 3; ++i) t.columns[2 + i] = ToStd(traj[i].y * sensor);
    const std::string name = fmt::format("tracking_trajectories_{}hz.csv", HzLabel(in.tracking.trajectory_scan_hz));
    out.AddCsv(name, t);
    Json tj = Json::object();
    tj["csv"] = name;
    tj["periods"] = in.tracking.trajectory_periods;
    tj["samples_per_period"] = n_traj;
    tj["plant"] = "truth";
    Json errs = Json::array();
    for (const auto& c : traj) {
      const design::TrackingErrors e = design::LastPeriodsErrors(c.y, c.r, c.n, in.tracking.error_periods);
      Json r2 = Json::object();
      r2["controller"] = c.controller->name;
      r2["e_max_pct"] = e.e_max_pct;
      r2["e_rms_pct"] = e.e_rms_pct;
      r2["cvode_steps"] = c.truth_result.cvode_steps;
      errs.push_back(r2);
    }
    tj["last_periods_errors"] = errs;
    results["trajectories"] = tj;
  }
  progress.Update(++step);

  // --- m1 sweep (Fig. 10) on the linear model.
  {
    std::vector<design::RcOptions> points;
    for (int m1 = 0; m1 <= in.m1_sweep.m1_max; ++m1) {
      design::RcOptions p = in.rc;
      p.m1 = m1;
      points.push_back(p);
    }
    const Eigen::VectorXd r = design::PrefilteredTriangle(in.tracking.amplitude_um / sensor, in.m1_sweep.scan_hz, ts,
                                                          in.m1_sweep.periods, in.tracking.prefilter_cutoff_hz);
    design::RcSweepOptions so;
    so.error_periods = in.tracking.error_periods;
    so.threads = threads;
    const auto res = design::SweepRcLoops(gp, in.pid, r, n_m1, points, so);
    double worst = 0.0;
    for (const auto& x : res) worst = std::max(worst, x.diverged ? 0.0 : x.e_max_pct);
    Json rows = Json::array();
    pipeline::CsvTable csv{{"m1", "e_max_pct", "e_max_normalized"}, {{}, {}, {}}};
    int best = -1;
    for (size_t i = 0; i < res.size(); ++i) {
      Json r2 = Json::object();
      r2["m1"] = static_cast<int>(i);
      r2["e_max_pct"] = res[i].e_max_pct;
      r2["e_max_normalized"] = worst > 0.0 ? res[i].e_max_pct / worst : NAN;
      r2["diverged"] = res[i].diverged;
      pipeline::SetKind(r2, pipeline::ValueKind::kDerived);
      rows.push_back(r2);
      csv.columns[0].push_back(static_cast<double>(i));
      csv.columns[1].push_back(res[i].e_max_pct);
      csv.columns[2].push_back(worst > 0.0 ? res[i].e_max_pct / worst : NAN);
      if (!res[i].diverged && (best < 0 || res[i].e_max_pct < res[static_cast<size_t>(best)].e_max_pct)) {
        best = static_cast<int>(i);
      }
    }
    results["m1_sweep"] = rows;
    results["m1_best"] = best;
    Json optimum = {{"m1", best}};
    results["m1_optimum"] = {{"m1_best", pipeline::SetKind(optimum, pipeline::ValueKind::kDerived)}};
    out.AddCsv("m1_sweep.csv", csv);
  }
  if (!fig9_points.empty()) results["fig9"] = Fig9Table(in, gp, T, omega, fig9_points, n_fig9, threads);
  progress.Update(++step);

  // --- The grid sweep.
  if (in.sweep.enabled) {
    const std::string csv = RunSweepRows(in, ShardSpec{}, threads, options.quiet);
    results["sweep"] = SweepSummary(csv);
    out.AddFile("sweep.csv", csv);
  } else {
    Json sw = Json::object();
    sw["enabled"] = false;
    sw["points"] = 0;
    sw["csv"] = nullptr;
    results["sweep"] = sw;
  }
  progress.Update(++step);
  progress.Finish();
  out.Commit(results);
}

void RunCalibrate(const pipeline::CommonOptions& options) {
  StageInputs in = LoadInputs(options);
  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-rc calibrate", in.config.Resolved());
  if (!options.quiet) {
    std::fprintf(stderr, "spm-rc: calibrate, up to %d evaluations (a few minutes)\n", in.calibration.max_evaluations);
  }
  const plants::RcPlantCalibration cal =
      plants::CalibrateRcPlant(in.calibration_start.value_or(in.plant), in.pid, in.targets, in.calibration);
  Json c = Json::object();
  c["nlopt_status"] = cal.nlopt_status;
  c["nlopt_status_name"] = cal.nlopt_status_name;
  c["evaluations"] = cal.evaluations;
  c["objective_start"] = cal.objective_start;
  c["objective"] = cal.objective;
  c.update(CalibrationTable(cal.facts, in.targets, in.calibration));
  c["plant"] = pipeline::OptionsToJson(cal.plant);
  c["plant_toml"] = PlantToml(cal.plant);
  results["calibration"] = c;
  if (in.calibration_start) results["plant_check"] = PlantCheck(in.plant, cal.plant);
  out.AddFile("calibrated_plant.toml", PlantToml(cal.plant));
  out.Commit(results);
}

}  // namespace spm::rc_stage
