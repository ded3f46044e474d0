// spm-rc tracking sections: Table 2 and the Sec. 5 reductions, Fig. 12 (error over time), Fig. 13
// (the offset scan) and the trajectory file for spm-image (Fig. 14). The simulations are
// libdesign's (linear loop) and libplants' (truth loop); this file lays them out.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>

#include "rc_results.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/design/repetitive/tracking_error.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/parallel.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

std::vector<double> ToStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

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

/// One tracking simulation (linear or truth): its inputs, and y (and the CVODE run) once run.
struct TrackingCase {
  Controller controller;
  double scan_hz;
  bool truth;
  int n;
  int periods;
  Eigen::VectorXd r;  // sensor V
  Eigen::VectorXd y;  // sensor V
  plants::TruthLoopResult truth_result;
};

/// The simulations of the tracking sections, by section.
struct TrackingRuns {
  std::vector<TrackingCase> table;         ///< Table 2 / Fig. 12: scan rate x plant x controller
  std::vector<TrackingCase> trajectories;  ///< the trajectory file (truth, trajectory_periods)
  std::vector<TrackingCase> offset;        ///< Fig. 13 (truth, offset reference)
};

/// The [tracking] triangle at scan_hz over `periods` periods (sensor V), shifted by offset_um.
Eigen::VectorXd TrackingReference(const StageInputs& in, double scan_hz, int periods, double offset_um = 0.0) {
  const double sensor = in.plant.sensor_um_per_v;
  return design::PrefilteredTriangle(in.tracking.amplitude_um / sensor, scan_hz, in.plant.sample_time_s, periods,
                                     in.tracking.prefilter_cutoff_hz, offset_um / sensor);
}

/// The cases of every tracking section, not yet run.
/// truth_plant: a truth plant exists (else the truth rows, the offset scan are skipped and the
/// trajectories run on the linear design model).
TrackingRuns MakeTrackingRuns(const StageInputs& in, const SampleCounts& n, bool truth_plant) {
  const std::vector<Controller> ctrls = Controllers(in.rc);
  const TrackingSpec& t = in.tracking;
  TrackingRuns runs;
  for (size_t s = 0; s < t.scan_hz.size(); ++s) {
    const Eigen::VectorXd r = TrackingReference(in, t.scan_hz[s], t.periods);
    for (bool truth : {false, true}) {
      if (truth && !(t.truth && truth_plant)) continue;
      for (const auto& c : ctrls) runs.table.push_back(TrackingCase{c, t.scan_hz[s], truth, n.tracking[s], t.periods, r, {}, {}});
    }
  }
  if (t.trajectory_periods > 0) {
    const Eigen::VectorXd r = TrackingReference(in, t.trajectory_scan_hz, t.trajectory_periods);
    for (const auto& c : ctrls) {
      runs.trajectories.push_back(TrackingCase{c, t.trajectory_scan_hz, truth_plant, n.trajectory, t.trajectory_periods, r, {}, {}});
    }
  }
  if (t.offset_um != 0.0 && t.truth && truth_plant) {
    const Eigen::VectorXd r = TrackingReference(in, t.trajectory_scan_hz, t.periods, t.offset_um);
    for (const auto& c : ctrls) runs.offset.push_back(TrackingCase{c, t.trajectory_scan_hz, true, n.trajectory, t.periods, r, {}, {}});
  }
  return runs;
}

/// Runs c on the linear plant or (c.truth) on the truth plant with the actuator chain.
/// Throws NumericalError when CVODE fails.
void RunCase(const StageInputs& in, const RcModels& m, const sim::Actuator& act, TrackingCase& c) {
  const design::RcOptions* rc = c.controller.has_rc ? &c.controller.rc : nullptr;
  if (c.truth) {
    c.truth_result = plants::SimulateTruthLoop(m.gc, &act, in.cvode, in.truth_model.integrator, in.pid, rc, c.n, c.r);
    c.y = c.truth_result.trajectory.y;
    if (c.truth_result.status != sim::SimulationStatus::kSuccess) {
      throw NumericalError("CVODE failed on the truth plant",
                           fmt::format("{} at {} Hz", c.controller.name, HzLabel(c.scan_hz)),
                           c.truth_result.solver_flag_name);
    }
  } else {
    c.y = rc ? design::SimulateRcLoop(m.gp, in.pid, *rc, c.n, c.r).y : design::SimulatePidLoop(m.gp, in.pid, c.r).y;
  }
}

/// Runs every case of runs (longest first) on `threads` workers.
void RunTrackingCases(const StageInputs& in, const RcModels& m, int threads, bool quiet, TrackingRuns& runs) {
  const auto actuator = MakeTruthActuator(in);
  std::vector<TrackingCase*> all;
  for (auto& c : runs.trajectories) all.push_back(&c);  // longest first
  for (auto& c : runs.offset) all.push_back(&c);
  for (auto& c : runs.table) all.push_back(&c);
  pipeline::Progress tp("spm-rc", "tracking simulations", static_cast<long>(all.size()), quiet);
  std::mutex mu;
  std::atomic<long> done{0};
  sim::ParallelFor(static_cast<long>(all.size()), threads, [&](long i) {
    RunCase(in, m, *actuator, *all[static_cast<size_t>(i)]);
    const long d = ++done;
    std::lock_guard<std::mutex> lock(mu);
    tp.Update(d);
  });
  tp.Finish();
}

