// Constrained finite-horizon LQR (Braker & Pao (28)-(36)): KKT and constraint checks, the
// unconstrained case against the backward Riccati recursion, sparse vs dense formulations,
// condensation identity, infeasible setpoints, the optional slew bound on the first step
// (slew_from_previous_input) and the setpoint trajectory on G_2.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "clqr_stored_move.h"
#include "compare_matrices.h"
#include "spm/design/lq/clqr.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sim::Complex;

constexpr double kTs = 4e-5;
constexpr double kKktTol = 1e-8;        // the brief: KKT residual and constraints to 1e-8
constexpr double kAgreementTol = 1e-6;  // sparse vs dense, constrained vs closed form (brief)

// A 6-state lightly damped G_1 (two modes and two real poles), unit DC gain, ZOH at 25 kHz.
sim::StateSpace SmallG1(int delay) {
  sim::StateSpace g = sim::C2dZoh(
      sim::ZpkToStateSpace(test::UnitDcGainZpk({20.0, 2500.0}, {{350.0, 0.02}, {1000.0, 0.01}}, {22.0}, {{800.0, 0.03}})), kTs);
  g.input_delay_samples = delay;
  return g;
}

ClqrProblem MakeProblem(const sim::StateSpace& g, double y_ref) {
  ClqrProblem p;
  p.A = g.A;
  p.B = g.B;
  p.C = g.C;
  p.Q = 100.0 * g.C.transpose() * g.C + 1e-4 * MatrixXd::Identity(g.NumStates(), g.NumStates());
  p.R = MatrixXd::Constant(1, 1, 1.0);
  p.x0 = VectorXd::Zero(g.NumStates());
  p.y_ref = y_ref;
  return p;
}

TEST(Clqr, ConstrainedSolveSatisfiesKktAndConstraintsTo1e8) {
  const auto g = SmallG1(0);
  ClqrOptions opt;
  opt.slew_max_v_per_sample = 0.05;
  const auto sol = SolveClqr(MakeProblem(g, 7.0), opt);
  ASSERT_TRUE(sol.Ok()) << sol.message;
  std::cout << "sparse: " << sol.solver.iterations << " iterations, " << sol.solve_time_ms << " ms, active slews "
            << sol.num_slew_active << ", active bounds " << sol.num_box_active << "\n";
  EXPECT_LT(sol.kkt_residual, kKktTol);
  EXPECT_LE(sol.max_box_violation, kKktTol);
  EXPECT_LE(sol.max_slew_violation, kKktTol);
  EXPECT_LT(sol.dynamics_residual, kKktTol);
  EXPECT_GT(sol.num_slew_active, 0);  // the slew limit shapes the answer
  EXPECT_NEAR(sol.u_ss, 7.0, 1e-9);   // unit DC gain
  // The optimal cost does not exceed that of the feasible input u_bar = 0.
  const CondensedQp c = CondenseClqr(g.A, g.B, MakeProblem(g, 7.0).Q, MakeProblem(g, 7.0).R, sol.Q_p,
                                     -sol.x_ss, opt.horizon);
  EXPECT_LE(sol.cost, c.constant);
}

TEST(Clqr, UnconstrainedCaseEqualsTheBackwardRiccatiRecursion) {
  const auto g = SmallG1(0);
  auto pb = MakeProblem(g, 1.0);
  ClqrOptions opt;
  opt.horizon = 150;
  opt.u_max_v = 1e4;                  // inactive
  opt.slew_max_v_per_sample = 1e4;    // inactive
  for (int variant = 0; variant < 2; ++variant) {
    // variant 0: Q_p from the DARE (stationary gain); variant 1: Q_p = 10 Q (time-varying gains).
    if (variant == 1) pb.Q_p = 10.0 * pb.Q;
    const auto sol = SolveClqr(pb, opt);
    ASSERT_TRUE(sol.Ok()) << sol.message;
    VectorXd u_ref;
    MatrixXd x_ref;
    const double cost = FiniteHorizonLqr(g.A, g.B, pb.Q, pb.R, sol.Q_p, pb.x0 - sol.x_ss, opt.horizon, &u_ref, &x_ref);
    EXPECT_TRUE(spm::test::CompareMatrices(sol.u_bar, u_ref, kAgreementTol)) << "variant " << variant;
    EXPECT_NEAR(sol.cost, cost, kAgreementTol * cost);
  }
}

