// spm-rc `pid.design = "phase_margin"`: the PID gains designed on G_p by libdesign's rule
// (pid_design.h); this file names the config keys in its errors and lays out "pid.design".
#include <fmt/format.h>

#include "rc_results.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/conversions.h"
#include "spm/sim/enum_names.h"

namespace spm::rc_stage {

using pipeline::Json;

design::PidDesign DesignRcPid(const StageInputs& in, const sim::StateSpace& gp) {
  const Eigen::VectorXd grid_hz = MarginGridHz(in);
  design::PidDesign d;
  try {
    d = design::DesignPidForPhaseMargin(gp, in.pid, in.pid_design, grid_hz);
  } catch (const InputError& e) {
    const std::string& w = e.Where();
    const auto pos = w.find("::");
    throw e.WithWhere(in.config.Where(pos == std::string::npos ? "pid" : "pid." + w.substr(pos + 2)));
  }
  if (!d.feasible) {
    const double dc = sim::DcGain(gp)(0, 0);
    const std::string hint =
        dc < 0.0 ? fmt::format("; G_p(1) = {:.6g} < 0: the plant inverts, set plant.output_sign = -1", dc) : "";
    throw NumericalError(d.solver.message + hint, in.config.Where("pid.target_phase_margin_deg"),
                         fmt::format("{} deg", in.pid_design.target_phase_margin_deg));
  }
  return d;
}

Json PidDesignResults(const StageInputs& in, const RcModels& m) {
  const design::PidDesign& d = *m.pid_design;
  const design::PidDesignOptions& o = in.pid_design;
  Json j = Json::object();
  j["method"] = std::string(NameOf(o.design));
  j["rule"] = fmt::format(
      "the [pid] gains times the largest factor s in [{}, {}] for which the PID loop is stable, PM >= {} deg and "
      "GM >= {} dB (sim::LoopMarginsOfModel on the [margins] grid); scan of {} factors, then NLopt LN_COBYLA",
      o.design_scale_min, o.design_scale_max, o.target_phase_margin_deg, o.min_gain_margin_db,
      o.design_scan_points);
  j["target_phase_margin_deg"] = o.target_phase_margin_deg;
  j["min_gain_margin_db"] = o.min_gain_margin_db;
  j["given"] = {{"kp", m.pid_given.kp}, {"ki", m.pid_given.ki_per_s}, {"kd", m.pid_given.kd_s}};
  j["scale"] = d.scale;
  j["limit"] = std::string(NameOf(d.limit));
  j["target_reached"] = d.target_reached;
  j["tolerance_deg"] = o.design_tol_deg;
  j["margins"] = pipeline::LoopMarginsJson(d.margins, in.margins.peak_sensitivity_limit_db);
  j["closed_loop_spectral_radius"] = d.spectral_radius;
  j["evaluations"] = d.evaluations;
  j["solver"] = pipeline::SolverReportToJson(d.solver);
  return pipeline::SetKind(j, pipeline::ValueKind::kDerived);
}

}  // namespace spm::rc_stage
