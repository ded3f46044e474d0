#pragma once
// Continuous-time simulation of a linear plant driven through actuator nonlinearities, with
// SUNDIALS CVODE (BDF, dense direct linear solver) or, when the actuator allows it, the exact
// sampled-data step of the linear part between the sample edges.
#include <Eigen/Dense>
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "spm/sim/actuators.h"
#include "spm/sim/enum_names.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::sim {

/// How ContinuousSimulator integrates a sample interval [t_k, t_k+1] (the edge handling and the
/// recorded rows are the same for both).
enum class ContinuousIntegrator {
  /// CVODE BDF from the edge's state to t_k+1, to options' tolerances; any actuator.
  kCvode,
  /// Exact sampled-data step: with u held, the actuator's held-constant prefix outputs a constant
  /// s_k and its other states are frozen, while w = [x; z_l] (plant and linear-suffix states,
  /// SplitForZeroOrderHold) obeys w' = A_w w + B_w s_k, so w(t_k+1) = Ad w(t_k) + Bd s_k with
  /// [Ad Bd] = C2dZoh of (A_w, B_w) over ts_s (one matrix exponential per run). Exact up to
  /// round-off and the exponential's accuracy; needs every actuator element held-constant or
  /// linear (no finite slew rate). CVODE options are not used.
  kExactZoh,
};
constexpr std::array<EnumName<ContinuousIntegrator>, 2> EnumNames(ContinuousIntegrator) {
  return {{{ContinuousIntegrator::kCvode, "cvode"}, {ContinuousIntegrator::kExactZoh, "exact_zoh"}}};
}

/// Options of ContinuousSimulator (CVODE tolerances and limits).
struct ContinuousSimulatorOptions {
  double rel_tol = 1e-8;            ///< CVODE relative tolerance, in [1e-14, 1e-2]
  double abs_tol = 1e-10;           ///< CVODE absolute tolerance (every state), in the state unit, > 0
  int max_steps_per_sample = 20000; ///< CVODE steps allowed within one sample interval (mxstep), >= 1
  int max_order = 5;                ///< largest BDF order, 1..5
  double rest_input_v = 0.0;        ///< the command held before t = 0 (actuator rest state), V, finite

  void Validate() const {
    Require(rel_tol >= 1e-14 && rel_tol <= 1e-2, "ContinuousSimulatorOptions::rel_tol", rel_tol,
            "1e-14 <= rel_tol <= 1e-2");
    Require(abs_tol > 0.0 && std::isfinite(abs_tol), "ContinuousSimulatorOptions::abs_tol", abs_tol,
            "abs_tol > 0, finite");
    Require(max_steps_per_sample >= 1, "ContinuousSimulatorOptions::max_steps_per_sample",
            max_steps_per_sample, "max_steps_per_sample >= 1");
    Require(max_order >= 1 && max_order <= 5, "ContinuousSimulatorOptions::max_order", max_order,
            "1 <= max_order <= 5");
    Require(std::isfinite(rest_input_v), "ContinuousSimulatorOptions::rest_input_v", rest_input_v,
            "finite");
  }
  template <class V>
  void VisitFields(V&& v) {
    v("rel_tol", rel_tol, "", "CVODE relative tolerance, [1e-14, 1e-2]");
    v("abs_tol", abs_tol, "", "CVODE absolute tolerance on every state, > 0");
    v("max_steps_per_sample", max_steps_per_sample, "", "CVODE steps allowed per sample interval, >= 1");
    v("max_order", max_order, "", "largest BDF order, 1..5");
    v("rest_input_v", rest_input_v, "V", "command held before t = 0 (actuator rest state)");
  }
};

/// Outcome of the integration. kSolverFailure carries CVODE's own return flag.
enum class SimulationStatus { kSuccess, kSolverFailure };