// A move from rest at the steady state of u = 5 V (y = 5) to -6, x^2(0) = x^1_ss (Sec. IV-B),
// with box and slew limits that become active.
struct SlewLimitedMove {
  ClqrProblem pb;
  ClqrOptions opt;
};
SlewLimitedMove MakeSlewLimitedMove() {
  const auto g = SmallG1(0);
  SlewLimitedMove m{MakeProblem(g, -6.0), ClqrOptions{}};
  m.pb.x0 = (MatrixXd::Identity(g.NumStates(), g.NumStates()) - g.A).lu().solve(g.B) * 5.0;
  m.opt.horizon = 200;
  m.opt.slew_max_v_per_sample = 0.1;
  m.opt.u_max_v = 8.0;
  return m;
}

TEST(Clqr, SparseAndDenseFormulationsAgreeTo1e6) {
  auto [pb, opt] = MakeSlewLimitedMove();
  const auto sparse = SolveClqr(pb, opt);
  opt.formulation = ClqrFormulation::kDense;
  const auto dense = SolveClqr(pb, opt);
  ASSERT_TRUE(sparse.Ok()) << sparse.message;
  ASSERT_TRUE(dense.Ok()) << dense.message;
  EXPECT_GT(sparse.num_slew_active + sparse.num_box_active, 0);
  EXPECT_TRUE(spm::test::CompareMatrices(sparse.u_bar, dense.u_bar, kAgreementTol));
  EXPECT_NEAR(sparse.cost, dense.cost, kAgreementTol * std::abs(dense.cost));
  EXPECT_LT(dense.kkt_residual, kKktTol);
}

TEST(Clqr, RiccatiInteriorPointAgreesWithSparseIpoptWithActiveBoxAndSlewLimits) {
  auto [pb, opt] = MakeSlewLimitedMove();
  const auto sparse = SolveClqr(pb, opt);
  opt.formulation = ClqrFormulation::kRiccati;
  const auto ipm = SolveClqr(pb, opt);
  ASSERT_TRUE(sparse.Ok()) << sparse.message;
  ASSERT_TRUE(ipm.Ok()) << ipm.message;
  EXPECT_EQ(ipm.formulation, "riccati");
  EXPECT_GT(ipm.num_slew_active + ipm.num_box_active, 0);
  EXPECT_TRUE(spm::test::CompareMatrices(ipm.u_bar, sparse.u_bar, kAgreementTol));
  EXPECT_NEAR(ipm.cost, sparse.cost, kAgreementTol * std::abs(sparse.cost));
  EXPECT_LT(ipm.kkt_residual, kKktTol);
  EXPECT_LE(ipm.max_slew_violation, kKktTol);
  EXPECT_LE(ipm.max_box_violation, kKktTol);
}

