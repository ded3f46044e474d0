// Table sections of spm-lqr (lqr_sections.h): the Table I mirror and the surrogate's
// target-versus-achieved table, each row with its kind (value_kind.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "lqr_json.h"
#include "lqr_sections.h"
#include "spm/pipeline/calibration_table_json.h"
#include "spm/pipeline/value_kind.h"

namespace spm::lqr_stage {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

bool OfflineFitted(const OfflineFitSpec& offline_fit, const std::string& label) {
  return std::find(offline_fit.rows.begin(), offline_fit.rows.end(), label) != offline_fit.rows.end();
}

/// Settling time of move j of a run, NaN when it never settles or has no move j.
double Settling(const design::ClosedLoopRun& run, size_t j) {
  return j < run.settling_time_s.size() ? run.settling_time_s[j].value_or(kNan) : kNan;
}

}  // namespace

Json SettlingJson(const LinearFeedback& linear, const ClqrTracking& clqr, const LqrConfig& c, bool calibrated) {
  struct NamedRun {
    const char* controller;
    const char* mode;
    const design::ClosedLoopRun& run;
  };
  const NamedRun runs[] = {{"linear", "sim", linear.sim}, {"linear", "experiment", linear.experiment},
                           {"clqr", "sim", clqr.sim}, {"clqr", "experiment", clqr.experiment}};
  // The row the run's calibration tunes real_pole_hz to (fact_1 of the surrogate table).
  const std::string calibrated_label = SettlingLabel("linear", "sim", 1);
  Json table = Json::array();
  for (const NamedRun& r : runs) {
    for (size_t j = 0; j < c.clqr.setpoints_um.size(); ++j) {
      const std::string label = SettlingLabel(r.controller, r.mode, j + 1);
      Json row = {{"label", label}, {"controller", r.controller}, {"move", static_cast<int>(j) + 1}, {"mode", r.mode}};
      row["settling_time_s"] = OptionalToJson(r.run.settling_time_s[j]);
      row["max_abs_u_v"] = r.run.max_abs_u_v[j];
      row["max_abs_du_v"] = r.run.max_abs_du_v[j];
      row["overshoot_pct"] = r.run.overshoot_pct[j];
      row["violates_limits"] = r.run.max_abs_u_v[j] > c.actuator.u_max_v ||
                               r.run.max_abs_du_v[j] > c.actuator.slew_max_v_per_sample;
      if (label == calibrated_label && calibrated) {
        pipeline::SetKind(row, pipeline::ValueKind::kFitted, "surrogate.calibration.target_settling_s");
      } else if (OfflineFitted(c.offline_fit, label)) {
        pipeline::SetKind(row, pipeline::ValueKind::kFitted, c.offline_fit.parameter);
      } else {
        pipeline::SetKind(row, pipeline::ValueKind::kDerived);
      }
      table.push_back(row);
    }
  }
  return {{"band", c.tracking_sim.band}, {"samples_per_setpoint", c.clqr.samples_per_setpoint}, {"table", table}};
}

