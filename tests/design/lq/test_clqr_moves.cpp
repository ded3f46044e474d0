// A setpoint sequence of constrained-LQR moves (design::SolveClqrMoves): the state handed from
// one move to the next (x_ss and u_ss of the previous setpoint, computed here by another
// factorization), each move equal to SolveClqr by hand from that state, the constraints (28d)-(28e)
// and the reported slew peaks recomputed from the inputs, the delay line holding the previous
// output, and the stop at an infeasible setpoint.
#include <gtest/gtest.h>

#include <cmath>

#include "compare_matrices.h"
#include "spm/design/lq/clqr_moves.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kTs = 4e-5;
constexpr int kDelay = 3;
constexpr double kStateTol = 1e-9;      // x_ss by two LU factorizations of I - A (rounding level)
// The move solved by hand from a state equal to kStateTol: the QP's solution moves by as much
// (well-conditioned, R = 1), far below SolveClqr's own tolerance.
constexpr double kHandTol = 1e-7;
constexpr double kConstraintTol = 1e-8; // SolveClqr's accepted feasibility (ClqrOptions::feasibility_tol)

// A 4-state G_1 with one lightly damped mode, unit DC gain, ZOH at 25 kHz, n_d = 3.
sim::StateSpace G1() {
  sim::StateSpace g = sim::C2dZoh(sim::ZpkToStateSpace(test::UnitDcGainZpk({30.0, 2000.0}, {{500.0, 0.02}}, {}, {})), kTs);
  g.input_delay_samples = kDelay;
  return g;
}

MatrixXd Q(const sim::StateSpace& g) {
  return 100.0 * g.C.transpose() * g.C + 1e-4 * MatrixXd::Identity(g.NumStates(), g.NumStates());
}

ClqrOptions Options(bool slew_from_previous_input) {
  ClqrOptions o;
  o.horizon = 60;  // short: the moves need not settle for these checks (fast test)
  o.u_max_v = 10.0;
  o.slew_max_v_per_sample = 0.2;
  o.slew_from_previous_input = slew_from_previous_input;
  return o;
}

TEST(ClqrMoves, EachMoveStartsAtThePreviousSteadyStateAndEqualsSolvingItByHand) {
  const auto g = G1();
  const MatrixXd R = MatrixXd::Constant(1, 1, 1.0);
  const std::vector<double> setpoints = {3.0, -2.0};
  const auto seq = SolveClqrMoves(g, Q(g), R, setpoints, Options(false));
  ASSERT_TRUE(seq.Ok());
  ASSERT_EQ(seq.moves.size(), 2u);
  // Move 1 from rest.
  EXPECT_TRUE(test::CompareMatrices(seq.moves[0].problem.x0, VectorXd::Zero(g.NumStates()), 0.0));
  EXPECT_EQ(seq.moves[0].u_before_v, 0.0);
  EXPECT_EQ(seq.moves[0].y_from, 0.0);
  // Move 2 from move 1's steady state: x_ss = (I - A)^-1 B u_ss, u_ss = y / (C (I - A)^-1 B).
  const auto lu = (MatrixXd::Identity(g.NumStates(), g.NumStates()) - g.A).fullPivLu();
  const VectorXd xb = lu.solve(g.B);
  const double u_ss1 = setpoints[0] / (g.C * xb)(0);
  EXPECT_NEAR(seq.moves[1].u_before_v, u_ss1, kStateTol);
  EXPECT_NEAR(seq.moves[1].problem.u_prev_v, u_ss1, kStateTol);
  EXPECT_TRUE(test::CompareMatrices(seq.moves[1].problem.x0, xb * u_ss1, kStateTol));
  EXPECT_EQ(seq.moves[1].y_from, setpoints[0]);
  // By hand: the same problem built here from that state.
  ClqrProblem pb{g.A, g.B, g.C, Q(g), R, MatrixXd(), xb * u_ss1, setpoints[1]};
  pb.u_prev_v = u_ss1;
  const ClqrSolution hand = SolveClqr(pb, Options(false));
  ASSERT_TRUE(hand.Ok()) << hand.message;
  EXPECT_TRUE(test::CompareMatrices(seq.moves[1].solution.u, hand.u, kHandTol));
  EXPECT_NEAR(seq.moves[1].solution.cost, hand.cost, kHandTol * std::max(1.0, std::abs(hand.cost)));
}

