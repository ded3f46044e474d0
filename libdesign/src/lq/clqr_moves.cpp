#include "spm/design/lq/clqr_moves.h"

#include <algorithm>
#include <cmath>

#include "spm/sim/errors.h"

namespace spm::design {

ClqrMoveSequence SolveClqrMoves(const sim::StateSpace& g1, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                const std::vector<double>& setpoints, const ClqrOptions& options,
                                const Eigen::MatrixXd& K) {
  Require(!setpoints.empty(), "SolveClqrMoves setpoints", setpoints.size(), "at least one setpoint");
  ClqrMoveSequence sequence;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(g1.NumStates());
  double u_before = 0.0, from = 0.0;
  for (double y_ref : setpoints) {
    ClqrMove move;
    move.problem = ClqrProblem{g1.A, g1.B, g1.C, Q, R, Eigen::MatrixXd(), x0, y_ref};
    move.problem.u_prev_v = u_before;  // u(-1) of the k = 0 slew (ClqrOptions::slew_from_previous_input)
    move.y_from = from;
    move.u_before_v = u_before;
    move.solution = SolveClqr(move.problem, options);
    if (!move.solution.Ok()) {
      sequence.moves.push_back(std::move(move));
      return sequence;
    }
    const ClqrSolution& sol = move.solution;
    move.trajectory = BuildSetpointTrajectory(g1, sol, x0, u_before, K);
    for (Eigen::Index k = 0; k < sol.u.size(); ++k) {
      move.max_abs_du_v = std::max(move.max_abs_du_v, std::abs(sol.u(k) - (k ? sol.u(k - 1) : u_before)));
    }
    move.first_step_v = std::abs(sol.u(0) - u_before);
    x0 = sol.x_ss;
    u_before = sol.u_ss;
    from = y_ref;
    sequence.moves.push_back(std::move(move));
  }
  return sequence;
}

}  // namespace spm::design