// The reductions of e_max that Sec. 5 states, from the Table 2 cases of one plant (truth when it
// was simulated): per scan rate, RC against PID, RC + leads against RC and against PID
// (design::ErrorReductionPct). Rows derived; labels "RC vs PID 5 Hz" and so on.
Json ReductionTable(const std::vector<TrackingCase>& cases, bool truth, int error_periods) {
  std::map<std::pair<double, std::string>, double> e_max;
  std::vector<double> rates;
  for (const auto& c : cases) {
    if (c.truth != truth) continue;
    e_max[{c.scan_hz, c.controller.name}] = design::LastPeriodsErrors(c.y, c.r, c.n, error_periods).e_max_pct;
    if (std::find(rates.begin(), rates.end(), c.scan_hz) == rates.end()) rates.push_back(c.scan_hz);
  }
  const std::pair<const char*, const char*> pairs[] = {{"RC", "PID"}, {"RC+leads", "RC"}, {"RC+leads", "PID"}};
  Json rows = Json::array();
  for (double f : rates) {
    for (const auto& [after, before] : pairs) {
      Json row = {{"pair", fmt::format("{} vs {} {} Hz", after, before, HzLabel(f))},
                  {"scan_hz", f},
                  {"reduction_pct", design::ErrorReductionPct(e_max.at({f, before}), e_max.at({f, after}))}};
      rows.push_back(pipeline::SetKind(row, pipeline::ValueKind::kDerived));
    }
  }
  return {{"plant", truth ? "truth" : "linear"}, {"table", rows}};
}

/// Table 2 rows (derived: Table 2 is held out of every calibration).
Json Table2Rows(const StageInputs& in, const std::vector<TrackingCase>& cases) {
  Json rows = Json::array();
  for (const auto& c : cases) {
    const design::TrackingErrors e = design::LastPeriodsErrors(c.y, c.r, c.n, in.tracking.error_periods);
    const std::string plant = c.truth ? "truth" : "linear";
    Json r = Json::object();
    r["case"] = fmt::format("{} {} Hz {}", c.controller.name, HzLabel(c.scan_hz), plant);
    r["controller"] = c.controller.name;
    r["scan_hz"] = c.scan_hz;
    r["plant"] = plant;
    r["e_max_pct"] = e.e_max_pct;
    r["e_rms_pct"] = e.e_rms_pct;
    r["max_abs_error_um"] = e.max_abs_error * in.plant.sensor_um_per_v;
    rows.push_back(pipeline::SetKind(r, pipeline::ValueKind::kDerived));
  }
  return rows;
}

/// Convergence: max |e| per cycle of each case in % of the reference range 2 A.
pipeline::CsvTable ErrorPerCycleCsv(const StageInputs& in, const std::vector<TrackingCase>& cases) {
  const double sensor = in.plant.sensor_um_per_v;
  pipeline::CsvTable conv{{"cycle"}, {{}}};
  for (int k = 0; k < in.tracking.periods; ++k) conv.columns[0].push_back(k + 1);
  for (const auto& c : cases) {
    const Eigen::MatrixXd pc = design::ErrorPerCycle(c.y, c.r, c.n);
    const std::string plant = c.truth ? "truth" : "linear";
    conv.header.push_back(fmt::format("{}_{}hz_{}_max_error_pct", c.controller.label, HzLabel(c.scan_hz), plant));
    conv.columns.push_back(design::CycleMaxErrorPctOfRange(pc, sensor, 2.0 * in.tracking.amplitude_um));
  }
  return conv;
}

/// t_s and x_ref_um of the reference r (sensor V), the first two columns of the time CSVs.
pipeline::CsvTable TimeAndReference(const Eigen::VectorXd& r, double ts, double sensor) {
  pipeline::CsvTable t{{"t_s", "x_ref_um"}, {{}, {}}};
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    t.columns[0].push_back(static_cast<double>(k) * ts);
    t.columns[1].push_back(r(k) * sensor);
  }
  return t;
}

/// Fig. 12: the error over time of each controller per scan rate (truth when simulated, else
/// linear), tracking_errors_<f>hz.csv.
void AddFig12Csvs(const StageInputs& in, const std::vector<TrackingCase>& cases, bool truth, pipeline::OutputDir& out) {
  const double sensor = in.plant.sensor_um_per_v;
  for (double f : in.tracking.scan_hz) {
    pipeline::CsvTable fig{{"t_s", "x_ref_um"}, {{}, {}}};
    bool first = true;
    for (const auto& c : cases) {
      if (c.scan_hz != f || c.truth != truth) continue;
      if (first) fig = TimeAndReference(c.r, in.plant.sample_time_s, sensor);
      first = false;
      fig.header.push_back("e_" + c.controller.label + "_um");
      fig.columns.push_back(ToStd((c.r - c.y) * sensor));
    }
    out.AddCsv(fmt::format("tracking_errors_{}hz.csv", HzLabel(f)), fig);
  }
}