TEST(ClqrMoves, TheConstraintsHoldAndTheReportedSlewPeaksAreThoseOfTheInputs) {
  const auto g = G1();
  for (bool first_step : {false, true}) {
    const ClqrOptions o = Options(first_step);
    const auto seq = SolveClqrMoves(g, Q(g), MatrixXd::Constant(1, 1, 1.0), {3.0, -2.0, 1.0}, o);
    ASSERT_TRUE(seq.Ok());
    for (const ClqrMove& m : seq.moves) {
      const VectorXd& u = m.solution.u;
      ASSERT_EQ(u.size(), o.horizon);
      EXPECT_LE(u.cwiseAbs().maxCoeff(), o.u_max_v + kConstraintTol);
      double peak = std::abs(u(0) - m.u_before_v);
      for (Eigen::Index k = 1; k < u.size(); ++k) {
        EXPECT_LE(std::abs(u(k) - u(k - 1)), o.slew_max_v_per_sample + kConstraintTol) << k;
        peak = std::max(peak, std::abs(u(k) - u(k - 1)));
      }
      EXPECT_EQ(m.first_step_v, std::abs(u(0) - m.u_before_v));
      EXPECT_EQ(m.max_abs_du_v, peak);
      if (first_step) {
        EXPECT_LE(m.first_step_v, o.slew_max_v_per_sample + kConstraintTol);
      }
    }
  }
}

TEST(ClqrMoves, TheTrajectoryHoldsThePreviousSetpointWhileTheDelayLineEmpties) {
  // y*(k) = C x(k) depends on u(k - 1 - n_d): for k <= n_d only the held u(-1) = u_ss of the
  // previous setpoint has arrived, so y* stays at that setpoint.
  const auto g = G1();
  const auto seq = SolveClqrMoves(g, Q(g), MatrixXd::Constant(1, 1, 1.0), {3.0, -2.0}, Options(false));
  ASSERT_TRUE(seq.Ok());
  for (const ClqrMove& m : seq.moves) {
    ASSERT_EQ(m.trajectory.Y.size(), 60);
    for (int k = 0; k <= kDelay; ++k) EXPECT_NEAR(m.trajectory.Y(k), m.y_from, kStateTol) << k;
    EXPECT_EQ(m.trajectory.y_ss, m.solution.y_ref);
  }
}

TEST(ClqrMoves, TheSequenceStopsAtTheFirstInfeasibleSetpoint) {
  // Unit DC gain: 50 needs u_ss = 50 V beyond the 10 V box; the third move is not attempted.
  const auto g = G1();
  const auto seq = SolveClqrMoves(g, Q(g), MatrixXd::Constant(1, 1, 1.0), {3.0, 50.0, 1.0}, Options(false));
  EXPECT_FALSE(seq.Ok());
  ASSERT_EQ(seq.moves.size(), 2u);
  EXPECT_TRUE(seq.moves[0].solution.Ok());
  EXPECT_EQ(seq.moves[1].solution.status, ClqrStatus::kInfeasibleSetpoint);
  EXPECT_NEAR(seq.moves[1].solution.u_ss, 50.0, 1e-9);
  EXPECT_EQ(seq.moves[1].trajectory.Y.size(), 0);
}

TEST(ClqrMoves, NoSetpointIsAnInputError) {
  const auto g = G1();
  EXPECT_THROW(SolveClqrMoves(g, Q(g), MatrixXd::Constant(1, 1, 1.0), {}, Options(false)), InputError);
}

}  // namespace
}  // namespace spm::design
