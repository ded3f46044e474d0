#include "spm/design/lq/setpoint_tracking.h"

#include <algorithm>
#include <cassert>
#include <memory>
#include <cmath>

#include "spm/design/lq/observer.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/step_metrics.h"

namespace spm::design {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void TrackingSimOptions::Validate() const {
  Require(band > 0.0 && band < 1.0, "TrackingSimOptions::band", band, "0 < band < 1");
}

SteadyState SteadyStateOf(const sim::StateSpace& g1, double y_ref) {
  sim::Validate(g1, "SteadyStateOf(G_1)");
  Require(g1.IsDiscrete() && g1.NumInputs() == 1 && g1.NumOutputs() == 1, "SteadyStateOf(G_1)", g1.ts_s,
          "discrete SISO model");
  const int n = g1.NumStates();
  Eigen::FullPivLU<MatrixXd> lu(MatrixXd::Identity(n, n) - g1.A);
  Require(lu.isInvertible(), "SteadyStateOf(G_1)", "I - A singular", "no pole at z = 1");
  const VectorXd xb = lu.solve(g1.B.col(0));
  const double dc = (g1.C.row(0) * xb)(0) + g1.D(0, 0);
  Require(dc != 0.0 && std::isfinite(dc), "SteadyStateOf(G_1) DC gain", dc, "nonzero DC gain");
  SteadyState s;
  s.u_ss_v = y_ref / dc;
  s.xi_ss = VectorXd::Constant(n + g1.input_delay_samples, s.u_ss_v);
  s.xi_ss.head(n) = xb * s.u_ss_v;
  return s;
}

SetpointSegment StepSegment(const TrackingController& controller, double y_ref, int samples) {
  const SteadyState ss = SteadyStateOf(controller.g1, y_ref);
  Require(controller.gain.K.size() == ss.xi_ss.size(), "StepSegment(K)", controller.gain.K.size(),
          "K over the n_s + n_d states of G_2");
  SetpointSegment s;
  s.y_ref = y_ref;
  s.u_ff_ss = ss.u_ss_v + controller.gain.K.dot(ss.xi_ss);
  s.samples = samples;
  return s;
}

SetpointSegment TrajectorySegment(const SetpointTrajectory& trajectory, int samples) {
  Require(trajectory.U_ff.size() == trajectory.Y.size() && trajectory.U_ff.size() > 0,
          "TrajectorySegment(U_ff)", trajectory.U_ff.size(), "U_ff built with the tracking gain K");
  SetpointSegment s;
  s.y_ref = trajectory.y_ss;
  s.u_ff_ss = trajectory.u_ff_ss;
  s.Y = trajectory.Y;
  s.U_ff = trajectory.U_ff;
  s.samples = samples;
  return s;
}

ClosedLoopRun SimulateSetpoints(const sim::StateSpace& plant, const sim::Actuator* actuator,
                                const TrackingController& controller,
                                const std::vector<SetpointSegment>& segments,
                                const TrackingSimOptions& options) {
  options.Validate();
  sim::Validate(plant, "SimulateSetpoints(plant)");
  Require(plant.IsDiscrete() && plant.NumInputs() == 1 && plant.NumOutputs() == 1,
          "SimulateSetpoints(plant)", plant.ts_s, "discrete SISO model");
  Require(plant.D.norm() == 0.0, "SimulateSetpoints(plant).D", plant.D.norm(), "D = 0");
  Require(std::abs(plant.ts_s - controller.g1.ts_s) <= 1e-12 * plant.ts_s, "SimulateSetpoints(G_1).ts_s",
          controller.g1.ts_s, "sample time of the plant");
  Require(!segments.empty(), "SimulateSetpoints(segments)", 0, "at least one setpoint");
  const sim::StateSpace g = sim::AppendDelayStates(plant);
  const double ts = plant.ts_s;
  int total = 0;
  for (const auto& s : segments) {
    Require(s.samples > 0, "SetpointSegment::samples", s.samples, "samples > 0");
    Require(s.Y.size() == s.U_ff.size(), "SetpointSegment::U_ff", s.U_ff.size(), "as long as Y");
    total += s.samples;
  }
  DelayStructuredEstimator estimator(controller.g1, controller.L1);
  std::unique_ptr<sim::Actuator> act = actuator ? actuator->Clone() : nullptr;
  if (act) act->Reset(0.0);
  ClosedLoopRun run;
  run.t_s = VectorXd::LinSpaced(total, 0.0, (total - 1) * ts);
  run.y.resize(total);
  run.y_ref.resize(total);
  run.u_v.resize(total);
  run.v_v.resize(total);
  VectorXd xi = VectorXd::Zero(g.NumStates()), next(g.NumStates());
  double xi_i = 0.0, u_prev = 0.0, y_prev_ref = 0.0;
  const VectorXd H = g.C.row(0).transpose(), Gamma = g.B.col(0);
  int k = 0;
  for (const auto& s : segments) {
    run.segment_start.push_back(k);
    double max_u = 0.0, max_du = 0.0;
    for (int j = 0; j < s.samples; ++j, ++k) {
      const double y = H.dot(xi);
      const bool buffered = j < s.Y.size();
      const double r = buffered ? s.Y(j) : s.y_ref;
      const double uff = buffered ? s.U_ff(j) : s.u_ff_ss;
      const double u = uff - controller.gain.K.dot(estimator.State()) - controller.gain.k_i * xi_i;
      const double v = act ? act->Step(u, ts) : u;
      run.y(k) = y;
      run.y_ref(k) = r;
      run.u_v(k) = u;
      run.v_v(k) = v;
      max_u = std::max(max_u, std::abs(u));
      max_du = std::max(max_du, std::abs(u - u_prev));
      u_prev = u;
      estimator.Step(u, y);
      xi_i += y - r;
      next.noalias() = g.A * xi;
      next += Gamma * v;
      xi.swap(next);
    }
    run.max_abs_u_v.push_back(max_u);
    run.max_abs_du_v.push_back(max_du);
    const int start = run.segment_start.back();
    sim::StepMetricsOptions mo;
    mo.band = options.band;
    mo.interpolate = options.interpolate;
    sim::StepLevels levels;
    levels.initial_value = y_prev_ref;
    levels.final_value = s.y_ref;
    std::optional<double> settle;
    double overshoot_pct = 0.0;
    if (s.y_ref != y_prev_ref && s.samples >= 2) {
      const VectorXd t = run.t_s.segment(start, s.samples).array() - run.t_s(start);
      const sim::StepMetricsResult m = sim::StepMetrics(t, run.y.segment(start, s.samples), levels, mo);
      settle = m.settling_time;
      overshoot_pct = m.overshoot_pct;
    }
    run.settling_time_s.push_back(settle);
    run.overshoot_pct.push_back(overshoot_pct);
    y_prev_ref = s.y_ref;
  }
  return run;
}

StepSweepResult SweepFirstStep(const sim::StateSpace& plant, const sim::Actuator* actuator,
                               const TrackingController& controller, const std::vector<double>& steps,
                               int samples, double breakdown_factor, const TrackingSimOptions& options) {
  Require(!steps.empty(), "SweepFirstStep(steps)", 0, "at least one step size");
  Require(breakdown_factor > 1.0, "SweepFirstStep(breakdown_factor)", breakdown_factor, "> 1");
  StepSweepResult r;
  for (double a : steps) {
    const std::vector<SetpointSegment> seq = {StepSegment(controller, a, samples)};
    const ClosedLoopRun run = SimulateSetpoints(plant, actuator, controller, seq, options);
    const ClosedLoopRun unlimited = SimulateSetpoints(plant, nullptr, controller, seq, options);
    r.step.push_back(a);
    r.settling_time_s.push_back(run.settling_time_s[0]);
    r.reference_settling_time_s.push_back(unlimited.settling_time_s[0]);
    r.max_abs_du_v.push_back(run.max_abs_du_v[0]);
    const bool broken = !run.settling_time_s[0] ||
                        (unlimited.settling_time_s[0] && *run.settling_time_s[0] > breakdown_factor * *unlimited.settling_time_s[0]);
    if (broken && !r.threshold) r.threshold = a;
  }
  return r;
}

double EstimatorMismatch(const sim::StateSpace& g1, const VectorXd& L1, const VectorXd& u, const VectorXd& y) {
  Require(u.size() == y.size(), "EstimatorMismatch(y)", y.size(), "as long as u");
  const sim::StateSpace g2 = sim::AppendDelayStates(g1);
  VectorXd L = VectorXd::Zero(g2.NumStates());
  L.head(L1.size()) = L1;
  FullEstimator full(g2, L);
  DelayStructuredEstimator structured(g1, L1);
  double max_diff = 0.0, max_norm = 1.0;
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    const VectorXd& a = full.Step(u(k), y(k));
    structured.Step(u(k), y(k));
    max_diff = std::max(max_diff, (a - structured.State()).lpNorm<Eigen::Infinity>());
    max_norm = std::max(max_norm, a.lpNorm<Eigen::Infinity>());
  }
  return max_diff / max_norm;
}

}  // namespace spm::design
