#pragma once
// A setpoint sequence of constrained-LQR moves (Braker & Pao Sec. IV-B): each move's problem (28)
// starts where the previous one is headed, x^i(0) = x^{i-1}_ss and u(-1) = u^{i-1}_ss (from rest:
// 0 and 0), and its optimal inputs give the setpoint trajectory (31)-(33) on G_2.
#include <Eigen/Dense>
#include <vector>

#include "spm/design/lq/clqr.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// One move of the sequence: its problem (with the handed-over state), the solution, its
/// trajectory and the input peaks of the plan.
struct ClqrMove {
  ClqrProblem problem;           ///< (28) of this move: x0 and u_prev_v handed over from the previous move
  ClqrSolution solution;         ///< SolveClqr(problem, options)
  SetpointTrajectory trajectory; ///< BuildSetpointTrajectory from x0, u(-1); empty when !solution.Ok()
  double y_from = 0.0;           ///< the setpoint the move starts from (0 from rest), units of y
  double u_before_v = 0.0;       ///< u(-1): the input held before the move (previous u_ss, 0 from rest), V
  double max_abs_du_v = 0.0;     ///< max_k |u(k) - u(k-1)|, k = 0..N-1 with u(-1) = u_before_v, V
  double first_step_v = 0.0;     ///< |u(0) - u(-1)|, V
};

/// The moves of SolveClqrMoves in order; it stops at the first move that fails.
struct ClqrMoveSequence {
  std::vector<ClqrMove> moves;   ///< one per setpoint solved; the last is the failed one when !Ok()
  /// true when every setpoint was solved (status kSuccess)
  bool Ok() const { return !moves.empty() && moves.back().solution.Ok(); }
};

/// Solves (28) for each setpoint of `setpoints` in order on G_1 = {A, B, C} of `g1` with weights
/// Q (n_s x n_s) and R (1 x 1), from rest (x0 = 0, u(-1) = 0); move i + 1 starts from move i's
/// steady state x_ss and u_ss. Each successful move's trajectory is built on G_2 = G_1 z^-n_d
/// (g1.input_delay_samples) with the tracking gain K (1 x (n_s + n_d), or empty: no U_ff).
/// Stops at the first move whose status is not kSuccess (kInfeasibleSetpoint, kSolverFailed, ...)
/// and returns the moves so far, that one included (no trajectory): the caller reads its status.
/// Throws InputError (empty setpoints, and what SolveClqr / BuildSetpointTrajectory throw),
/// NumericalError from SolveClqr's DARE.
ClqrMoveSequence SolveClqrMoves(const sim::StateSpace& g1, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                const std::vector<double>& setpoints, const ClqrOptions& options,
                                const Eigen::MatrixXd& K = Eigen::MatrixXd());

}  // namespace spm::design