// The Newton matrix of the riccati formulation is factored in the real modal realization of A
// (2 x 2 blocks; an odd real eigenvalue is paired with a padding state), or in A's own when the
// eigenvector basis is ill-conditioned. Both against sparse Ipopt on the slew-limited move: a
// 7-state G_1 (three real poles: the padded case) and G_1 with its 3-sample delay appended as
// states (a nilpotent Jordan block at z = 0: no eigenvector basis, the dense case). Solved to
// 1e-11 as below: at the default tolerances the riccati inputs are ~3e-5 V from Ipopt's on the
// 7-state move, with either realization and either start (the complementarity target is
// relative to the ~2e5 cost).
TEST(Clqr, RiccatiInteriorPointAgreesWithSparseIpoptWithAnOddRealPoleAndWithADelayChainInA) {
  const sim::StateSpace odd = sim::C2dZoh(
      sim::ZpkToStateSpace(test::UnitDcGainZpk({20.0, 2500.0, 6000.0}, {{350.0, 0.02}, {1000.0, 0.01}}, {22.0}, {{800.0, 0.03}})), kTs);
  const sim::StateSpace chain = sim::AppendDelayStates(SmallG1(3));
  for (const auto& [g, name] : {std::pair{odd, "7 states, 3 real poles"}, std::pair{chain, "delay chain in A"}}) {
    auto [pb, opt] = MakeSlewLimitedMove();
    pb = MakeProblem(g, -6.0);
    pb.x0 = (MatrixXd::Identity(g.NumStates(), g.NumStates()) - g.A).lu().solve(g.B) * 5.0;
    opt.tol = opt.feasibility_tol = 1e-11;
    opt.horizon = 100;  // the move settles well before; keeps the Ipopt solves short
    const auto sparse = SolveClqr(pb, opt);
    opt.formulation = ClqrFormulation::kRiccati;
    const auto ipm = SolveClqr(pb, opt);
    ASSERT_TRUE(sparse.Ok()) << name << ": " << sparse.message;
    ASSERT_TRUE(ipm.Ok()) << name << ": " << ipm.message;
    EXPECT_GT(ipm.num_slew_active, 0) << name;
    EXPECT_TRUE(spm::test::CompareMatrices(ipm.u_bar, sparse.u_bar, kAgreementTol)) << name;
    EXPECT_NEAR(ipm.cost, sparse.cost, kAgreementTol * std::abs(sparse.cost)) << name;
    EXPECT_LT(ipm.kkt_residual, kKktTol) << name;
    EXPECT_LE(ipm.max_slew_violation, kKktTol) << name;
  }
}

// Two moves of the afm_clqr study (identified 12-state G_1, inverse-LQR Q, r = 1, Q_p from the
// DARE, N = 400) on which the interior point once stopped with a collapsed step: real zero at
// 118 Hz with slew limit 0.00683 V/sample (move 1) and 130 Hz with 0.01115 V/sample (move 2),
// from the study's real-zero scan (studies/afm_clqr/README.md); loader in clqr_stored_move.h.
TEST(Clqr, RiccatiInteriorPointConvergesOnTheStudyMovesWhereItOnceCollapsed) {
  for (const char* file : {"clqr_afm_move1_zero118hz.txt", "clqr_afm_move2_zero130hz.txt"}) {
    auto [pb, opt] = spm::test::LoadStoredClqrMove(file);
    const auto sparse = SolveClqr(pb, opt);
    opt.formulation = ClqrFormulation::kRiccati;
    const auto ipm = SolveClqr(pb, opt);
    ASSERT_TRUE(sparse.Ok()) << file << ": " << sparse.message;
    ASSERT_TRUE(ipm.Ok()) << file << ": " << ipm.message;
    std::cout << file << ": riccati " << ipm.solver.iterations << " iterations, KKT " << ipm.kkt_residual << ", "
              << ipm.num_slew_active << " slews active, return code " << ipm.solver.native_code
              << (ipm.multipliers_polished ? ", polished multipliers" : "") << "\n";
    EXPECT_EQ(ipm.solver.native_code, 0) << file << ": converged, not a stall (3) or a collapse (2)";
    // On these moves the interior point's own multipliers lag when u has converged (why they once
    // failed): the certificate is the least-squares one on the active set; its inputs are checked
    // against Ipopt's below.
    EXPECT_TRUE(ipm.multipliers_polished) << file;
    EXPECT_GT(ipm.num_slew_active, 0) << file;
    EXPECT_LT(ipm.kkt_residual, kKktTol) << file;
    EXPECT_LE(ipm.max_slew_violation, kKktTol) << file;
    EXPECT_LE(ipm.max_box_violation, kKktTol) << file;
    EXPECT_TRUE(spm::test::CompareMatrices(ipm.u_bar, sparse.u_bar, kAgreementTol)) << file;
    EXPECT_NEAR(ipm.cost, sparse.cost, kAgreementTol * std::abs(sparse.cost)) << file;
  }
}

