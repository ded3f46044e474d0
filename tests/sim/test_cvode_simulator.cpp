// ContinuousSimulator (CVODE) against the exact ZOH discretization, closed forms of a
// slew-limited ramp, the exact sample-loop creep and the rate-independent Bouc-Wen path.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "compare_matrices.h"
#include "spm/sim/actuators.h"
#include "spm/sim/cvode_simulator.h"
#include "spm/sim/errors.h"
#include "spm/sim/simulate.h"

namespace {

using namespace spm::sim;
using spm::test::CompareMatrices;

// CVODE run with rel_tol 1e-10 / abs_tol 1e-12: the global error of BDF with error control is
// a small multiple of the local tolerance over a few hundred restarts; 1e-7 (relative to the
// output scale) leaves three orders of margin.
constexpr double kCvodeAgreementTol = 1e-7;

ContinuousSimulatorOptions TightOptions() {
  ContinuousSimulatorOptions options;
  options.rel_tol = 1e-10;
  options.abs_tol = 1e-12;
  return options;
}

// Lightly damped second-order mode (omega 2 pi 80 rad/s, zeta 0.05) plus a real pole, 2 inputs.
StateSpace ResonantPlant() {
  const double w = 2.0 * M_PI * 80.0, zeta = 0.05;
  StateSpace sys;
  sys.A.resize(3, 3);
  sys.A << 0.0, 1.0, 0.0, -w * w, -2.0 * zeta * w, 0.0, 0.0, 0.0, -200.0;
  sys.B.resize(3, 2);
  sys.B << 0.0, 0.0, w * w, 0.0, 0.0, 200.0;
  sys.C.resize(1, 3);
  sys.C << 1.0, 0.0, 1.0;
  sys.D.resize(1, 2);
  sys.D << 0.0, 0.1;
  return sys;
}

StateSpace StaticUnitGain() {
  StateSpace sys;
  sys.A.resize(0, 0);
  sys.B.resize(0, 1);
  sys.C.resize(1, 0);
  sys.D = Eigen::MatrixXd::Ones(1, 1);
  return sys;
}

TEST(ContinuousSimulator, WithoutActuatorMatchesTheExactZohLsimToANamedTolerance) {
  const double ts = 1e-3;
  const int n = 250;
  Eigen::MatrixXd u(n, 2);
  for (int k = 0; k < n; ++k) {
    u(k, 0) = (k / 40) % 2 ? 1.0 : -0.5;
    u(k, 1) = std::sin(0.05 * k);
  }
  Eigen::VectorXd x0(3);
  x0 << 0.2, 0.0, -0.1;
  ContinuousSimulator sim(ResonantPlant(), nullptr, TightOptions());
  const auto result = sim.Simulate(u, ts, x0);
  ASSERT_TRUE(result.Ok()) << result.solver_flag_name;
  const auto exact = LsimZoh(ResonantPlant(), u, ts, x0);
  EXPECT_TRUE(CompareMatrices(result.y, exact.y, kCvodeAgreementTol));
  EXPECT_TRUE(CompareMatrices(result.x, exact.x, kCvodeAgreementTol));
  EXPECT_EQ(result.solver_flag, 0);
  EXPECT_GT(result.num_steps, n);
}

TEST(ContinuousSimulator, FeedbackLawSeesTheMeasurementAndMatchesTheClosedLoopRecurrence) {
  // Strictly proper first-order plant x' = -a x + a v, y = x, with v = N[u] = u and the law
  // u[k] = 1 - y[k] (unity feedback of a unit step). ZOH: x[k+1] = p x[k] + (1 - p) u[k],
  // p = e^{-a ts}, so x[k+1] = p x[k] + (1 - p)(1 - x[k]) in closed form.
  StateSpace sys;
  const double a = 50.0, ts = 1e-3;
  sys.A = Eigen::MatrixXd::Constant(1, 1, -a);
  sys.B = Eigen::MatrixXd::Constant(1, 1, a);
  sys.C = Eigen::MatrixXd::Ones(1, 1);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  ContinuousSimulator sim(sys, nullptr, TightOptions());
  std::vector<double> seen;
  const auto result = sim.SimulateFeedback(
      [&](Eigen::Index, const Eigen::VectorXd& y, Eigen::VectorXd& u) {
        seen.push_back(y(0));
        u(0) = 1.0 - y(0);
      },
      60, ts);
  ASSERT_TRUE(result.Ok()) << result.solver_flag_name;
  const double p = std::exp(-a * ts);
  double x = 0.0;
  for (int k = 0; k < 60; ++k) {
    EXPECT_NEAR(seen[k], x, kCvodeAgreementTol);
    EXPECT_NEAR(result.y(k, 0), x, kCvodeAgreementTol);
    x = p * x + (1 - p) * (1.0 - x);
  }
  // A plant with feedthrough cannot be closed this way (the measurement would depend on u[k]).
  ContinuousSimulator with_d(ResonantPlant());
  EXPECT_THROW(with_d.SimulateFeedback([](Eigen::Index, const Eigen::VectorXd&, Eigen::VectorXd& u) { u.setZero(); },
                                       5, ts),
               spm::InputError);
}

TEST(ContinuousSimulator, SlewLimitedStepIntoAnIntegratorIsTheClosedFormParabolaThenLine) {
  // x' = v, v ramps from 0 to U at rate r, reaching U at t1 = U / r (between samples):
  // x(t) = r t^2 / 2 for t <= t1, U t1 / 2 + U (t - t1) afterwards.
  const double ts = 1e-3, rate = 70.0, height = 1.0, t1 = height / rate;
  StateSpace integrator;
  integrator.A = Eigen::MatrixXd::Zero(1, 1);
  integrator.B = Eigen::MatrixXd::Ones(1, 1);
  integrator.C = Eigen::MatrixXd::Ones(1, 1);
  integrator.D = Eigen::MatrixXd::Zero(1, 1);
  SlewRateLimitOptions slew_options;
  slew_options.max_rate_v_per_s = rate;
  SlewRateLimit slew(slew_options);
  ContinuousSimulator sim(integrator, &slew, TightOptions());
  const int n = 40;
  const auto result = sim.Simulate(Eigen::MatrixXd::Constant(n, 1, height), ts);
  ASSERT_TRUE(result.Ok()) << result.solver_flag_name;
  for (int k = 0; k < n; ++k) {
    const double t = k * ts;
    const double x = t <= t1 ? 0.5 * rate * t * t : 0.5 * height * t1 + height * (t - t1);
    EXPECT_NEAR(result.y(k, 0), x, kCvodeAgreementTol * 0.05) << k;  // |x| <= 0.05 here
    EXPECT_NEAR(result.v(k, 0), std::min(rate * t, height), 1e-12) << k;
  }
}

TEST(ContinuousSimulator, CreepModesAgreeWithTheExactSampleLoopDiscretization) {
  LogCreepOptions creep_options;
  creep_options.gamma_per_decade = 0.05;
  creep_options.tau_min_s = 0.01;
  creep_options.tau_max_s = 10.0;
  LogCreep creep(creep_options);
  const double ts = 5e-3;
  const int n = 300;
  Eigen::MatrixXd u(n, 1);
  for (int k = 0; k < n; ++k) u(k, 0) = k < 150 ? 2.0 : -1.0;
  ContinuousSimulator sim(StaticUnitGain(), &creep, TightOptions());
  const auto result = sim.Simulate(u, ts);
  ASSERT_TRUE(result.Ok()) << result.solver_flag_name;
  LogCreep loop(creep_options);
  loop.Reset(0.0);
  Eigen::VectorXd expected(n);
  for (int k = 0; k < n; ++k) expected(k) = loop.Step(u(k, 0), ts);
  EXPECT_TRUE(CompareMatrices(result.y.col(0), expected, kCvodeAgreementTol));
}

TEST(ContinuousSimulator, BoucWenOdeStateAgreesWithTheRateIndependentPathIntegral) {
  // A fast slew (1000 V/s, steps <= 0.4 V: reached within 0.4 ms < ts) turns each ZOH jump into
  // a ramp, so CVODE integrates h as an ODE state with du/dt = +-1000 V/s. By rate independence
  // h(t_{k+1}) equals the sample loop's h after the jump to u[k].
  BoucWenOptions bw_options;
  bw_options.alpha = 0.3;
  bw_options.beta = 0.2;
  bw_options.gamma = 0.05;
  SlewRateLimitOptions slew_options;
  slew_options.max_rate_v_per_s = 1000.0;
  std::vector<std::unique_ptr<Actuator>> parts;
  parts.push_back(std::make_unique<SlewRateLimit>(slew_options));
  parts.push_back(std::make_unique<BoucWenHysteresis>(bw_options));
  ActuatorChain chain(std::move(parts));
  const double ts = 1e-3;
  const int n = 120;
  Eigen::MatrixXd u(n, 1);
  for (int k = 0; k < n; ++k) u(k, 0) = 4.0 * std::sin(2.0 * M_PI * k / 40.0);
  ContinuousSimulator sim(StaticUnitGain(), &chain, TightOptions());
  ASSERT_EQ(sim.NumActuatorStates(), 1);
  const auto result = sim.Simulate(u, ts);
  ASSERT_TRUE(result.Ok()) << result.solver_flag_name;
  BoucWenHysteresis loop(bw_options);
  loop.Reset(0.0);
  for (int k = 0; k + 1 < n; ++k) {
    loop.Step(u(k, 0), ts);
    EXPECT_NEAR(result.z(k + 1, 0), loop.HysteresisState(), kCvodeAgreementTol) << k;
  }
}

TEST(ContinuousSimulator, IntegrationFailureIsReportedWithTheCvodeFlagNotThrown) {
  ContinuousSimulatorOptions options = TightOptions();
  options.max_steps_per_sample = 2;  // far too few for a resonance over a 10 ms interval
  ContinuousSimulator sim(ResonantPlant(), nullptr, options);
  const auto result = sim.Simulate(Eigen::MatrixXd::Ones(5, 2), 1e-2);
  EXPECT_EQ(result.status, SimulationStatus::kSolverFailure);
  EXPECT_EQ(result.solver_flag, -1);  // CV_TOO_MUCH_WORK
  EXPECT_EQ(result.solver_flag_name, "CV_TOO_MUCH_WORK");
  EXPECT_EQ(result.failed_interval, 0);
  EXPECT_NE(result.solver_message.find("mxstep"), std::string::npos) << result.solver_message;
  EXPECT_EQ(result.y.rows(), 1);
}

TEST(ContinuousSimulator, RejectsDiscretePlantsAndBadInputs) {
  StateSpace discrete = ResonantPlant();
  discrete.ts_s = 1e-3;
  EXPECT_THROW(ContinuousSimulator{discrete}, spm::InputError);
  ContinuousSimulator sim(ResonantPlant());
  EXPECT_THROW(sim.Simulate(Eigen::MatrixXd::Ones(3, 1), 1e-3), spm::InputError);
  EXPECT_THROW(sim.Simulate(Eigen::MatrixXd::Ones(3, 2), 0.0), spm::InputError);
  ContinuousSimulatorOptions options;
  options.rel_tol = 0.0;
  EXPECT_THROW(options.Validate(), spm::InputError);
}

}  // namespace
