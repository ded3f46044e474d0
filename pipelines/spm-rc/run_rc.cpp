// spm-rc (no subcommand) and `spm-rc calibrate`: the input checks and the order of the sections;
// the sections themselves are built by rc_analysis_results.cpp and rc_tracking_results.cpp, the
// sweep by sweep.cpp.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rc_controllers.h"
#include "rc_results.h"
#include "rc_stage.h"
#include "spm/pipeline/calibration_table_json.h"
#include "spm/pipeline/fields.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/value_kind.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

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

/// rc.ValidateFor(n, ts), its errors naming the keys of `section` (RethrowRc).
void ValidateRcFor(const pipeline::Config& cfg, const design::RcOptions& rc, int n, double ts,
                   const std::string& section, const std::string& fallback_key) {
  try {
    rc.ValidateFor(n, ts);
  } catch (const InputError& e) {
    RethrowRc(e, cfg, section, fallback_key);
  }
}

/// design::SamplesPerPeriod(f, ts), its error naming the config key.
int CheckedSamples(const pipeline::Config& cfg, double f, double ts, const std::string& key) {
  try {
    return design::SamplesPerPeriod(f, ts);
  } catch (const InputError& e) {
    throw e.WithWhere(cfg.Where(key));
  }
}

/// Every input check of a main run before any work (nothing is written on bad input): the scan
/// rates, [rc] at each N, the m1 sweep's and the [fig9] cases' leads, Table 1's cells, the sweep.
/// Returns the samples per period. Throws InputError naming the config key.
SampleCounts CheckMainInputs(const StageInputs& in, bool sharded) {
  const auto& cfg = in.config;
  const double ts = in.plant.sample_time_s;
  SampleCounts n;
  n.analysis = CheckedSamples(cfg, in.analysis.scan_hz, ts, "analysis.scan_hz");
  for (double f : in.tracking.scan_hz) {
    n.tracking.push_back(CheckedSamples(cfg, f, ts, "tracking.scan_hz"));
    ValidateRcFor(cfg, in.rc, n.tracking.back(), ts, "rc", "rc");
  }
  ValidateRcFor(cfg, in.rc, n.analysis, ts, "rc", "rc");
  n.trajectory = CheckedSamples(cfg, in.tracking.trajectory_scan_hz, ts, "tracking.trajectory_scan_hz");
  n.m1_sweep = CheckedSamples(cfg, in.m1_sweep.scan_hz, ts, "m1_sweep.scan_hz");
  design::RequireLeadsWithinPeriod(in.m1_sweep.m1_max, in.rc.m2, n.m1_sweep, cfg.Where("m1_sweep.m1_max"));
  const std::vector<design::RcOptions> fig9_points = Fig9Points(in);
  n.fig9 = fig9_points.empty() ? 0 : CheckedSamples(cfg, in.fig9.scan_hz, ts, "fig9.scan_hz");
  Require(fig9_points.empty() || in.fig9.periods > in.tracking.error_periods, cfg.Where("fig9.periods"),
          in.fig9.periods, "periods > tracking.error_periods");
  for (const auto& p : fig9_points) ValidateRcFor(cfg, p, n.fig9, ts, "fig9", "fig9.cases");
  for (double fc : in.targets.table1_cutoff_hz) {
    Require(fc < 0.5 / ts, cfg.Where("calibration.targets.table1_cutoff_hz"), fc, "cutoff below Nyquist");
  }
  for (int m2 : in.targets.table1_m2) {
    design::RequireLeadsWithinPeriod(0, m2, n.analysis, cfg.Where("calibration.targets.table1_m2"));
  }
  if (in.sweep.enabled) ValidateSweep(in);
  Require(!sharded || in.sweep.enabled, cfg.Where("sweep.enabled"), "false", "sweep.enabled with --shard");
  return n;
}

/// A --shard run: one deterministic slice of the sweep only ("shard", "sweep"; spm-rc merge
/// joins the slices).
void AddShardResults(const StageInputs& in, const sim::StateSpace& gp, const ShardSpec& shard, int threads, bool quiet, Json& results,
                     pipeline::OutputDir& out) {
  const long total = in.sweep.Points();
  Json sh = Json::object();
  sh["index"] = shard.index;
  sh["count"] = shard.count;
  sh["begin"] = total * shard.index / shard.count;
  sh["end"] = total * (shard.index + 1) / shard.count;
  sh["grid_points"] = total;
  results["shard"] = sh;
  const std::string csv = RunSweepRows(in, gp, shard, threads, quiet);
  results["sweep"] = SweepSummary(csv);
  out.AddFile("sweep.csv", csv);
}

/// "sweep": the whole grid (sweep.csv) or, disabled, {enabled: false, points: 0, csv: null}.
Json SweepResults(const StageInputs& in, const sim::StateSpace& gp, int threads, bool quiet, pipeline::OutputDir& out) {
  if (!in.sweep.enabled) return {{"enabled", false}, {"points", 0}, {"csv", nullptr}};
  const std::string csv = RunSweepRows(in, gp, ShardSpec{}, threads, quiet);
  out.AddFile("sweep.csv", csv);
  return SweepSummary(csv);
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
    rows.push_back(pipeline::WrittenParameterCheck(names[i], w[i], c[i]));
  }
  return rows;
}