// With Q_p the DARE solution, (28) over N samples equals the infinite-horizon constrained
// problem once no constraint is active at the tail: a longer horizon then appends the
// unconstrained LQR continuation and leaves the first N inputs as they were (Bellman's
// principle with the exact cost-to-go). The study's move 1 settles well within 400 samples.
TEST(Clqr, ALongerHorizonLeavesTheInputsUnchangedOnceTheTailIsUnconstrained) {
  auto [pb, opt] = spm::test::LoadStoredClqrMove("clqr_afm_move1_zero118hz.txt");
  opt.formulation = ClqrFormulation::kRiccati;
  const auto short_horizon = SolveClqr(pb, opt);
  opt.horizon = 700;
  const auto long_horizon = SolveClqr(pb, opt);
  ASSERT_TRUE(short_horizon.Ok()) << short_horizon.message;
  ASSERT_TRUE(long_horizon.Ok()) << long_horizon.message;
  const Eigen::Index n = short_horizon.u_bar.size();
  EXPECT_TRUE(spm::test::CompareMatrices(long_horizon.u_bar.head(n), short_horizon.u_bar, kAgreementTol));
  EXPECT_NEAR(long_horizon.cost, short_horizon.cost, kAgreementTol * short_horizon.cost);
}

TEST(Clqr, RiccatiInteriorPointEqualsTheBackwardRecursionWhenNothingIsActive) {
  const auto g = SmallG1(0);
  auto pb = MakeProblem(g, 1.0);
  ClqrOptions opt;
  opt.horizon = 150;
  opt.u_max_v = 1e4;
  opt.slew_max_v_per_sample = 1e4;
  opt.formulation = ClqrFormulation::kRiccati;
  const auto sol = SolveClqr(pb, opt);
  ASSERT_TRUE(sol.Ok()) << sol.message;
  VectorXd u_ref;
  MatrixXd x_ref;
  const double cost = FiniteHorizonLqr(g.A, g.B, pb.Q, pb.R, sol.Q_p, pb.x0 - sol.x_ss, opt.horizon, &u_ref, &x_ref);
  EXPECT_TRUE(spm::test::CompareMatrices(sol.u_bar, u_ref, kAgreementTol));
  EXPECT_NEAR(sol.cost, cost, kAgreementTol * cost);
}

// --- slew_from_previous_input: (28e) at k = 0 too, |u(0) - u_prev| <= du_max ---

constexpr auto kFormulations = EnumNames(ClqrFormulation{});  // every formulation with its name

/// |u(k) - u(k-1)| of the applied inputs (V), k = 0..N-1, with u(-1) = u_prev: computed here
/// from the returned inputs, not by the solver's checks.
VectorXd InputSteps(const ClqrSolution& sol, double u_prev_v) {
  VectorXd steps(sol.u.size());
  for (Eigen::Index k = 0; k < sol.u.size(); ++k) steps(k) = std::abs(sol.u(k) - (k ? sol.u(k - 1) : u_prev_v));
  return steps;
}

/// A stored study move with the input applied before it: move 1 starts from rest, move 2 from
/// the steady state of the previous setpoint (Sec. IV-B), x(0) = g u_prev with g = (I - A)^-1 B;
/// the loader's C has unit DC gain, so u_prev = C x(0), and x(0) is checked to be that steady state.
void LoadStudyMoveWithPreviousInput(const char* file, ClqrProblem& pb, ClqrOptions& opt) {
  auto stored = spm::test::LoadStoredClqrMove(file);
  pb = stored.pb;
  opt = stored.opt;
  const auto n = pb.A.rows();
  pb.u_prev_v = pb.C.row(0).dot(pb.x0);
  ASSERT_LT(((MatrixXd::Identity(n, n) - pb.A) * pb.x0 - pb.B * pb.u_prev_v).lpNorm<Eigen::Infinity>(), 1e-12)
      << file << ": x(0) is the steady state of u_prev";
}

// MakeSlewLimitedMove starts at the steady state of u = 5 V: the input before the move.
constexpr double kSlewLimitedMoveUPrev = 5.0;