/// Trajectories at the sample instants t_k = k ts_s, k = 0..N-1 (fewer rows on failure: the
/// samples reached before it).
struct ContinuousSimulationResult {
  SimulationStatus status = SimulationStatus::kSuccess;
  int solver_flag = 0;               ///< CVODE return flag of the failing call (0 = CV_SUCCESS)
  std::string solver_flag_name;      ///< CVodeGetReturnFlagName of it ("CV_SUCCESS" on success)
  std::string solver_message;        ///< CVODE's last error message (not printed), empty if none
  int failed_interval = -1;          ///< k of the interval [t_k, t_k+1] that failed, -1 if none
  long num_steps = 0;                ///< CVODE steps taken in total (0 with kExactZoh)
  Eigen::VectorXd t_s;               ///< N sample instants, s
  Eigen::MatrixXd y;                 ///< N x p, y(t_k) = C x(t_k) + D v(t_k+)
  Eigen::MatrixXd x;                 ///< N x n plant states x(t_k)
  Eigen::MatrixXd v;                 ///< N x m actuator outputs v(t_k+) (after the edge)
  Eigen::MatrixXd z;                 ///< N x (sum of actuator states) z(t_k+), channels in order
  bool Ok() const { return status == SimulationStatus::kSuccess; }
};

/// Simulates x' = A x + B v, y = C x + D v with v_j = N_j[u_j](t) for a continuous plant
/// (ts_s = 0; its time unit must be seconds), where N_j is a copy of the actuator for input j
/// (or v = u without one) and u is given as samples held by zero-order hold at ts_s.
/// At each sample edge t_k the actuators apply the input jump (Actuator::BeginInterval); then,
/// with ContinuousIntegrator::kCvode, CVODE is re-initialized (CVodeReInit: the right-hand side
/// is discontinuous there) and integrates to the stop time t_k+1 (CVodeSetStopTime), BDF with
/// SUNDenseMatrix / SUNLinSol_Dense and a difference-quotient Jacobian; with kExactZoh the
/// interval is the exact discrete step of ContinuousIntegrator::kExactZoh. The state is [x; z]
/// (z: actuator ODE states). Actuators start at rest for options.rest_input_v.
class ContinuousSimulator {
 public:
  /// actuator may be null (v = u); it is cloned once per plant input.
  /// Throws InputError for an invalid or discrete plant, invalid options, or with kExactZoh an
  /// actuator SplitForZeroOrderHold refuses (named element).
  explicit ContinuousSimulator(const StateSpace& plant, const Actuator* actuator = nullptr,
                               const ContinuousSimulatorOptions& options = {},
                               ContinuousIntegrator integrator = ContinuousIntegrator::kCvode);

  /// Runs the simulation for u (N x m samples, finite), sample time ts_s (> 0, s), initial plant
  /// state x0 (n entries, or empty for zero). CVODE integration failures are returned as
  /// status kSolverFailure with CVODE's flag (never thrown); set-up failures of SUNDIALS (memory)
  /// throw NumericalError. Throws InputError for bad sizes, ts_s or non-finite input.
  ContinuousSimulationResult Simulate(const Eigen::MatrixXd& u, double ts_s,
                                      const Eigen::VectorXd& x0 = Eigen::VectorXd());

  /// A sampled feedback law: given the sample index k and the measurement y[k] = C x(t_k)
  /// (p entries), writes the input u[k] (m entries) held over [t_k, t_k+1].
  using FeedbackLaw = std::function<void(Eigen::Index k, const Eigen::VectorXd& y, Eigen::VectorXd& u)>;

  /// Closed-loop run of num_samples samples: at each t_k the law maps y[k] = C x(t_k) to u[k],
  /// then the interval is integrated as in Simulate (same edge handling, same result rows; the
  /// recorded u is result.v's input, the law's own state is the caller's). Preconditions: the
  /// plant is strictly proper (D = 0, so y[k] does not depend on u[k]). CVODE failures are a
  /// status as in Simulate. Throws InputError (D != 0, bad ts_s / x0, an empty law, a law that
  /// returns a wrong-sized or non-finite u) and whatever the law throws.
  ContinuousSimulationResult SimulateFeedback(const FeedbackLaw& law, Eigen::Index num_samples, double ts_s,
                                              const Eigen::VectorXd& x0 = Eigen::VectorXd());

  int NumActuatorStates() const;

 private:
  ContinuousSimulationResult Run(Eigen::Index num_samples, double ts_s, const Eigen::VectorXd& x0,
                                 const FeedbackLaw& input);
  StateSpace plant_;
  std::vector<std::unique_ptr<Actuator>> actuators_;  // empty or one per input
  ContinuousSimulatorOptions options_;
  ContinuousIntegrator integrator_ = ContinuousIntegrator::kCvode;
  std::vector<ZeroOrderHoldSplit> splits_;  // kExactZoh: one per actuator, pointing into actuators_
};

}  // namespace spm::sim
