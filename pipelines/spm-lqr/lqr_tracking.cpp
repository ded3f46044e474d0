// Tracking sections of spm-lqr (lqr_sections.h): linear feedback and the step sweep, the
// constrained-LQR moves and their tracking.
#include <cmath>
#include <limits>

#include "lqr_json.h"
#include "lqr_sections.h"
#include "spm/design/lq/clqr_moves.h"

namespace spm::lqr_stage {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

/// Step-response figure: time, reference, responses and inputs of the sim and experiment runs,
/// the settling band around each setpoint, and y* when given; each column named with its data.
pipeline::CsvTable ResponseCsv(const design::ClosedLoopRun& sim_run, const design::ClosedLoopRun& exp_run,
                               const std::vector<double>& setpoints, double band, const Eigen::VectorXd* y_star) {
  std::vector<double> band_lo, band_hi;
  size_t seg = 0;
  for (Eigen::Index k = 0; k < sim_run.t_s.size(); ++k) {
    while (seg + 1 < sim_run.segment_start.size() && k >= sim_run.segment_start[seg + 1]) ++seg;
    const double from = seg == 0 ? 0.0 : setpoints[seg - 1], to = setpoints[seg];
    const double half = band * std::abs(to - from);
    band_lo.push_back(to - half);
    band_hi.push_back(to + half);
  }
  const Eigen::Index n = sim_run.t_s.size();
  std::vector<NamedColumn> columns = {
      {"t_s", ToColumn(sim_run.t_s)},          {"y_ref_um", ToColumn(sim_run.y_ref.head(n))},
      {"y_sim_um", ToColumn(sim_run.y.head(n))}, {"y_exp_um", ToColumn(exp_run.y.head(n))},
      {"u_sim_v", ToColumn(sim_run.u_v.head(n))}, {"u_exp_v", ToColumn(exp_run.u_v.head(n))},
      {"v_exp_v", ToColumn(exp_run.v_v.head(n))}, {"band_lo_um", band_lo},
      {"band_hi_um", band_hi}};
  if (y_star) columns.emplace_back("y_star_um", ToColumn(y_star->head(n)));
  return NamedCsv(std::move(columns));
}

/// clqr.moves[] entry of one solved move.
Json MoveJson(const design::ClqrMove& move) {
  const design::ClqrSolution& sol = move.solution;
  return {{"from_um", move.y_from}, {"to_um", sol.y_ref}, {"iterations", sol.solver.iterations},
          {"solve_time_ms", sol.solve_time_ms}, {"kkt_residual", sol.kkt_residual},
          {"max_abs_u_v", sol.u.cwiseAbs().maxCoeff()}, {"max_abs_du_v", move.max_abs_du_v},
          {"first_step_v", move.first_step_v},
          {"status", design::ToString(sol.status)}, {"solver_return_code", sol.solver.native_code},
          {"u_ss_v", sol.u_ss}, {"cost", sol.cost}, {"complementarity", sol.complementarity},
          {"max_box_violation_v", sol.max_box_violation}, {"max_slew_violation_v", sol.max_slew_violation},
          {"dynamics_residual", sol.dynamics_residual}, {"num_box_active", sol.num_box_active},
          {"num_slew_active", sol.num_slew_active}, {"multipliers_polished", sol.multipliers_polished},
          {"solver", pipeline::SolverReportToJson(sol.solver)}};
}

/// The move solved again by the other path (riccati <-> sparse Ipopt) and the difference.
Json CrossCheckJson(const design::ClqrMove& move, const design::ClqrOptions& options) {
  design::ClqrOptions other = options;
  other.formulation = options.formulation == design::ClqrFormulation::kRiccati ? design::ClqrFormulation::kSparse
                                                                          : design::ClqrFormulation::kRiccati;
  const design::ClqrSolution alt = design::SolveClqr(move.problem, other);
  const design::ClqrSolution& sol = move.solution;
  return {{"formulation", std::string(NameOf(other.formulation))}, {"status", design::ToString(alt.status)},
          {"iterations", alt.solver.iterations}, {"solve_time_ms", alt.solve_time_ms},
          {"kkt_residual", alt.kkt_residual}, {"multipliers_polished", alt.multipliers_polished},
          {"max_abs_u_diff_v", alt.u_bar.size() == sol.u_bar.size() ? (alt.u_bar - sol.u_bar).lpNorm<Eigen::Infinity>() : kNan},
          {"cost_rel_diff", std::abs(alt.cost - sol.cost) / std::max(1.0, std::abs(sol.cost))},
          {"solver", pipeline::SolverReportToJson(alt.solver)}};
}

/// Throws the stage's error for the failed last move of `sequence` (index i of the setpoints).
[[noreturn]] void ThrowFailedMove(const design::ClqrMoveSequence& sequence, const LqrConfig& c,
                                  const pipeline::Config& config) {
  const size_t i = sequence.moves.size() - 1;
  const design::ClqrSolution& sol = sequence.moves.back().solution;
  if (sol.status == design::ClqrStatus::kInfeasibleSetpoint) {  // Sec. IV: the input box (24)-(26)
    throw NumericalError("infeasible QP: setpoint needs a steady-state input beyond the saturation",
                         config.Where("clqr.setpoints_um") + "[" + std::to_string(i) + "]",
                         ErrorValue(sol.y_ref) + " um (u_ss " + ErrorValue(sol.u_ss) + " V, limit " +
                             ErrorValue(c.actuator.u_max_v) + " V)");
  }
  throw NumericalError("constrained LQR failed (" + std::string(design::ToString(sol.status)) + ": " + sol.message + ")",
                       config.Where("clqr.setpoints_um") + "[" + std::to_string(i) + "]",
                       sol.formulation + " solver code " + std::to_string(sol.solver.native_code));
}

}  // namespace

