#include "spm/plants/truth_loop.h"

#include <cmath>

#include "spm/sim/errors.h"

namespace spm::plants {

TruthLoopResult SimulateTruthLoop(const sim::StateSpace& plant_continuous, const sim::Actuator* actuator,
                                  const sim::ContinuousSimulatorOptions& cvode, sim::ContinuousIntegrator integrator,
                                  const design::PidOptions& pid,
                                  const design::RcOptions* rc, int samples_per_period, const Eigen::VectorXd& r) {
  sim::Validate(plant_continuous, "SimulateTruthLoop plant");
  Require(plant_continuous.NumInputs() == 1 && plant_continuous.NumOutputs() == 1, "SimulateTruthLoop plant",
          plant_continuous.NumInputs(), "SISO plant");
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    Require(std::isfinite(r(k)), "SimulateTruthLoop r", r(k), "finite reference samples");
  }
  design::PidController pid_law(pid);
  design::RepetitiveController rc_law;
  if (rc) rc_law = design::RepetitiveController(*rc, samples_per_period, pid.sample_time_s);
  const Eigen::Index n = r.size();
  TruthLoopResult out;
  design::LoopTrajectory& tr = out.trajectory;
  tr.y.resize(n);
  tr.e.resize(n);
  tr.u.resize(n);
  tr.c = Eigen::VectorXd::Zero(n);
  sim::ContinuousSimulator simulator(plant_continuous, actuator, cvode, integrator);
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

}  // namespace spm::plants