namespace {

/// Appends row fact_<n> (n = rows.size() + 1) of the surrogate table and its target.
/// fitted_key: the config key the value was tuned to ("" = not fitted: derived).
void AddSurrogateRow(Json& rows, Json& targets, const std::string& fact, const std::string& source, double target,
                     double achieved, const std::string& unit, const std::string& fitted_key) {
  const plants::CalibrationRow row{"fact_" + std::to_string(rows.size() + 1), fact, source, target, achieved, unit,
                                   fitted_key};
  pipeline::AppendCalibrationRows({row}, "", rows, targets);
}

/// The design's rows of the surrogate table (after the calibration's): breakdown threshold of
/// the sweep, linear 0 -> y_ref^1 settles in the experiment, y_ref^1 -> y_ref^2 breaks down,
/// constrained-LQR settling in simulation (targets from [paper.table1]).
void AddDesignRows(const LinearFeedback& linear, const ClqrTracking& clqr, const LqrConfig& c,
                   const pipeline::Config& config, Json& rows, Json& targets) {
  AddSurrogateRow(rows, targets, "first-step size beyond which linear feedback breaks down (sweep, experiment)",
                  "Fig. 5, Sec. III-C", c.calibration.target_threshold_um, linear.sweep.threshold.value_or(kNan), "um",
                  "surrogate.calibration.target_threshold_um");
  const size_t num_setpoints = c.clqr.setpoints_um.size();
  AddSurrogateRow(rows, targets,
                  fmt::format("linear feedback 0 -> y_ref^1 settles within {} samples, experiment (slew limit)",
                              c.clqr.samples_per_setpoint),
                  "Fig. 5", 1.0, std::isnan(Settling(linear.experiment, 0)) ? 0.0 : 1.0, "bool", "");
  if (num_setpoints >= 2) {
    AddSurrogateRow(
        rows, targets,
        "linear feedback y_ref^1 -> y_ref^2 breaks down, experiment (settling / sim settling >= breakdown factor)",
        "Fig. 5", c.sweep.breakdown_factor,
        std::isnan(Settling(linear.experiment, 1)) ? kNan : Settling(linear.experiment, 1) / Settling(linear.sim, 1),
        "", "");
  }
  // The targets of the constrained-LQR rows are Table I's, from [paper.table1] of the study.
  const Json& paper_table1 = config.Resolved().value("paper", Json::object()).value("table1", Json::object());
  for (size_t j = 0; j < std::min<size_t>(2, num_setpoints); ++j) {
    const std::string label = SettlingLabel("clqr", "sim", j + 1);
    const Json& paper_value = paper_table1.contains(label) ? paper_table1[label] : Json();
    AddSurrogateRow(rows, targets, "constrained LQR move " + std::to_string(j + 1) + " settling (1 %), simulation",
                    "Table I", paper_value.is_number() ? paper_value.get<double>() : kNan, Settling(clqr.sim, j), "s",
                    OfflineFitted(c.offline_fit, label) ? c.offline_fit.parameter : "");
  }
}

}  // namespace

Json SurrogateCalibrationJson(const plants::SurrogateCalibration& cal, const LqrConfig& c) {
  Json rows = Json::array(), targets = Json::object();
  for (const auto& r : cal.rows) {
    AddSurrogateRow(rows, targets, r.fact, r.source, r.target, r.achieved, r.unit,
                    r.Fitted() ? "surrogate.calibration." + r.fitted_field : "");
  }
  return {{"params", FieldsToJson(cal.params)},
          {"calibration", {{"nlopt_status", cal.solver.native_name}, {"nlopt_code", cal.solver.native_code},
                           {"evaluations", cal.solver.iterations}, {"objective", cal.objective},
                           {"free", c.calibration.free}, {"free_values", cal.free_values},
                           {"slew_max_v_per_sample_on_truth_design", cal.slew_max_v_per_sample},
                           {"solver", pipeline::SolverReportToJson(cal.solver)}}},
          {"hinf_loop", {{"max_abs_pole", cal.hinf.max_abs_pole}, {"stable", cal.hinf.max_abs_pole < 1.0},
                         {"rise_time_s", OptionalToJson(cal.hinf.rise_time_s)},
                         {"overshoot_pct", cal.hinf.overshoot_pct}}},
          {"table", rows},
          {"targets", targets}};
}

void WriteSurrogate(const std::optional<Json>& calibration, const LinearFeedback& linear, const ClqrTracking& clqr,
                    const LqrConfig& c, const pipeline::Config& config, Json& results) {
  // The slew limit is written by hand into [actuator] (so that --set can change it): checked here
  // against what this run's calibration returns, so a stale value shows in the report.
  const double written = c.actuator.slew_max_v_per_sample, calibrated = linear.slew_calibrated_v_per_sample;
  results["written_parameters"] =
      Json::array({pipeline::WrittenParameterCheck("actuator.slew_max_v_per_sample", written, calibrated)});
  if (!calibration) return;
  Json surrogate = *calibration;
  AddDesignRows(linear, clqr, c, config, surrogate["table"], surrogate["targets"]);
  // This design's slew limits go before the solver report (the key order of the calibration).
  Json& cal = surrogate["calibration"];
  const Json solver = cal["solver"];
  cal.erase("solver");
  cal["slew_max_v_per_sample"] = calibrated;
  cal["slew_max_v_per_sample_used"] = written;
  cal["solver"] = solver;
  results["surrogate"] = surrogate;
}

}  // namespace spm::lqr_stage
