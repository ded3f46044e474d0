#pragma once
// The "experiment" of the repetitive-control study: the discrete PID (+ RC) loop closed around a
// continuous truth plant behind an actuator nonlinearity, integrated by CVODE or by the exact
// sampled-data step (sim::ContinuousIntegrator).
#include <Eigen/Dense>
#include <string>

#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/actuators.h"
#include "spm/sim/cvode_simulator.h"
#include "spm/sim/state_space.h"

namespace spm::plants {

/// Closed loop of Fig. 2(a) on the truth plant (the "experiment"): continuous G(s) behind an
/// actuator nonlinearity (e.g. Prandtl-Ishlinskii hysteresis then creep), integrated by
/// sim::ContinuousSimulator::SimulateFeedback with `integrator` (kCvode: CVODE to the `cvode`
/// tolerances; kExactZoh: the exact sampled-data step, for an actuator of held-constant and
/// linear elements such as hysteresis then creep) with the discrete PID of eq. (14) and, when
/// `rc` is given, the RC of Fig. 11 (design::RepetitiveController), in the order of design::RcLoop::Step:
///   y[k] = C x(t_k),  e = r - y,  c = RC correction,  RC consumes e,  u[k] = G_c(e + c),
/// u held over [t_k, t_k+1]. Sizes: r of n samples; the trajectory has n entries (fewer on a
/// CVODE failure). Units: r and y in the plant's output unit (sensor V), u in V.
struct TruthLoopResult {
  design::LoopTrajectory trajectory;        ///< y, e, u, c per sample (c zeros without RC)
  sim::SimulationStatus status = sim::SimulationStatus::kSuccess;  ///< CVODE outcome
  int solver_flag = 0;              ///< CVODE's flag on failure
  std::string solver_flag_name;     ///< its name
  long cvode_steps = 0;             ///< CVODE steps in total (0 with kExactZoh)
};
/// Throws InputError (plant not continuous SISO strictly proper, options, rc.ValidateFor(N), an
/// actuator kExactZoh cannot step exactly).
TruthLoopResult SimulateTruthLoop(const sim::StateSpace& plant_continuous, const sim::Actuator* actuator,
                                  const sim::ContinuousSimulatorOptions& cvode, sim::ContinuousIntegrator integrator,
                                  const design::PidOptions& pid,
                                  const design::RcOptions* rc, int samples_per_period, const Eigen::VectorXd& r);

}  // namespace spm::plants
