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

namespace {

/// The reference fed to the integrator and the feedforward of every sample of the sequence.
struct SampledSequence {
  VectorXd r, uff;
};

SampledSequence Flatten(const std::vector<SetpointSegment>& segments) {
  int total = 0;
  for (const auto& s : segments) {
    Require(s.samples > 0, "SetpointSegment::samples", s.samples, "samples > 0");
    Require(s.Y.size() == s.U_ff.size(), "SetpointSegment::U_ff", s.U_ff.size(), "as long as Y");
    total += s.samples;
  }
  SampledSequence q{VectorXd(total), VectorXd(total)};
  int k = 0;
  for (const auto& s : segments) {
    for (int j = 0; j < s.samples; ++j, ++k) {
      const bool buffered = j < s.Y.size();
      q.r(k) = buffered ? s.Y(j) : s.y_ref;
      q.uff(k) = buffered ? s.U_ff(j) : s.u_ff_ss;
    }
  }
  return q;
}

/// The controller's law (35) with the delay-structured estimator (19)-(20) and the integrator:
/// Step(k, y[k]) returns u[k] and advances the controller state. Samples in order from 0.
class SetpointLaw {
 public:
  SetpointLaw(const TrackingController& controller, const SampledSequence& sequence)
      : controller_(controller), sequence_(sequence), estimator_(controller.g1, controller.L1) {}
  double Step(Eigen::Index k, double y) {
    const double u = sequence_.uff(k) - controller_.gain.K.dot(estimator_.State()) - controller_.gain.k_i * xi_i_;
    estimator_.Step(u, y);
    xi_i_ += y - sequence_.r(k);
    return u;
  }

 private:
  const TrackingController& controller_;
  const SampledSequence& sequence_;
  DelayStructuredEstimator estimator_;
  double xi_i_ = 0.0;
};

void CheckTrackingPlant(const TrackingPlant& plant, const TrackingController& controller) {
  sim::Validate(plant.model, "SimulateSetpoints(plant)");
  Require(plant.model.NumInputs() == 1 && plant.model.NumOutputs() == 1, "SimulateSetpoints(plant)",
          plant.model.NumInputs(), "SISO model");
  Require(plant.model.D.norm() == 0.0, "SimulateSetpoints(plant).D", plant.model.D.norm(), "D = 0");
  if (plant.model.IsDiscrete()) {
    Require(std::abs(plant.model.ts_s - controller.g1.ts_s) <= 1e-12 * plant.model.ts_s,
            "SimulateSetpoints(G_1).ts_s", controller.g1.ts_s, "sample time of the plant");
  } else {
    Require(plant.delay_samples >= 0, "TrackingPlant::delay_samples", plant.delay_samples, "delay_samples >= 0");
    Require(controller.g1.IsDiscrete(), "SimulateSetpoints(G_1).ts_s", controller.g1.ts_s, "discrete G_1");
    plant.cvode.Validate();
  }
}

/// The discrete plant, sample by sample: fills y, u_v, v_v of `run`.
void RunDiscretePlant(const sim::StateSpace& plant, const sim::Actuator* actuator, SetpointLaw& law,
                      ClosedLoopRun& run) {
  const sim::StateSpace g = sim::AppendDelayStates(plant);
  const double ts = plant.ts_s;
  std::unique_ptr<sim::Actuator> act = actuator ? actuator->Clone() : nullptr;
  if (act) act->Reset(0.0);
  VectorXd xi = VectorXd::Zero(g.NumStates()), next(g.NumStates());
  const VectorXd H = g.C.row(0).transpose(), Gamma = g.B.col(0);
  for (Eigen::Index k = 0; k < run.y.size(); ++k) {
    const double y = H.dot(xi);
    const double u = law.Step(k, y);
    const double v = act ? act->Step(u, ts) : u;
    run.y(k) = y;
    run.u_v(k) = u;
    run.v_v(k) = v;
    next.noalias() = g.A * xi;
    next += Gamma * v;
    xi.swap(next);
  }
}

/// The continuous plant through CVODE (sim::ContinuousSimulator::SimulateFeedback) behind
/// plant.delay_samples whole samples: fills y, u_v, v_v of `run`. Throws NumericalError on a
/// CVODE failure.
void RunContinuousPlant(const TrackingPlant& plant, const sim::Actuator* actuator, double ts_s, SetpointLaw& law,
                        ClosedLoopRun& run) {
  const Eigen::Index total = run.y.size(), nd = plant.delay_samples;
  sim::ContinuousSimulator simulator(plant.model, actuator, plant.cvode);
  auto feedback = [&](Eigen::Index k, const VectorXd& y, VectorXd& u) {
    if (k < total) {
      run.y(k) = y(0);
      run.u_v(k) = law.Step(k, y(0));
    }
    u(0) = k >= nd ? run.u_v(k - nd) : 0.0;  // the delay is whole samples of the held command
  };
  const sim::ContinuousSimulationResult result = simulator.SimulateFeedback(feedback, total + nd, ts_s);
  if (!result.Ok()) {
    throw NumericalError("CVODE failed on the truth plant", "SimulateSetpoints(plant)", result.solver_flag_name);
  }
  run.v_v = result.v.col(0).segment(nd, total);
}

/// Per segment of a run with y, u_v filled: start, input peaks, settling and overshoot.
void SegmentMetrics(const std::vector<SetpointSegment>& segments, const TrackingSimOptions& options,
                    ClosedLoopRun& run) {
  double u_prev = 0.0, y_prev_ref = 0.0;
  int k = 0;
  for (const auto& s : segments) {
    const int start = k;
    run.segment_start.push_back(start);
    double max_u = 0.0, max_du = 0.0;
    for (int j = 0; j < s.samples; ++j, ++k) {
      const double u = run.u_v(k);
      max_u = std::max(max_u, std::abs(u));
      max_du = std::max(max_du, std::abs(u - u_prev));
      u_prev = u;
    }
    run.max_abs_u_v.push_back(max_u);
    run.max_abs_du_v.push_back(max_du);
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
}

}  // namespace

ClosedLoopRun SimulateSetpoints(const TrackingPlant& plant, const sim::Actuator* actuator,
                                const TrackingController& controller,
                                const std::vector<SetpointSegment>& segments,
                                const TrackingSimOptions& options) {
  options.Validate();
  CheckTrackingPlant(plant, controller);
  Require(!segments.empty(), "SimulateSetpoints(segments)", 0, "at least one setpoint");
  const SampledSequence sequence = Flatten(segments);
  const Eigen::Index total = sequence.r.size();
  const double ts = plant.model.IsDiscrete() ? plant.model.ts_s : controller.g1.ts_s;
  ClosedLoopRun run;
  run.t_s = VectorXd::LinSpaced(total, 0.0, (total - 1) * ts);
  run.y.resize(total);
  run.y_ref = sequence.r;
  run.u_v.resize(total);
  run.v_v.resize(total);
  SetpointLaw law(controller, sequence);
  if (plant.model.IsDiscrete()) {
    RunDiscretePlant(plant.model, actuator, law, run);
  } else {
    RunContinuousPlant(plant, actuator, ts, law, run);
  }
  SegmentMetrics(segments, options, run);
  return run;
}

StepSweepResult SweepFirstStep(const TrackingPlant& plant, const sim::Actuator* actuator,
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
