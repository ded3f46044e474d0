#pragma once
// Closed-loop setpoint tracking of Braker & Pao Sec. III-IV: the observer-based integral law
// (8)-(9) / (34)-(35) with the delay-structured estimator (19)-(20), simulated sample by sample
// on a plant (the identified linear G_2 for "sim", a truth model behind an actuator chain with
// saturation and slew limit for "experiment"); 1 % settling per setpoint (Table I), the step-size
// sweep of Fig. 5 and the estimator equivalence check of Sec. III-A.
#include <Eigen/Dense>
#include <optional>
#include <vector>

#include "spm/design/lq/clqr.h"
#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/braker_pao_recipe.h"
#include "spm/sim/actuators.h"
#include "spm/sim/cvode_simulator.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// The controller the FPGA runs: identified G_1 (with its input delay n_d), estimator gain L_1 and
/// K_aug = [k_i, K] (K over xi = [x; x_d] of G_2).
struct TrackingController {
  sim::StateSpace g1;    ///< identified G_1, discrete SISO, input_delay_samples = n_d
  Eigen::VectorXd L1;    ///< n_s estimator gain (eq. (19))
  SplitGain gain;        ///< k_i and K (n_s + n_d)
};

/// Steady state of G_2 for a setpoint: u_ss = y_ref / (C (I - A)^-1 B), xi_ss = [x_ss; u_ss 1_{n_d}].
struct SteadyState {
  double u_ss_v = 0.0;
  Eigen::VectorXd xi_ss;
};

/// Steady state of the delay-augmented G_1 for y_ref (units of y). Throws InputError when G_1 has a
/// pole at z = 1 or a zero DC gain.
SteadyState SteadyStateOf(const sim::StateSpace& g1, double y_ref);

/// One setpoint of a sequence: while k < Y.size() the reference is Y(k) and the feedforward
/// U_ff(k) (eq. (36)); afterwards y_ref and u_ff_ss (Sec. IV-B: u_ss + K xi_ss).
struct SetpointSegment {
  double y_ref = 0.0;      ///< setpoint (units of y)
  double u_ff_ss = 0.0;    ///< feedforward after the buffer, V
  Eigen::VectorXd Y;       ///< buffered reference (may be empty: plain linear feedback (9))
  Eigen::VectorXd U_ff;    ///< buffered feedforward, as long as Y
  int samples = 800;       ///< samples spent on this setpoint, > 0
};

/// Linear feedback (9) with xi_ref = xi_ss, u_ref = u_ss: u_ff = u_ss + K xi_ss, no buffer.
SetpointSegment StepSegment(const TrackingController& controller, double y_ref, int samples);

/// Trajectory tracking (35): the buffer (Y, U_ff) of a SetpointTrajectory (U_ff must be built
/// with the controller's K), then (y_ss, u_ff_ss). Throws InputError when U_ff is empty.
SetpointSegment TrajectorySegment(const SetpointTrajectory& trajectory, int samples);

/// A simulated closed-loop run over a setpoint sequence.
struct ClosedLoopRun {
  Eigen::VectorXd t_s;        ///< time of each sample from the start of the run, s
  Eigen::VectorXd y;          ///< plant output
  Eigen::VectorXd y_ref;      ///< reference fed to the integrator
  Eigen::VectorXd u_v;        ///< commanded input (controller output), V
  Eigen::VectorXd v_v;        ///< input reaching the plant (after the actuator), V
  std::vector<int> segment_start;                   ///< first sample of each segment
  std::vector<std::optional<double>> settling_time_s;  ///< 1 % settling per segment (nullopt: never)
  std::vector<double> max_abs_u_v;   ///< per segment: max |u| commanded, V
  std::vector<double> max_abs_du_v;  ///< per segment: max |u(k) - u(k-1)| commanded, V per sample
  std::vector<double> overshoot_pct; ///< per segment: overshoot beyond the new setpoint, % of the move (sim::StepMetrics)
};