// The study's move 2 (7 -> -7 um, u_prev = u_ss of 7 um ~ 0.70 V) at the study's tolerances.
TEST(Clqr, WithSlewFromPreviousInputEveryFormulationBoundsTheFirstStepAndTheyAgreeTo1e6) {
  ClqrProblem pb;
  ClqrOptions opt;
  ASSERT_NO_FATAL_FAILURE(LoadStudyMoveWithPreviousInput("clqr_afm_move2_zero130hz.txt", pb, opt));
  const double du = opt.slew_max_v_per_sample;
  opt.slew_from_previous_input = true;
  std::vector<ClqrSolution> sols;
  for (const auto& [formulation, f] : kFormulations) {
    opt.formulation = formulation;
    sols.push_back(SolveClqr(pb, opt));
    const ClqrSolution& sol = sols.back();
    ASSERT_TRUE(sol.Ok()) << f << ": " << sol.message;
    EXPECT_LT(sol.kkt_residual, kKktTol) << f;
    EXPECT_LE(sol.max_slew_violation, kKktTol) << f;
    EXPECT_LE(sol.max_box_violation, kKktTol) << f;
    const VectorXd steps = InputSteps(sol, pb.u_prev_v);
    EXPECT_LE(steps(0), du + kKktTol) << f;
    EXPECT_LE(steps.maxCoeff(), du + kKktTol) << f;
    // The first step is active (the free one is 0.17 V), and the solver's count includes it.
    EXPECT_GT(steps(0), du - 1e-6) << f;
    EXPECT_EQ(sol.num_slew_active, (steps.array() > du - 1e-6).count()) << f;
  }
  for (size_t i = 1; i < sols.size(); ++i) {
    EXPECT_TRUE(spm::test::CompareMatrices(sols[i].u, sols[0].u, kAgreementTol)) << kFormulations[i].name;
    EXPECT_NEAR(sols[i].cost, sols[0].cost, kAgreementTol * std::abs(sols[0].cost)) << kFormulations[i].name;
  }
}

TEST(Clqr, WithoutSlewFromPreviousInputThePreviousInputIsIgnoredBitForBit) {
  auto [pb, opt] = MakeSlewLimitedMove();
  ClqrOptions explicit_off = opt;
  explicit_off.slew_from_previous_input = false;
  ClqrProblem with_prev = pb;
  with_prev.u_prev_v = kSlewLimitedMoveUPrev;
  for (const auto& [formulation, f] : kFormulations) {
    opt.formulation = explicit_off.formulation = formulation;
    const auto reference = SolveClqr(pb, opt);  // neither u_prev_v nor the option set
    const auto sol = SolveClqr(with_prev, explicit_off);
    ASSERT_TRUE(reference.Ok()) << f << ": " << reference.message;
    ASSERT_TRUE(sol.Ok()) << f << ": " << sol.message;
    ASSERT_GT(InputSteps(reference, kSlewLimitedMoveUPrev)(0), opt.slew_max_v_per_sample) << f << ": the first step is free";
    EXPECT_EQ(sol.u, reference.u) << f;
    EXPECT_EQ(sol.cost, reference.cost) << f;
    EXPECT_EQ(sol.solver.iterations, reference.solver.iterations) << f;
    EXPECT_EQ(sol.num_slew_active, reference.num_slew_active) << f;
    EXPECT_EQ(sol.max_slew_violation, reference.max_slew_violation) << f;
  }
}

// With u_prev = the free optimum's u(0) its first step is 0, du_max inside the bound: the free
// optimum is feasible for the bounded problem, hence its optimum. The solvers run to 1e-11 here
// so that their own error (riccati: ~1e-6 V at the default tolerances on this 2e5-cost move,
// whose complementarity target scales with the cost) stays below the 1e-9 compared.
TEST(Clqr, SlewFromPreviousInputChangesNothingWhenTheFreeFirstStepIsWithinTheLimit) {
  auto [pb, opt] = MakeSlewLimitedMove();
  opt.tol = opt.feasibility_tol = 1e-11;
  for (const auto& [formulation, f] : kFormulations) {
    opt.formulation = formulation;
    opt.slew_from_previous_input = false;
    const auto free_first = SolveClqr(pb, opt);
    ASSERT_TRUE(free_first.Ok()) << f << ": " << free_first.message;
    pb.u_prev_v = free_first.u(0);
    opt.slew_from_previous_input = true;
    const auto sol = SolveClqr(pb, opt);
    ASSERT_TRUE(sol.Ok()) << f << ": " << sol.message;
    EXPECT_TRUE(spm::test::CompareMatrices(sol.u, free_first.u, 1e-9)) << f;
    EXPECT_NEAR(sol.cost, free_first.cost, 1e-9 * std::abs(free_first.cost)) << f;
  }
}

