// The tracking law as one state-space model (controller_realization.h) against the law
// SimulateSetpoints runs sample by sample (a different implementation: estimator object with a
// ring buffer, integrator and feedforward kept apart): the same u and y on a small plant, with
// and without input delay, for steps (linear law, [r; y]) and buffered trajectories ([r; y; u_ff]).
#include <gtest/gtest.h>

#include "spm/design/lq/controller_realization.h"
#include "spm/sim/errors.h"

namespace spm::design {
namespace {

// Both sides do the same O(20) operations per sample in a different order; 1e-12 of the peak is
// far above double rounding over 60 samples and far below any modelling difference.
constexpr double kTol = 1e-12;

TrackingController SmallController(int delay_samples) {
  TrackingController c;
  c.g1.A = (Eigen::MatrixXd(2, 2) << 0.9, 0.1, 0.0, 0.8).finished();
  c.g1.B = (Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished();
  c.g1.C = (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished();
  c.g1.D = Eigen::MatrixXd::Zero(1, 1);
  c.g1.ts_s = 1e-3;
  c.g1.input_delay_samples = delay_samples;
  c.L1 = (Eigen::VectorXd(2) << 0.3, 0.1).finished();
  c.gain.k_i = 0.05;
  c.gain.K = Eigen::RowVectorXd::Constant(2 + delay_samples, 0.01);
  c.gain.K(0) = 0.5;
  c.gain.K(1) = 0.2;
  return c;
}

/// Runs `law` (inputs [r; y] or [r; y; u_ff]) in closed loop with G_1 (its delay as a plain
/// queue); returns u per sample.
Eigen::VectorXd RunLaw(const sim::StateSpace& law, const sim::StateSpace& g1, const Eigen::VectorXd& r,
                       const Eigen::VectorXd& u_ff) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(g1.NumStates()), z = Eigen::VectorXd::Zero(law.NumStates());
  std::vector<double> queue(g1.input_delay_samples, 0.0);
  Eigen::VectorXd u_out(r.size());
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    const double y = (g1.C * x)(0);
    Eigen::VectorXd w(law.NumInputs());
    w(0) = r(k);
    w(1) = y;
    if (w.size() == 3) w(2) = u_ff(k);
    const double u = (law.C * z + law.D * w)(0);
    z = law.A * z + law.B * w;
    queue.push_back(u);
    const double v = queue.front();
    queue.erase(queue.begin());
    x = g1.A * x + g1.B * v;
    u_out(k) = u;
  }
  return u_out;
}

/// The reference and feedforward SimulateSetpoints used, sample by sample.
void Flatten(const std::vector<SetpointSegment>& segments, Eigen::VectorXd& r, Eigen::VectorXd& u_ff) {
  std::vector<double> rs, us;
  for (const auto& s : segments) {
    for (int j = 0; j < s.samples; ++j) {
      rs.push_back(j < s.Y.size() ? s.Y(j) : s.y_ref);
      us.push_back(j < s.Y.size() ? s.U_ff(j) : s.u_ff_ss);
    }
  }
  r = Eigen::Map<Eigen::VectorXd>(rs.data(), rs.size());
  u_ff = Eigen::Map<Eigen::VectorXd>(us.data(), us.size());
}

class ControllerRealization : public ::testing::TestWithParam<int> {};

TEST_P(ControllerRealization, TheLinearLawWithFoldedFeedforwardGivesTheInputsOfSimulateSetpointsForSteps) {
  const TrackingController c = SmallController(GetParam());
  const std::vector<SetpointSegment> segments = {StepSegment(c, 1.0, 30), StepSegment(c, -0.5, 30)};
  const ClosedLoopRun run = SimulateSetpoints(c.g1, nullptr, c, segments);
  Eigen::VectorXd r, u_ff;
  Flatten(segments, r, u_ff);
  const sim::StateSpace law = LinearTrackingLawToStateSpace(c);
  ASSERT_EQ(law.NumInputs(), 2);
  ASSERT_EQ(law.NumStates(), 2 + GetParam() + 1);
  const Eigen::VectorXd u = RunLaw(law, c.g1, r, u_ff);
  EXPECT_LE((u - run.u_v).lpNorm<Eigen::Infinity>(), kTol * run.u_v.lpNorm<Eigen::Infinity>());
}

TEST_P(ControllerRealization, TheTrackingLawGivesTheInputsOfSimulateSetpointsForBufferedTrajectories) {
  const TrackingController c = SmallController(GetParam());
  SetpointSegment s;
  s.y_ref = 0.8;
  s.u_ff_ss = 0.37;
  s.Y = Eigen::VectorXd::LinSpaced(12, 0.0, 0.8);
  s.U_ff = Eigen::VectorXd::LinSpaced(12, 0.5, -0.2);
  s.samples = 40;
  const std::vector<SetpointSegment> segments = {s, StepSegment(c, 0.2, 20)};
  const ClosedLoopRun run = SimulateSetpoints(c.g1, nullptr, c, segments);
  Eigen::VectorXd r, u_ff;
  Flatten(segments, r, u_ff);
  const Eigen::VectorXd u = RunLaw(TrackingLawToStateSpace(c), c.g1, r, u_ff);
  EXPECT_LE((u - run.u_v).lpNorm<Eigen::Infinity>(), kTol * run.u_v.lpNorm<Eigen::Infinity>());
}

INSTANTIATE_TEST_SUITE_P(DelaySamples, ControllerRealization, ::testing::Values(0, 1, 3));

TEST(ControllerRealizationInput, AGainOfTheWrongSizeIsBadInput) {
  TrackingController c = SmallController(3);
  c.gain.K = Eigen::RowVectorXd::Zero(2);
  EXPECT_THROW(TrackingLawToStateSpace(c), InputError);
}

}  // namespace
}  // namespace spm::design
