// Every libdesign solver in the one report convention (sim::SolverReport): the CLQR's Ipopt
// formulations and its Riccati interior point, the DARE, the inverse LQR's Ipopt and NLopt paths,
// each on a case whose outcome is known: converged with its residual below the tolerance on a
// well-posed problem (the residual recomputed here), max_iterations with an iteration cap of 1,
// infeasible on an infeasible CLQR.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "spm/design/lq/clqr.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/solver_report.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sim::SolverStatus;

// A lightly damped 2-state mode (x(k+1) = A x + B u, y = x_0), DC gain 1 / (1 - a11 - ...) != 0.
ClqrProblem SmallProblem(double y_ref) {
  ClqrProblem p;
  p.A = (MatrixXd(2, 2) << 1.9, -0.95, 1.0, 0.0).finished();
  p.B = (MatrixXd(2, 1) << 1.0, 0.0).finished();
  p.C = (MatrixXd(1, 2) << 0.02, 0.02).finished();
  p.Q = 10.0 * p.C.transpose() * p.C + 1e-6 * MatrixXd::Identity(2, 2);
  p.R = MatrixXd::Constant(1, 1, 1.0);
  p.x0 = VectorXd::Zero(2);
  p.y_ref = y_ref;
  return p;
}

ClqrOptions SmallOptions(const char* formulation) {
  ClqrOptions o;
  o.horizon = 60;
  o.u_max_v = 10.0;
  o.slew_max_v_per_sample = 0.2;
  o.formulation = *spm::ParseEnum<ClqrFormulation>(formulation);  // a name of the table, spelled as in TOML
  return o;
}

/// max(box, slew, dynamics) violation of a solution, recomputed from its inputs and states.
double Violation(const ClqrProblem& p, const ClqrOptions& o, const ClqrSolution& s) {
  double v = 0.0;
  for (Eigen::Index k = 0; k < s.u.size(); ++k) {
    v = std::max(v, std::abs(s.u(k)) - o.u_max_v);
    if (k > 0) v = std::max(v, std::abs(s.u(k) - s.u(k - 1)) - o.slew_max_v_per_sample);
    const VectorXd r = s.x_e.row(k + 1).transpose() - p.A * s.x_e.row(k).transpose() - p.B * s.u_bar(k);
    v = std::max(v, r.lpNorm<Eigen::Infinity>());
  }
  return v;
}

TEST(SolverReports, EveryClqrFormulationConvergesOnAWellPosedMoveWithItsResidualsBelowTolerance) {
  const ClqrProblem p = SmallProblem(1.0);
  for (const char* f : {"sparse", "dense", "riccati"}) {
    const ClqrOptions o = SmallOptions(f);
    const ClqrSolution s = SolveClqr(p, o);
    ASSERT_TRUE(s.Ok()) << f << ": " << s.message;
    EXPECT_TRUE(s.solver.Ok()) << f << ": " << s.solver.native_name;
    EXPECT_GT(s.solver.iterations, 0) << f;
    EXPECT_LE(s.solver.primal_residual, o.feasibility_tol) << f;
    EXPECT_LE(Violation(p, o, s), o.feasibility_tol) << f;
    EXPECT_LE(s.solver.dual_residual, o.kkt_tol) << f;
  }
}

TEST(SolverReports, AClqrIterationCapOfOneIsReportedAsMaxIterations) {
  const ClqrProblem p = SmallProblem(1.0);
  for (const char* f : {"sparse", "dense", "riccati"}) {
    ClqrOptions o = SmallOptions(f);
    o.max_iterations = 1;
    const ClqrSolution s = SolveClqr(p, o);
    EXPECT_EQ(s.status, ClqrStatus::kSolverFailed) << f;
    EXPECT_EQ(s.solver.status, SolverStatus::kMaxIterations) << f << ": " << s.solver.native_name;
    EXPECT_EQ(s.solver.native_name, std::string(f) == "riccati" ? "iteration_limit" : "Maximum_Iterations_Exceeded") << f;
  }
}