/// Settling band and the like of SimulateSetpoints.
struct TrackingSimOptions {
  double band = 0.01;        ///< settling band, fraction of the move (Table I: 1 %); (0, 1)
  bool interpolate = true;   ///< interpolate the last band crossing between samples
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("band", band, "", "settling band, fraction of the move, (0, 1)");
    v("interpolate", interpolate, "", "interpolate the last band crossing between samples");
  }
};

/// The plant a tracking run closes the loop around: a discrete model (its own input delay,
/// simulated sample by sample), or a continuous one (time in seconds) integrated between the
/// controller's samples by CVODE (sim::ContinuousSimulator, the actuator inside its right-hand
/// side) behind `delay_samples` whole samples of input delay. A StateSpace converts implicitly
/// (discrete or continuous without delay), so every discrete caller reads as before.
struct TrackingPlant {
  sim::StateSpace model;                  ///< SISO, D = 0; discrete (input_delay_samples) or continuous (ts_s = 0)
  int delay_samples = 0;                  ///< continuous model only: input delay in controller samples, >= 0
  sim::ContinuousSimulatorOptions cvode;  ///< continuous model only: CVODE tolerances
  TrackingPlant() = default;
  TrackingPlant(const sim::StateSpace& m) : model(m) {}  // NOLINT(google-explicit-constructor): see above
  TrackingPlant(const sim::StateSpace& continuous, int delay, const sim::ContinuousSimulatorOptions& options)
      : model(continuous), delay_samples(delay), cvode(options) {}
};

/// Closed loop: plant from rest at 0, actuator (nullptr: v = u) at rest at 0; per sample k
///   y = H xi, u = U_ff(k) - K xi_hat - k_i xi_i (35), v = actuator(u),
///   estimator (19)-(20) with (u, y), xi_i += y - y_ref(k), xi = Phi xi + Gamma v
/// for a discrete plant (D = 0, its input delay appended as states). A continuous plant gets
/// u[k - delay_samples] (0 before) held over [t_k, t_k+1] through the actuator (its continuous
/// mode: a slew limit ramps within the interval instead of stepping; saturation of a held command
/// is the same), y[k] = C x(t_k), and v_v(k) = the actuator output at the edge t_{k+n_d} where
/// u[k] reaches it (as the discrete run records it); the run lasts total + delay_samples samples.
/// Settling of segment j: StepMetrics from the previous setpoint (0 for the first) to y_ref_j,
/// time from the segment start. Throws InputError (sizes, not SISO, D != 0, sample times of a
/// discrete plant and G_1 differ, empty sequence, CVODE options) and NumericalError "CVODE failed
/// on the truth plant" (value: CVODE's flag name).
ClosedLoopRun SimulateSetpoints(const TrackingPlant& plant, const sim::Actuator* actuator,
                                const TrackingController& controller,
                                const std::vector<SetpointSegment>& segments,
                                const TrackingSimOptions& options = {});

/// Fig. 5 sweep: the first step of linear feedback for each size, threshold = smallest size whose
/// response breaks down (never settles, or settles later than breakdown_factor times the same
/// step on the same plant without the actuator).
struct StepSweepResult {
  std::vector<double> step;                        ///< step sizes (units of y)
  std::vector<std::optional<double>> settling_time_s;            ///< with the actuator
  std::vector<std::optional<double>> reference_settling_time_s;  ///< without the actuator
  std::vector<double> max_abs_du_v;                ///< commanded slew peak per size
  std::optional<double> threshold;                 ///< nullopt: no breakdown in the sweep
};
StepSweepResult SweepFirstStep(const TrackingPlant& plant, const sim::Actuator* actuator,
                               const TrackingController& controller, const std::vector<double>& steps,
                               int samples, double breakdown_factor = 2.0,
                               const TrackingSimOptions& options = {});

/// Sec. III-A check: the full estimator (13) on G_2 with L = [L_1; 0] and the delay-structured
/// estimator (19)-(20) driven by the same (u, y) records; returns max_k ||xi_full - xi_struct||_inf
/// / max(1, max_k ||xi_full||_inf). Throws InputError (sizes).
double EstimatorMismatch(const sim::StateSpace& g1, const Eigen::VectorXd& L1, const Eigen::VectorXd& u,
                         const Eigen::VectorXd& y);

}  // namespace spm::design
