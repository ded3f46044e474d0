#pragma once
// Constrained finite-horizon LQR of Braker & Pao Sec. IV, eqs. (24)-(36), in the error
// coordinates of G_1 (x_e = x - x_ss, u_bar = u - u_ss):
//   min  sum_{k=0}^{N-1} x_e(k)^T Q x_e(k) + u_bar(k)^T R u_bar(k) + x_e(N)^T Q_p x_e(N)   (28a)
//   s.t. x_e(k+1) = A x_e(k) + B u_bar(k), x_e(0) = x(0) - x_ss                           (28b,c)
//        -u_max - u_ss <= u_bar(k) <= u_max - u_ss,  k = 0..N-1                            (28d)
//        |u_bar(k) - u_bar(k-1)| <= du_max,          k = 1..N-1 (optionally k = 0..N-1)    (28e)
// where the optional k = 0 pair (ClqrOptions::slew_from_previous_input; the paper leaves each
// move's first step free) bounds the step from the input applied just before the move,
// u_bar(-1) = u_prev - u_ss (ClqrProblem::u_prev_v: the previous setpoint's u_ss, 0 from rest);
// solved by Ipopt (C++ TNLP) either on the sparse formulation (states as variables, banded KKT)
// or on the dense condensed QP (29)-(30); the QP's Hessian and constraint Jacobians are
// constant and declared so (hessian_constant, jac_c_constant, jac_d_constant). A third path,
// "riccati", needs no Ipopt: a Mehrotra primal-dual interior-point method that keeps the dynamics
// exact and solves each Newton system as an LQ problem by a backward Riccati recursion on the
// state [x_e(k); u_bar(k-1)] (the slew barrier couples consecutive inputs; with the k = 0 pair
// the first stage has the known u_bar(-1)), O(N n^3) per iteration
// (libdesign/src/lq/clqr_riccati_ipm.h); the same KKT and constraint checks apply.
// The optimal inputs are then applied open loop to G_2 (delay included) to give the setpoint
// trajectory (Xi, Y, U) of (31)-(33) and the feedforward U_ff = U + K Xi of (36).
#include <array>
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "spm/sim/enum_names.h"
#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// How (28) is solved (ClqrOptions::formulation).
enum class ClqrFormulation { kSparse, kDense, kRiccati };
/// The TOML spelling of each ClqrFormulation (results.json and messages use the same).
constexpr std::array<EnumName<ClqrFormulation>, 3> EnumNames(ClqrFormulation) {
  return {{{ClqrFormulation::kSparse, "sparse"}, {ClqrFormulation::kDense, "dense"}, {ClqrFormulation::kRiccati, "riccati"}}};
}

/// Options of the constrained LQR (section "clqr" of a study).
struct ClqrOptions {
  int horizon = 400;                    ///< N, samples (paper: 400); > 0
  double u_max_v = 10.0;                ///< input saturation u_max (V), C300 input +-10 V; > 0
  /// Slew limit (du)_max (V per sample) of (28e); the paper gives no number (a 100 mA current
  /// limit of the C300); the study sets it. > 0.
  double slew_max_v_per_sample = 0.5;
  /// "sparse" (Ipopt, states as variables), "dense" (Ipopt on (29)-(30)) or "riccati" (structured
  /// Mehrotra interior-point method, each Newton step an LQ problem solved by a Riccati recursion)
  ClqrFormulation formulation = ClqrFormulation::kSparse;
  /// Bound the first step too: |u_bar(0) - u_bar(-1)| <= (du)_max, u_bar(-1) = u_prev - u_ss with
  /// u_prev = ClqrProblem::u_prev_v (the input applied just before the move), i.e. (28e) for
  /// k = 0..N-1. false = the paper's (28e), k = 1..N-1: the first step of each move is free.
  bool slew_from_previous_input = false;
  double tol = 1e-10;                   ///< Ipopt tol (scaled NLP error); (0, 1e-4]
  int max_iterations = 200;             ///< Ipopt max_iter, or the riccati interior point's limit; >= 1
  double kkt_tol = 1e-8;                ///< accepted relative KKT residual (checked after the solve); > 0
  double feasibility_tol = 1e-8;        ///< accepted constraint violation (V, and dynamics residual); > 0
  int print_level = 0;                  ///< Ipopt print_level; [0, 12]

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("horizon", horizon, "", "horizon N in samples (paper: 400); > 0");
    v("u_max_v", u_max_v, "V", "input saturation u_max of (25)-(26); > 0");
    v("slew_max_v_per_sample", slew_max_v_per_sample, "V", "slew-rate limit (du)_max of (28e) per sample; > 0");
    v("formulation", formulation, "", "QP formulation: sparse or dense (Ipopt), riccati (structured interior point)");
    v("slew_from_previous_input", slew_from_previous_input, "",
      "also bound the first step |u(0) - u(-1)| by the slew limit (u(-1): the input before the move); false = the paper's (28e), k = 1..N-1");
    v("tol", tol, "", "Ipopt convergence tolerance");
    v("max_iterations", max_iterations, "", "Ipopt iteration limit");
    v("kkt_tol", kkt_tol, "", "accepted relative KKT residual of the returned solution");
    v("feasibility_tol", feasibility_tol, "V", "accepted constraint violation of the returned solution");
    v("print_level", print_level, "", "Ipopt print level (0 = silent)");
  }
};