// Both study moves violate the limit at k = 0 in the paper's formulation (the afm_clqr study's
// first steps: 0.065 V and 0.17 V against 0.0068 V and 0.011 V here).
TEST(Clqr, OnTheStudyMovesTheBoundedFirstStepIsActiveAndCostsAtLeastTheFreeOne) {
  for (const char* file : {"clqr_afm_move1_zero118hz.txt", "clqr_afm_move2_zero130hz.txt"}) {
    ClqrProblem pb;
    ClqrOptions opt;
    ASSERT_NO_FATAL_FAILURE(LoadStudyMoveWithPreviousInput(file, pb, opt));
    const double du = opt.slew_max_v_per_sample;
    opt.formulation = ClqrFormulation::kRiccati;
    const auto free_first = SolveClqr(pb, opt);
    opt.slew_from_previous_input = true;
    const auto bounded = SolveClqr(pb, opt);
    ASSERT_TRUE(free_first.Ok()) << file << ": " << free_first.message;
    ASSERT_TRUE(bounded.Ok()) << file << ": " << bounded.message;
    const double free_step = InputSteps(free_first, pb.u_prev_v)(0), bounded_step = InputSteps(bounded, pb.u_prev_v)(0);
    std::cout << file << ": u_prev " << pb.u_prev_v << " V, first step free " << free_step << " V, bounded "
              << bounded_step << " V (limit " << du << "), cost " << free_first.cost << " -> " << bounded.cost << "\n";
    ASSERT_GT(free_step, du) << file << ": the paper's formulation exceeds the limit at k = 0";
    EXPECT_NEAR(bounded_step, du, 1e-6) << file;
    EXPECT_LE(InputSteps(bounded, pb.u_prev_v).maxCoeff(), du + kKktTol) << file;
    EXPECT_LT(bounded.kkt_residual, kKktTol) << file;
    // A smaller feasible set: its optimum is not cheaper (both solved to ~1e-10 of the cost).
    EXPECT_GE(bounded.cost, free_first.cost * (1.0 - 1e-9)) << file;
  }
}

TEST(Clqr, APreviousInputOneSlewBeyondTheInputRangeIsAnInfeasibleFirstStep) {
  auto [pb, opt] = MakeSlewLimitedMove();
  opt.slew_from_previous_input = true;
  const double du = opt.slew_max_v_per_sample;
  // u(0) in [u_prev - du, u_max]: a single point when u_prev = u_max + du (no interior).
  pb.u_prev_v = opt.u_max_v + du;
  const auto none = SolveClqr(pb, opt);
  EXPECT_EQ(none.status, ClqrStatus::kInfeasibleFirstStep);
  EXPECT_STREQ(ToString(none.status), "infeasible_first_step");
  EXPECT_NE(none.message.find("u_prev"), std::string::npos) << none.message;
  // Half a slew closer: u(0) in [u_prev - du, u_max], an interval du / 2 wide and far from
  // u = u_ss = -6 V (where the interior point starts without the option).
  pb.u_prev_v = opt.u_max_v + 0.5 * du;
  for (const auto& [formulation, f] : kFormulations) {
    opt.formulation = formulation;
    const auto sol = SolveClqr(pb, opt);
    ASSERT_TRUE(sol.Ok()) << f << ": " << sol.message;
    EXPECT_GE(sol.u(0), pb.u_prev_v - du - kKktTol) << f;
    EXPECT_LE(sol.u(0), opt.u_max_v + kKktTol) << f;
  }
  pb.u_prev_v = std::nan("");
  EXPECT_THROW(SolveClqr(pb, opt), spm::InputError);
}