// The surrogate's G(s) keys of [plant] beside plant.model_file: a model file replaces the
// surrogate's G(s) as the design model, so its keys together with the file are ambiguous, unless
// truth.surrogate says that they are the truth; truth.surrogate needs them written (the truth is
// stated, not the defaults of RcPlantOptions). Throws InputError naming the key.
void CheckSurrogateKeys(const pipeline::Config& cfg, const StageInputs& in) {
  for (const char* key : {"dc_gain", "delay_s", "pade_order", "pole_freq_hz", "pole_zeta", "zero_freq_hz",
                          "zero_zeta"}) {
    const std::string k = std::string("plant.") + key;
    if (in.truth_model.surrogate) {
      Require(cfg.HasKey(k), cfg.Where("truth.surrogate"), k, "the surrogate's [plant] keys written for truth.surrogate");
    } else if (!in.given.file.model_file.empty()) {
      Require(!cfg.HasKey(k), cfg.Where(k), key,
              "either the surrogate's [plant] keys or plant.model_file, not both (or truth.surrogate = true: they are "
              "the truth)");
    }
  }
}

}  // namespace

StageInputs LoadInputs(const pipeline::CommonOptions& options) {
  StageInputs in{options.LoadConfig()};
  auto& cfg = in.config;
  cfg.AllowFreeform("paper");
  cfg.AllowFreeform("study");
  cfg.Bind("plant", in.plant);
  cfg.Bind("plant", in.given);
  cfg.Bind("truth", in.truth_model);
  CheckSurrogateKeys(cfg, in);
  cfg.Bind("pid", in.pid);
  cfg.Bind("pid", in.pid_design);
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
  if (cfg.HasSection("experiment")) {
    ExperimentInputs& e = in.experiment.emplace();
    cfg.Bind("experiment", e.grid);
    cfg.Bind("experiment.sine", e.sine);
    cfg.Bind("experiment.estimate", e.estimate);
  }
  cfg.Bind("margins", in.margins);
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
  const bool sharded = !shard_text.empty();
  const ShardSpec shard = sharded ? ParseShard(shard_text) : ShardSpec{};
  const int threads = options.Threads();
  const RcModels models = MakeRcModels(in);  // the PID design (pid.design) and Assumption 2 first
  const SampleCounts n = CheckMainInputs(in, sharded);
  const Json margins = sharded ? Json() : MarginsResults(in, models, n.analysis);  // may refuse input

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-rc", in.config.Resolved());
  if (sharded) {
    AddShardResults(in, models.gp, shard, threads, options.quiet, results, out);
    out.Commit(results);
    return;
  }
  results["plant_model"] = pipeline::ModelToJson(models.gp);
  results["plant"] = PlantResults(in, models);
  results["pid"] = PidResults(in, models);
  results["margins"] = margins;
  pipeline::Progress progress("spm-rc", "analysis and tracking", 6, options.quiet);
  long step = 0;

  const Eigen::VectorXd omega = design::NyquistGrid(in.plant.sample_time_s, in.analysis.grid_points);
  results["crossover_hz"] = CrossoverResults(in, models, omega, out);
  progress.Update(++step);
  results["krc_bound"] = KrcBoundResults(in, models, omega, n.analysis, out);
  // The facts of the design model (Table 1); [plant] holds the calibrated surrogate without a
  // model file or with truth.surrogate, and the calibration table is the surrogate's.
  const bool surrogate_plant = !models.given || in.truth_model.surrogate;
  const plants::RcPlantFacts facts =
      models.given ? plants::EvaluateRcModelFacts(models.gp, in.pid, in.targets, in.calibration, true, threads)
                   : plants::EvaluateRcPlantFacts(in.plant, in.pid, in.targets, in.calibration, true, threads);
  if (surrogate_plant) {
    results["calibration"] = CalibrationTable(
        models.given ? plants::EvaluateRcPlantFacts(in.plant, in.pid, in.targets, in.calibration, true, threads)
                     : facts,
        in.targets, in.calibration);
  }
  results["stability"] = StabilityResults(in, facts, n.analysis, surrogate_plant);
  progress.Update(++step);

  AddTrackingResults(in, models, n, threads, options.quiet, results, out);
  progress.Update(++step);

  AddM1SweepResults(in, models, n.m1_sweep, threads, results, out);
  const std::vector<design::RcOptions> fig9_points = Fig9Points(in);
  if (!fig9_points.empty()) results["fig9"] = Fig9Table(in, models, omega, fig9_points, n.fig9, threads);
  progress.Update(++step);

  results["sweep"] = SweepResults(in, models.gp, threads, options.quiet, out);
  progress.Update(++step);
  progress.Finish();
  results["controllers"] = WriteRcControllers(in, models, n, options.config_path, out);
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
      plants::CalibrateRcPlant(in.calibration_start.value_or(in.plant), in.pid, in.targets, in.calibration,
                               options.Threads());
  Json c = Json::object();
  c["nlopt_status"] = cal.solver.native_code;
  c["nlopt_status_name"] = cal.solver.native_name;
  c["solver"] = pipeline::SolverReportToJson(cal.solver);
  c["evaluations"] = cal.evaluations;
  c["objective_start"] = cal.objective_start;
  c["objective"] = cal.objective;
  c.update(CalibrationTable(cal.facts, in.targets, in.calibration));
  c["plant"] = pipeline::OptionsToJson(cal.plant);
  c["plant_toml"] = pipeline::OptionsToToml("plant", cal.plant);
  results["calibration"] = c;
  if (in.calibration_start) results["plant_check"] = PlantCheck(in.plant, cal.plant);
  out.AddFile("calibrated_plant.toml", pipeline::OptionsToToml("plant", cal.plant));
  out.Commit(results);
}

}  // namespace spm::rc_stage
