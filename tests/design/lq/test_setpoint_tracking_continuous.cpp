// SimulateSetpoints on a continuous plant (design::TrackingPlant: CVODE between the samples,
// whole samples of input delay) against the same loop on the plant's exact ZOH sampling (the
// discrete path, a different algorithm: the matrix exponential and a sample recursion): with no
// actuator and with an active saturation (of a held command, itself held) both give the same
// outputs and applied inputs to the integration tolerance; the delay falls on the same samples.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/sim/actuators.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"

namespace spm::design {
namespace {

constexpr double kTs = 1e-4;   // 10 kHz
constexpr int kDelay = 2;      // n_d
// CVODE runs at local tolerances rel 1e-8, abs 1e-10 (ContinuousSimulatorOptions defaults),
// re-initialized at each of the 602 sample edges; 1e-6 of the output's peak leaves a factor 100
// for the accumulation of the local errors and is far below the loop's own differences (a
// sample of delay moves y by ~1e-2 of the move here). Seen: 1e-7 (linear), 6e-8 (saturated).
constexpr double kIntegrationTol = 1e-6;

/// 500 Hz, zeta 0.3, DC gain 2 (s in rad/s).
sim::StateSpace Plant() {
  const double w = 2.0 * std::numbers::pi * 500.0;
  sim::StateSpace g;
  g.A = (Eigen::MatrixXd(2, 2) << 0.0, 1.0, -w * w, -2.0 * 0.3 * w).finished();
  g.B = (Eigen::MatrixXd(2, 1) << 0.0, 2.0 * w * w).finished();
  g.C = (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished();
  g.D = Eigen::MatrixXd::Zero(1, 1);
  return g;
}

/// The integral law on the ZOH sampling with kDelay: placement on G_3, the dual-LQR observer.
TrackingController Controller(const sim::StateSpace& g1) {
  const sim::StateSpace g3 = IntegralAugment(sim::AppendDelayStates(g1));
  const PolePlacementResult place = PlacePoles(g3.A, g3.B, {0.6, 0.65, 0.7, 0.75, 0.8});
  return TrackingController{g1, DesignObserver(g1).L1, SplitAugmentedGain(place.K)};
}

struct Runs {
  ClosedLoopRun continuous, discrete;
};

Runs RunBoth(const sim::Actuator* actuator) {
  sim::StateSpace g1 = sim::C2dZoh(Plant(), kTs);
  g1.input_delay_samples = kDelay;
  const TrackingController c = Controller(g1);
  const std::vector<SetpointSegment> seq = {StepSegment(c, 1.0, 300), StepSegment(c, -0.5, 300)};
  return {SimulateSetpoints(TrackingPlant(Plant(), kDelay, sim::ContinuousSimulatorOptions{}), actuator, c, seq),
          SimulateSetpoints(g1, actuator, c, seq)};
}

double MaxAbsDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).lpNorm<Eigen::Infinity>(); }

TEST(SetpointTrackingContinuous, ALinearLoopOnTheContinuousPlantGivesTheLoopOnItsZohSampling) {
  const Runs r = RunBoth(nullptr);
  ASSERT_EQ(r.continuous.y.size(), r.discrete.y.size());
  const double peak = r.discrete.y.lpNorm<Eigen::Infinity>();
  std::printf("[ linear ] max |y_c - y_d| = %.3g of the peak\n", MaxAbsDiff(r.continuous.y, r.discrete.y) / peak);
  EXPECT_LE(MaxAbsDiff(r.continuous.y, r.discrete.y), kIntegrationTol * peak);
  EXPECT_LE(MaxAbsDiff(r.continuous.u_v, r.discrete.u_v), kIntegrationTol * r.discrete.u_v.lpNorm<Eigen::Infinity>());
  // The delay: nothing reaches the output before sample kDelay + 1 (strictly proper, from rest).
  EXPECT_EQ(r.continuous.y.head(kDelay + 1).lpNorm<Eigen::Infinity>(), 0.0);
  ASSERT_TRUE(r.discrete.settling_time_s[0] && r.continuous.settling_time_s[0]);
  EXPECT_NEAR(*r.continuous.settling_time_s[0], *r.discrete.settling_time_s[0], kTs);
}

TEST(SetpointTrackingContinuous, AnActiveSaturationOfTheHeldCommandActsAlikeOnBothPlants) {
  const Runs free = RunBoth(nullptr);
  const double u_max = 0.5 * free.discrete.u_v.lpNorm<Eigen::Infinity>();  // clips the first move
  const auto chain = sim::MakeSaturationSlewChain(u_max, 1e6);           // slew limit never active
  const Runs r = RunBoth(chain.get());
  ASSERT_GT(r.discrete.u_v.lpNorm<Eigen::Infinity>(), u_max);  // the saturation acted (not vacuous)
  EXPECT_NEAR(r.discrete.v_v.lpNorm<Eigen::Infinity>(), u_max, 1e-12);
  const double peak = r.discrete.y.lpNorm<Eigen::Infinity>();
  std::printf("[ saturated ] max |y_c - y_d| = %.3g of the peak\n", MaxAbsDiff(r.continuous.y, r.discrete.y) / peak);
  EXPECT_LE(MaxAbsDiff(r.continuous.y, r.discrete.y), kIntegrationTol * peak);
  // v_v(k) is the applied input of command k on both (the continuous run shifts it by the delay).
  EXPECT_LE(MaxAbsDiff(r.continuous.v_v, r.discrete.v_v), kIntegrationTol * u_max);
}

TEST(SetpointTrackingContinuous, AContinuousPlantWithFeedthroughIsRefused) {
  sim::StateSpace g1 = sim::C2dZoh(Plant(), kTs);
  g1.input_delay_samples = kDelay;
  const TrackingController c = Controller(g1);
  sim::StateSpace bad = Plant();
  bad.D(0, 0) = 0.1;
  EXPECT_THROW(SimulateSetpoints(TrackingPlant(bad, 0, {}), nullptr, c, {StepSegment(c, 1.0, 10)}), InputError);
}

}  // namespace
}  // namespace spm::design