TEST(SolverReports, ASetpointBeyondTheInputLimitIsReportedInfeasibleWithoutASolve) {
  // u_ss = y_ref / DC gain, DC gain = C (I - A)^-1 B = 0.04 / 0.05 = 0.8: y_ref = 9 needs 11.25 V > 10 V.
  const ClqrSolution s = SolveClqr(SmallProblem(9.0), SmallOptions("sparse"));
  EXPECT_EQ(s.status, ClqrStatus::kInfeasibleSetpoint);
  EXPECT_EQ(s.solver.status, SolverStatus::kInfeasible);
  EXPECT_FALSE(s.solver.Ok());
  EXPECT_EQ(s.solver.iterations, 0);
  EXPECT_EQ(s.solver.message, s.message);
}

// Scalar DARE a^2 p - p - a^2 b^2 p^2 / (r + b^2 p) + q = 0 with a = 2, b = 1, q = r = 1:
// p^2 - 4 p - 1 = 0, p = 2 + sqrt(5).
TEST(SolverReports, TheDareReportsConvergenceWithTheClosedFormResidual) {
  const MatrixXd A = MatrixXd::Constant(1, 1, 2.0), B = MatrixXd::Constant(1, 1, 1.0);
  const MatrixXd Q = MatrixXd::Constant(1, 1, 1.0), R = MatrixXd::Constant(1, 1, 1.0);
  for (RiccatiMethod m : {RiccatiMethod::kSchur, RiccatiMethod::kDoubling}) {
    const RiccatiResult dare = SolveDare(A, B, Q, R, {}, m);
    const sim::SolverReport r = dare.Report();
    EXPECT_EQ(r.status, SolverStatus::kConverged);
    EXPECT_EQ(r.native_name, "success");
    const double p = 2.0 + std::sqrt(5.0);
    EXPECT_NEAR(dare.P(0, 0), p, 1e-12 * p);
    EXPECT_LT(r.primal_residual, 1e-14);
  }
}

TEST(SolverReports, ADoublingIterationCapOfOneIsReportedAsMaxIterations) {
  RiccatiOptions o;
  o.sda_max_iterations = 1;
  const MatrixXd A = MatrixXd::Constant(1, 1, 2.0), B = MatrixXd::Constant(1, 1, 1.0);
  const MatrixXd I = MatrixXd::Identity(1, 1);
  const sim::SolverReport r = SolveDare(A, B, I, I, o, RiccatiMethod::kDoubling).Report();
  EXPECT_EQ(r.status, SolverStatus::kMaxIterations);
  EXPECT_EQ(r.native_name, "not_converged");
  EXPECT_EQ(r.iterations, 1);
}

TEST(SolverReports, BothInverseLqrPathsConvergeOnAReachableGainAndStopAtACapOfOne) {
  const ClqrProblem p = SmallProblem(1.0);
  const auto lqr = SolveDare(p.A, p.B, p.Q + 1e-2 * MatrixXd::Identity(2, 2), p.R);
  ASSERT_TRUE(lqr.Ok());
  const InverseLqrResult ok = InverseLqr(p.A, p.B, lqr.K);
  EXPECT_TRUE(ok.Ok()) << ok.message;
  EXPECT_TRUE(ok.ipopt.solver.Ok()) << ok.ipopt.solver.native_name;
  EXPECT_TRUE(ok.nlopt.solver.Ok()) << ok.nlopt.solver.native_name;
  EXPECT_LT(ok.ipopt.solver.primal_residual, 1e-8);
  InverseLqrOptions capped;
  capped.ipopt_max_iterations = 1;
  capped.nlopt_max_evaluations = 1;
  const InverseLqrResult stopped = InverseLqr(p.A, p.B, lqr.K, capped);
  EXPECT_EQ(stopped.ipopt.solver.status, SolverStatus::kMaxIterations) << stopped.ipopt.solver.native_name;
  EXPECT_EQ(stopped.nlopt.solver.status, SolverStatus::kMaxIterations) << stopped.nlopt.solver.native_name;
  EXPECT_EQ(stopped.nlopt.solver.native_name, "MAXEVAL_REACHED");
}

}  // namespace
}  // namespace spm::design