TEST(Clqr, CondensedCostEqualsTheStageSumOnRandomInputs) {
  const auto g = SmallG1(0);
  const auto pb = MakeProblem(g, 0.0);
  const int N = 60;
  const MatrixXd Qp = 3.0 * pb.Q;
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0.0, 1.0);
  VectorXd x0(g.NumStates()), U(N);
  for (auto& v : x0) v = nd(rng);
  for (auto& v : U) v = nd(rng);
  const CondensedQp c = CondenseClqr(g.A, g.B, pb.Q, pb.R, Qp, x0, N);
  double direct = 0.0;
  VectorXd x = x0;
  for (int k = 0; k < N; ++k) {
    direct += x.dot(pb.Q * x) + pb.R(0, 0) * U(k) * U(k);
    x = g.A * x + g.B * U(k);
  }
  direct += x.dot(Qp * x);
  const double condensed = 0.5 * U.dot(c.H * U) + c.g.dot(U) + c.constant;
  EXPECT_NEAR(condensed, direct, 1e-10 * direct);
}

TEST(Clqr, SetpointBeyondSaturationIsReportedWithUssAndLimit) {
  const auto g = SmallG1(0);
  const auto sol = SolveClqr(MakeProblem(g, 12.0));
  EXPECT_EQ(sol.status, ClqrStatus::kInfeasibleSetpoint);
  EXPECT_NE(sol.message.find("u_ss"), std::string::npos);
  EXPECT_NE(sol.message.find("12"), std::string::npos);
  EXPECT_NE(sol.message.find("10"), std::string::npos);
}

TEST(Clqr, InvalidOptionsAreInputErrors) {
  const auto g = SmallG1(0);
  ClqrOptions opt;
  opt.horizon = 0;
  EXPECT_THROW(SolveClqr(MakeProblem(g, 1.0), opt), spm::InputError);
  opt = {};
  opt.slew_max_v_per_sample = 0.0;
  EXPECT_THROW(SolveClqr(MakeProblem(g, 1.0), opt), spm::InputError);
}

TEST(Clqr, SetpointTrajectoryOnG2IsTheDelayedG1ResponseAndFeedforwardIsUPlusKXi) {
  const int nd = 9;
  const auto g1 = SmallG1(nd);
  ClqrOptions opt;
  opt.horizon = 400;
  opt.slew_max_v_per_sample = 0.05;
  const auto pb = MakeProblem(g1, 3.0);
  const auto sol = SolveClqr(pb, opt);
  ASSERT_TRUE(sol.Ok()) << sol.message;
  const int n2 = g1.NumStates() + nd;
  MatrixXd K = MatrixXd::Zero(1, n2);
  for (int i = 0; i < n2; ++i) K(0, i) = 0.1 * (i + 1);
  const auto t = BuildSetpointTrajectory(g1, sol, pb.x0, 0.0, K);
  ASSERT_EQ(t.Xi.rows(), opt.horizon);
  ASSERT_EQ(t.Xi.cols(), n2);
  // y*(k) = C (x_e(k - n_d) + x_ss) for k >= n_d, 0 before (the delay line starts at u = 0).
  for (int k = 0; k < opt.horizon; ++k) {
    const double expect = k < nd ? 0.0 : g1.C.row(0).dot(sol.x_e.row(k - nd).transpose() + sol.x_ss);
    EXPECT_NEAR(t.Y(k), expect, 1e-12 * 10) << "k = " << k;
  }
  for (int k = 0; k < opt.horizon; ++k) EXPECT_NEAR(t.U_ff(k), t.U(k) + K.row(0).dot(t.Xi.row(k)), 1e-12);
  EXPECT_NEAR(t.u_ff_ss, sol.u_ss + K.row(0).dot(t.xi_ss), 1e-12);
  // Settled at the end of the horizon (1% of the step).
  EXPECT_NEAR(t.Y(opt.horizon - 1), 3.0, 0.03);
}

}  // namespace
}  // namespace spm::design