/// Data of problem (28) for one setpoint move.
struct ClqrProblem {
  Eigen::MatrixXd A, B, C;  ///< G_1 = {A, B, C, 0} (n_s states, SISO, no delay in the dynamics)
  Eigen::MatrixXd Q;        ///< state weight, n_s x n_s, Q = Q^T >= 0
  Eigen::MatrixXd R;        ///< input weight, 1 x 1, > 0
  Eigen::MatrixXd Q_p;      ///< terminal weight; empty = stabilizing DARE solution of (A, B, Q, R)
  Eigen::VectorXd x0;       ///< x(0) (non-error coordinates), n_s
  double y_ref = 0.0;       ///< setpoint (output units, um for the stage)
  /// u(-1): the input applied just before the move (V; the previous setpoint's u_ss, 0 from rest),
  /// finite. Used only with ClqrOptions::slew_from_previous_input (the k = 0 slew of (28e)).
  double u_prev_v = 0.0;
};

enum class ClqrStatus {
  kSuccess = 0,
  kInfeasibleSetpoint,  ///< |u_ss| > u_max: the setpoint cannot be held (stage: exit 1)
  kSolverFailed,        ///< the solver did not converge (ClqrSolution::solver: its status and own code)
  kCheckFailed,         ///< Ipopt converged but the KKT / feasibility checks exceed the tolerances
  /// slew_from_previous_input with |u_prev| >= u_max + (du)_max: no u(0) within the box is
  /// (strictly) within the slew limit of the previous input
  kInfeasibleFirstStep,
};
const char* ToString(ClqrStatus status);

/// Solution of (28) and the checks done on it.
struct ClqrSolution {
  ClqrStatus status = ClqrStatus::kSuccess;
  std::string message;           ///< reason when status != kSuccess (names setpoint, u_ss, limit)
  /// The solver's report: sparse / dense: Ipopt's ApplicationReturnStatus and name
  /// (Solve_Succeeded, Solved_To_Acceptable_Level accepted); riccati: the interior point's code
  /// (detail::RiccatiIpmCode: 0 converged, 1 iteration_limit, 2 step_collapsed, 3 stalled at the
  /// rounding level = kAcceptable, the best iterate, accepted when the checks pass); iterations;
  /// primal_residual = max(box, slew, dynamics) violation, dual_residual = kkt_residual.
  /// status kInfeasible (not run) for kInfeasibleSetpoint and kInfeasibleFirstStep.
  sim::SolverReport solver;
  std::string formulation;       ///< "sparse", "dense" or "riccati"
  double y_ref = 0.0;            ///< setpoint
  double u_ss = 0.0;             ///< steady-state input u_ss = y_ref / (C (I - A)^-1 B)  (V)
  Eigen::VectorXd x_ss;          ///< (I - A)^-1 B u_ss
  Eigen::MatrixXd Q_p;           ///< terminal weight used
  Eigen::VectorXd u_bar;         ///< N optimal inputs in error coordinates
  Eigen::VectorXd u;             ///< N inputs u = u_bar + u_ss (V)
  Eigen::MatrixXd x_e;           ///< (N + 1) x n_s error states x_e(0..N) (rows)
  double cost = 0.0;             ///< (28a)
  double kkt_residual = 0.0;     ///< ||grad f + J^T lambda - z_L + z_U||_inf / max(1, ||grad f||_inf)
  double complementarity = 0.0;  ///< max |multiplier * slack| over the inequalities
  /// riccati: kkt_residual and complementarity are those of least-squares multipliers on the
  /// active set (the interior point's own had not reached the tolerance when u had converged)
  bool multipliers_polished = false;
  double max_box_violation = 0.0;   ///< max violation of (28d) (V)
  double max_slew_violation = 0.0;  ///< max violation of (28e) (V; k = 0 included with slew_from_previous_input)
  double dynamics_residual = 0.0;   ///< max |x_e(k+1) - A x_e(k) - B u_bar(k)|
  int num_box_active = 0;        ///< inputs within 1e-6 V of a bound
  int num_slew_active = 0;       ///< slews within 1e-6 V of the limit (k = 0 included with slew_from_previous_input)
  double solve_time_ms = 0.0;    ///< wall time of the Ipopt solve
  /// riccati: floating-point operations of one interior-point iteration, counted from the
  /// operation sizes (Mflop); 0 for the Ipopt formulations
  double mflop_per_iteration = 0.0;
  bool Ok() const { return status == ClqrStatus::kSuccess; }
};

