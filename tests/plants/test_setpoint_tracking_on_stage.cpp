// Closed-loop setpoint tracking (Braker & Pao (8)-(9), (19)-(20), (34)-(35)): the sample loop
// against the closed-loop state-space model simulated by Lsim, the steady state, the estimator
// equivalence, the Fig. 5 sweep and the G_1-only LQR pole recipe, on the calibrated NPXY100A stand-in
// (libplants) as the lightly damped, delayed plant they are meant for.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/plants/npxy100a_stage.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/simulate.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using plants::BuildStageSurrogate;
using plants::StageSurrogateParams;

using Eigen::MatrixXd;
using Eigen::VectorXd;
// The loop and Lsim do the same products in a different order on a stable closed loop.
constexpr double kLoopTol = 1e-9;
constexpr double kEstimatorTol = 1e-12;  // issue: structured = full to 1e-12

/// The study's calibrated surrogate (studies/afm_clqr/lqr.toml [surrogate]).
sim::StateSpace Surrogate() {
  StageSurrogateParams p;
  p.real_pole_hz = 185.55;
  p.real_zero_hz = 40.0;
  return BuildStageSurrogate(p);
}

TrackingController Design(const sim::StateSpace& g1, MatrixXd* K_aug = nullptr) {
  const sim::StateSpace g3 = IntegralAugment(sim::AppendDelayStates(g1));
  const auto place = PlacePoles(g3.A, g3.B, RecipePoles(BrakerPaoPoleRecipe(g1)));
  if (K_aug) *K_aug = place.K;
  return {g1, DesignObserver(g1).L1, SplitAugmentedGain(place.K)};
}

TEST(SetpointTracking, SteadyStateHoldsTheSetpoint) {
  const sim::StateSpace g1 = Surrogate();
  const SteadyState s = SteadyStateOf(g1, 3.0);
  const VectorXd x = s.xi_ss.head(g1.NumStates());
  EXPECT_TRUE(test::CompareMatrices(g1.A * x + g1.B * s.u_ss_v, x, 1e-12));
  EXPECT_NEAR((g1.C * x)(0), 3.0, 1e-12);
  EXPECT_TRUE(test::CompareMatrices(s.xi_ss.tail(9), VectorXd::Constant(9, s.u_ss_v), 0.0));
}

TEST(SetpointTracking, TheSampleLoopOnTheExactModelEqualsTheClosedLoopStateSpaceModel) {
  // With plant = G_1 and both starting at rest, the estimator reproduces the state exactly, so
  // the loop is the LTI system [xi_i; xi]+ = (Phi_aug - Gamma_aug K_aug)[.] + Gamma_aug u_ff - e_1 y_ref.
  const sim::StateSpace g1 = Surrogate();
  MatrixXd K_aug;
  const TrackingController c = Design(g1, &K_aug);
  const std::vector<SetpointSegment> seq = {StepSegment(c, 2.0, 800), StepSegment(c, -1.0, 800)};
  const ClosedLoopRun run = SimulateSetpoints(g1, nullptr, c, seq);
  const sim::StateSpace g3 = IntegralAugment(sim::AppendDelayStates(g1));
  sim::StateSpace cl;
  cl.A = g3.A - g3.B * K_aug;
  cl.B = MatrixXd::Zero(g3.NumStates(), 2);
  cl.B.col(0) = g3.B.col(0);
  cl.B(0, 1) = -1.0;
  cl.C = g3.C;
  cl.D = MatrixXd::Zero(1, 2);
  cl.ts_s = g1.ts_s;
  MatrixXd u(1600, 2);
  for (int k = 0; k < 1600; ++k) {
    const auto& s = seq[k < 800 ? 0 : 1];
    u(k, 0) = s.u_ff_ss;
    u(k, 1) = s.y_ref;
  }
  const VectorXd y = sim::Lsim(cl, u).y.col(0);
  EXPECT_TRUE(test::CompareMatrices(run.y, y, kLoopTol));
  // Integral action: each setpoint is reached.
  EXPECT_NEAR(run.y(799), 2.0, 1e-6);
  EXPECT_NEAR(run.y(1599), -1.0, 1e-6);
  ASSERT_TRUE(run.settling_time_s[0] && run.settling_time_s[1]);
}