LinearFeedback RunLinearFeedback(const design::TrackingPlant& truth, const sim::Actuator& actuator,
                                 const design::TrackingController& controller, const LqrConfig& c, Json& results,
                                 pipeline::OutputDir& out) {
  LinearFeedback lin;
  // The slew limit at which the pipeline's own controller (identified model) breaks down at the
  // threshold step on the truth: the value the study sets in [actuator] (reported, not used).
  lin.slew_calibrated_v_per_sample =
      plants::CalibrateSlewLimit(truth, controller, c.actuator.u_max_v, c.calibration.target_threshold_um,
                                 c.clqr.samples_per_setpoint, c.calibration.breakdown_factor);
  const std::vector<double>& setpoints = c.clqr.setpoints_um;
  const int samples = c.clqr.samples_per_setpoint;
  std::vector<design::SetpointSegment> segments;
  for (double s : setpoints) segments.push_back(design::StepSegment(controller, s, samples));
  lin.sim = design::SimulateSetpoints(controller.g1, nullptr, controller, segments, c.tracking_sim);
  lin.experiment = design::SimulateSetpoints(truth, &actuator, controller, segments, c.tracking_sim);
  out.AddCsv("step_response_linear.csv", ResponseCsv(lin.sim, lin.experiment, setpoints, c.tracking_sim.band, nullptr));
  std::vector<double> steps;
  for (double a = c.sweep.step_min_um; a <= c.sweep.step_max_um + 1e-9; a += c.sweep.step_inc_um) steps.push_back(a);
  lin.sweep = design::SweepFirstStep(truth, &actuator, controller, steps, samples, c.sweep.breakdown_factor);
  std::vector<double> settling, unlimited;
  for (size_t i = 0; i < lin.sweep.step.size(); ++i) {
    settling.push_back(lin.sweep.settling_time_s[i].value_or(kNan));
    unlimited.push_back(lin.sweep.reference_settling_time_s[i].value_or(kNan));
  }
  out.AddCsv("slew_sweep.csv", NamedCsv({{"step_um", lin.sweep.step},
                                         {"settling_time_s", settling},
                                         {"unlimited_settling_time_s", unlimited},
                                         {"max_abs_du_v", lin.sweep.max_abs_du_v}}));
  results["slew_threshold_um"] = OptionalToJson(lin.sweep.threshold);
  return lin;
}

ClqrTracking RunClqrTracking(const design::TrackingPlant& truth, const sim::Actuator& actuator,
                             const design::TrackingController& controller, const design::InverseLqrResult& inv,
                             const LqrConfig& c, const pipeline::Config& config, Json& results,
                             pipeline::OutputDir& out) {
  design::ClqrOptions options;
  options.horizon = c.clqr.horizon;
  options.u_max_v = c.actuator.u_max_v;
  options.slew_max_v_per_sample = c.actuator.slew_max_v_per_sample;
  options.formulation = c.clqr.formulation;
  options.slew_from_previous_input = c.clqr.slew_from_previous_input;
  options.Validate();
  const std::vector<double>& setpoints = c.clqr.setpoints_um;
  const design::ClqrMoveSequence sequence =
      design::SolveClqrMoves(controller.g1, inv.Q, inv.R, setpoints, options, controller.gain.K);
  if (!sequence.Ok()) ThrowFailedMove(sequence, c, config);
  const int samples = c.clqr.samples_per_setpoint;
  std::vector<design::SetpointSegment> segments;
  Eigen::VectorXd y_star(static_cast<Eigen::Index>(setpoints.size()) * samples);
  Json moves = Json::array();
  for (size_t i = 0; i < sequence.moves.size(); ++i) {
    const design::SetpointTrajectory& traj = sequence.moves[i].trajectory;
    segments.push_back(design::TrajectorySegment(traj, samples));
    for (int k = 0; k < samples; ++k) y_star(static_cast<Eigen::Index>(i) * samples + k) = k < traj.Y.size() ? traj.Y(k) : traj.y_ss;
    moves.push_back(MoveJson(sequence.moves[i]));
    if (c.clqr.cross_check) moves.back()["cross_check"] = CrossCheckJson(sequence.moves[i], options);
  }
  results["clqr"] = {{"horizon", c.clqr.horizon}, {"formulation", std::string(NameOf(c.clqr.formulation))}, {"moves", moves}};
  ClqrTracking t;
  t.segments = segments;
  t.sim = design::SimulateSetpoints(controller.g1, nullptr, controller, segments, c.tracking_sim);
  t.experiment = design::SimulateSetpoints(truth, &actuator, controller, segments, c.tracking_sim);
  out.AddCsv("step_response_clqr.csv", ResponseCsv(t.sim, t.experiment, setpoints, c.tracking_sim.band, &y_star));
  return t;
}

}  // namespace spm::lqr_stage