/// The positions of the three controllers over the reference of cases[0]: t_s, x_ref_um,
/// x_pid_um, x_rc_um, x_rc_leads_um (the file spm-image afm reads).
pipeline::CsvTable PositionsCsv(const StageInputs& in, const std::vector<TrackingCase>& cases) {
  const double sensor = in.plant.sensor_um_per_v;
  pipeline::CsvTable t = TimeAndReference(cases[0].r, in.plant.sample_time_s, sensor);
  for (const auto& c : cases) {
    t.header.push_back("x_" + c.controller.label + "_um");
    t.columns.push_back(ToStd(c.y * sensor));
  }
  return t;
}

/// e_max, e_rms of the last tracking.error_periods periods per controller (and, with_steps and
/// truth.integrator = "cvode", the CVODE steps).
Json LastPeriodsRows(const StageInputs& in, const std::vector<TrackingCase>& cases, bool with_steps) {
  Json rows = Json::array();
  for (const auto& c : cases) {
    const design::TrackingErrors e = design::LastPeriodsErrors(c.y, c.r, c.n, in.tracking.error_periods);
    Json r = Json::object();
    r["controller"] = c.controller.name;
    r["e_max_pct"] = e.e_max_pct;
    r["e_rms_pct"] = e.e_rms_pct;
    if (with_steps && in.truth_model.integrator == sim::ContinuousIntegrator::kCvode) {
      r["cvode_steps"] = c.truth_result.cvode_steps;
    }
    rows.push_back(r);
  }
  return rows;
}

/// "tracking": Table 2, the reductions and the per-cycle CSV; the Fig. 12 CSVs.
/// truth: the table has truth rows (tracking.truth and a truth plant).
Json TrackingSection(const StageInputs& in, const std::vector<TrackingCase>& cases, bool truth,
                     pipeline::OutputDir& out) {
  Json tr = Json::object();
  tr["amplitude_um"] = in.tracking.amplitude_um;
  tr["error_periods"] = in.tracking.error_periods;
  tr["periods"] = in.tracking.periods;
  tr["table"] = Table2Rows(in, cases);
  tr["reductions"] = ReductionTable(cases, truth, in.tracking.error_periods);
  tr["error_per_cycle_csv"] = "tracking_error_per_cycle.csv";
  out.AddCsv("tracking_error_per_cycle.csv", ErrorPerCycleCsv(in, cases));
  AddFig12Csvs(in, cases, truth, out);
  return tr;
}

/// "offset_scan" (Fig. 13) and tracking_offset_<f>hz.csv.
Json OffsetScanSection(const StageInputs& in, const std::vector<TrackingCase>& offset, pipeline::OutputDir& out) {
  const std::string name = fmt::format("tracking_offset_{}hz.csv", HzLabel(in.tracking.trajectory_scan_hz));
  out.AddCsv(name, PositionsCsv(in, offset));
  Json oj = Json::object();
  oj["csv"] = name;
  oj["offset_um"] = in.tracking.offset_um;
  oj["scan_hz"] = in.tracking.trajectory_scan_hz;
  oj["plant"] = "truth";
  oj["table"] = LastPeriodsRows(in, offset, false);
  return oj;
}

/// "trajectories" (for spm-image, Fig. 14) and tracking_trajectories_<f>hz.csv.
Json TrajectoriesSection(const StageInputs& in, const std::vector<TrackingCase>& traj, int n_traj,
                         pipeline::OutputDir& out) {
  const std::string name = fmt::format("tracking_trajectories_{}hz.csv", HzLabel(in.tracking.trajectory_scan_hz));
  out.AddCsv(name, PositionsCsv(in, traj));
  Json tj = Json::object();
  tj["csv"] = name;
  tj["periods"] = in.tracking.trajectory_periods;
  tj["samples_per_period"] = n_traj;
  tj["plant"] = traj.empty() || traj[0].truth ? "truth" : "linear";
  tj["last_periods_errors"] = LastPeriodsRows(in, traj, true);
  return tj;
}

}  // namespace

void AddTrackingResults(const StageInputs& in, const RcModels& m, const SampleCounts& n, int threads, bool quiet,
                        pipeline::Json& results, pipeline::OutputDir& out) {
  TrackingRuns runs = MakeTrackingRuns(in, n, m.has_truth);
  RunTrackingCases(in, m, threads, quiet, runs);
  results["tracking"] = TrackingSection(in, runs.table, in.tracking.truth && m.has_truth, out);
  if (!runs.offset.empty()) results["offset_scan"] = OffsetScanSection(in, runs.offset, out);
  if (!runs.trajectories.empty()) results["trajectories"] = TrajectoriesSection(in, runs.trajectories, n.trajectory, out);
}

}  // namespace spm::rc_stage