TEST(SetpointTracking, TheOvershootOfEachMoveIsItsLargestExcursionBeyondTheNewSetpoint) {
  // 0 -> 2 then 2 -> -1: overshoot = 100 max_k (y_k - to) / (to - from) over the segment, clipped
  // at 0, computed here from the output record.
  const sim::StateSpace g1 = Surrogate();
  const TrackingController c = Design(g1);
  const std::vector<SetpointSegment> seq = {StepSegment(c, 2.0, 800), StepSegment(c, -1.0, 800)};
  const ClosedLoopRun run = SimulateSetpoints(g1, nullptr, c, seq);
  ASSERT_EQ(run.overshoot_pct.size(), 2u);
  const double from[] = {0.0, 2.0}, to[] = {2.0, -1.0};
  for (int s = 0; s < 2; ++s) {
    double worst = 0.0;
    for (int k = 0; k < 800; ++k) {
      worst = std::max(worst, 100.0 * (run.y(800 * s + k) - to[s]) / (to[s] - from[s]));
    }
    EXPECT_NEAR(run.overshoot_pct[static_cast<size_t>(s)], worst, 1e-9) << "segment " << s;
  }
}

TEST(SetpointTracking, DelayStructuredAndFullEstimatorsAgreeOverALongRecord) {
  const sim::StateSpace g1 = Surrogate();
  const VectorXd L1 = DesignObserver(g1).L1;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 1);
  VectorXd u(20000);
  for (auto& x : u) x = n(rng);
  VectorXd y = sim::Lsim(g1, u).y.col(0);
  for (auto& x : y) x += 0.01 * n(rng);
  EXPECT_LT(EstimatorMismatch(g1, L1, u, y), kEstimatorTol);
}

TEST(SetpointTracking, SweepFindsNoBreakdownWithoutLimitsAndAtOnceWithATinySlewLimit) {
  const sim::StateSpace g1 = Surrogate();
  const TrackingController c = Design(g1);
  const auto free = SweepFirstStep(g1, nullptr, c, {1.0, 5.0}, 800);
  EXPECT_FALSE(free.threshold.has_value());
  const auto tiny = sim::MakeSaturationSlewChain(10.0, 1e-6);
  const auto broken = SweepFirstStep(g1, tiny.get(), c, {1.0, 5.0}, 800);
  ASSERT_TRUE(broken.threshold.has_value());
  EXPECT_EQ(*broken.threshold, 1.0);
}

TEST(SetpointTracking, ActuatorChainClampsAndLimitsTheSlew) {
  const auto chain = sim::MakeSaturationSlewChain(1.0, 0.1);
  chain->Reset(0.0);
  EXPECT_DOUBLE_EQ(chain->Step(5.0, 4e-5), 0.1);
  EXPECT_DOUBLE_EQ(chain->Step(5.0, 4e-5), 0.2);
  EXPECT_THROW(sim::MakeSaturationSlewChain(1.0, 0.0), InputError);
}

TEST(SetpointTracking, LqrRecipePolesMoveTheSlowestRealPlantPoleOntoTheZero) {
  const sim::StateSpace g1 = Surrogate();
  const sim::ComplexVector p = LqrRecipePoles(g1, PoleRecipeOptions{});
  ASSERT_EQ(static_cast<int>(p.size()), g1.NumStates());
  // Surrogate: real pole 185.55 Hz, real zero 40 Hz (ZOH: exp(-2 pi f ts) for the pole; the
  // sampled zero is near exp(-2 pi 40 ts)); the zero must be among the requested poles, the
  // 185.55 Hz pole and z = 1 must not.
  double zero = 0.0;
  for (const auto& z : sim::TransmissionZerosQz(g1))
    if (std::abs(z.imag()) < 1e-9 && std::abs(z.real() - std::exp(-2 * std::numbers::pi * 40.0 * 4e-5)) < 1e-3) zero = z.real();
  ASSERT_NE(zero, 0.0);
  const double pole = std::exp(-2 * std::numbers::pi * 185.55 * 4e-5);
  double dz = 1e300, dp = 1e300, d1 = 1e300;
  for (const auto& z : p) {
    dz = std::min(dz, std::abs(z - zero));
    dp = std::min(dp, std::abs(z - pole));
    d1 = std::min(d1, std::abs(z - 1.0));
  }
  EXPECT_LT(dz, 1e-6);
  EXPECT_GT(dp, 1e-7);
  EXPECT_GT(d1, 1e-4);
}

}  // namespace
}  // namespace spm::design