/// Solves (28) with Ipopt (formulation sparse / dense) or the structured interior-point method
/// (riccati). u_ss from the DC gain of G_1 (C (I - A)^-1 B != 0 required);
/// Q_p from SolveDare when empty. When |u_ss| > u_max the QP is infeasible and status
/// kInfeasibleSetpoint is returned (message: setpoint, u_ss, limit) without solving; likewise
/// kInfeasibleFirstStep when slew_from_previous_input and |u_prev| >= u_max + (du)_max (the
/// interior point needs an admissible u(0) strictly within (du)_max of u_prev).
/// Sizes as in ClqrProblem. Throws InputError (options, sizes, Q/R not symmetric semi/definite,
/// zero DC gain, pole at z = 1, u_prev_v not finite), NumericalError when the DARE for Q_p fails.
ClqrSolution SolveClqr(const ClqrProblem& problem, const ClqrOptions& options = {});

/// Finite-horizon unconstrained LQR by the backward Riccati recursion
///   P_N = Q_p, K_k = (R + B^T P_{k+1} B)^-1 B^T P_{k+1} A, P_k = Q + A^T P_{k+1} (A - B K_k),
/// and the optimal trajectory from x_e(0): u_bar(k) = -K_k x_e(k). The closed form of (28)
/// without (28d)-(28e). Returns u_bar (N) and x_e ((N + 1) x n) via the out parameters, and the
/// optimal cost x_e(0)^T P_0 x_e(0).
double FiniteHorizonLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const Eigen::MatrixXd& Q_p, const Eigen::VectorXd& x_e0,
                        int horizon, Eigen::VectorXd* u_bar, Eigen::MatrixXd* x_e);

/// Condensed QP (29)-(30): (1/2) U^T Hc U + (M x_e(0))^T U with Hc = 2 (Gamma^T Qbar Gamma + Rbar),
/// M x_e(0) = 2 Gamma^T Qbar Phi x_e(0) (Qbar = diag(Q, ..., Q, Q_p) over x_e(1..N)); built by
/// forward impulse responses and adjoint (backward) sweeps in O(N^2 n^2), no N n x N matrix.
struct CondensedQp {
  Eigen::MatrixXd H;       ///< N x N
  Eigen::VectorXd g;       ///< M x_e(0), N
  double constant = 0.0;   ///< the cost at U = 0 (so that (28a) = (1/2) U^T H U + g^T U + constant)
};
CondensedQp CondenseClqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                         const Eigen::MatrixXd& R, const Eigen::MatrixXd& Q_p, const Eigen::VectorXd& x_e0,
                         int horizon);

/// Setpoint trajectory (31)-(33) on G_2 and the feedforward (36).
struct SetpointTrajectory {
  Eigen::MatrixXd Xi;      ///< N x (n_s + n_d): xi*(k), k = 0..N-1 (rows)
  Eigen::VectorXd Y;       ///< N: y*(k) = H xi*(k)
  Eigen::VectorXd U;       ///< N: u*(k) = u_bar(k) + u_ss
  Eigen::VectorXd U_ff;    ///< N: U_k + K Xi_k (36) (empty when no K was given)
  Eigen::VectorXd xi_ss;   ///< steady state of G_2: [x_ss; u_ss 1_{n_d}]
  double y_ss = 0.0;       ///< y_ref
  double u_ff_ss = 0.0;    ///< u_ss + K xi_ss: feedforward after the buffer is exhausted (Sec. IV-B)
};

/// Applies the optimal inputs open loop to G_2 = G_1 z^-n_d from xi(0) = [x(0); u_before 1_{n_d}]
/// (the delay line holds the input applied before the move: u_ss of the previous setpoint).
/// g1: discrete SISO G_1 with input_delay_samples = n_d; K: 1 x (n_s + n_d) state gain of the
/// tracking law (34)-(35) (the xi part of K_aug), or empty.
/// Throws InputError (sizes, model).
SetpointTrajectory BuildSetpointTrajectory(const sim::StateSpace& g1, const ClqrSolution& solution,
                                           const Eigen::VectorXd& x0, double u_before_v,
                                           const Eigen::MatrixXd& K = Eigen::MatrixXd());

}  // namespace spm::design
