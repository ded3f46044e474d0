// ContinuousSimulator (CVODE) against the exact ZOH discretization, closed forms of a
// slew-limited ramp, the exact sample-loop creep and the rate-independent Bouc-Wen path; the
// exact sampled-data integrator (kExactZoh) against a closed form and against CVODE.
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

// A Bouc-Wen loop of visible width (alpha 0.3, beta 0.2, gamma 0.05, n = 1).
BoucWenOptions WideBoucWen() {
  BoucWenOptions options;
  options.alpha = 0.3;
  options.beta = 0.2;
  options.gamma = 0.05;
  return options;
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
  const BoucWenOptions bw_options = WideBoucWen();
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

// kExactZoh is exact: what is left is round-off of the matrix exponential and of the samples'
// matrix-vector products (states of size ~1, a few hundred samples).
constexpr double kExactZohRoundOffTol = 1e-12;

// Prandtl-Ishlinskii plays then creep with one mode: the truth actuator's structure, small.
std::unique_ptr<Actuator> PlaysThenOneCreepMode(double tau_s, double gamma) {
  PrandtlIshlinskiiOptions pi;
  pi.thresholds_v = {0.0, 0.3, 1.5};
  pi.weights = {0.8, 0.1, 0.1};
  LogCreepOptions creep;
  creep.gamma_per_decade = gamma;
  creep.tau_min_s = tau_s;
  creep.tau_max_s = tau_s;
  creep.modes_per_decade = 1;  // one mode, gain g = gamma
  std::vector<std::unique_ptr<Actuator>> parts;
  parts.push_back(std::make_unique<PrandtlIshlinskiiHysteresis>(pi));
  parts.push_back(std::make_unique<LogCreep>(creep));
  return std::make_unique<ActuatorChain>(std::move(parts));
}

TEST(ContinuousSimulatorExactZoh, UnitStepThroughPlaysAndCreepIntoAFirstOrderPlantIsTheClosedForm) {
  // From rest at 0, u = 1: the plays move to p_i = max(1 - r_i, 0), so the hysteresis output is
  // c = 0.8 + 0.1 * 0.7 = 0.87 (the 1.5 V play does not move); creep v = c (1 + g (1 - e^{-t/tau}));
  // x' = -a x + a v from 0 gives x = c [(1 + g) + K e^{-t/tau} - (1 + g + K) e^{-a t}],
  // K = -a g / (a - 1 / tau).
  const double a = 300.0, tau = 0.02, g = 0.05, ts = 1e-3, c = 0.87;
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Constant(1, 1, -a);
  sys.B = Eigen::MatrixXd::Constant(1, 1, a);
  sys.C = Eigen::MatrixXd::Ones(1, 1);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  const auto act = PlaysThenOneCreepMode(tau, g);
  ContinuousSimulator sim(sys, act.get(), {}, ContinuousIntegrator::kExactZoh);
  const int n = 200;
  const auto result = sim.Simulate(Eigen::MatrixXd::Ones(n, 1), ts);
  ASSERT_TRUE(result.Ok());
  EXPECT_EQ(result.num_steps, 0);
  const double k_amp = -a * g / (a - 1.0 / tau);
  for (int k = 0; k < n; ++k) {
    const double t = k * ts;
    const double x = c * ((1.0 + g) + k_amp * std::exp(-t / tau) - (1.0 + g + k_amp) * std::exp(-a * t));
    EXPECT_NEAR(result.y(k, 0), x, kExactZohRoundOffTol) << k;
    EXPECT_NEAR(result.v(k, 0), c * (1.0 + g * -std::expm1(-t / tau)), kExactZohRoundOffTol) << k;
  }
}

TEST(ContinuousSimulatorExactZoh, AgreesWithCvodeOnAResonantTwoInputPlantBehindHysteresisAndCreep) {
  // Independent algorithms on the same model: BDF with error control (tight tolerances) and the
  // matrix exponential. Saturation -> Bouc-Wen -> creep covers every held-constant kind and the
  // plant's feedthrough D.
  const double ts = 1e-3;
  const int n = 300;
  Eigen::MatrixXd u(n, 2);
  for (int k = 0; k < n; ++k) {
    u(k, 0) = 3.0 * std::sin(2.0 * M_PI * k / 70.0) + ((k / 50) % 2 ? 0.5 : -0.5);
    u(k, 1) = k < 120 ? 1.5 : -2.5;
  }
  SaturationOptions sat;
  sat.u_max_v = 2.0;
  LogCreepOptions creep;
  creep.gamma_per_decade = 0.05;
  creep.tau_min_s = 0.01;
  creep.tau_max_s = 1.0;
  std::vector<std::unique_ptr<Actuator>> parts;
  parts.push_back(std::make_unique<Saturation>(sat));
  parts.push_back(std::make_unique<BoucWenHysteresis>(WideBoucWen()));
  parts.push_back(std::make_unique<LogCreep>(creep));
  const ActuatorChain chain(std::move(parts));
  Eigen::VectorXd x0(3);
  x0 << 0.1, -2.0, 0.05;
  ContinuousSimulator cvode(ResonantPlant(), &chain, TightOptions());
  ContinuousSimulator exact(ResonantPlant(), &chain, TightOptions(), ContinuousIntegrator::kExactZoh);
  const auto a = cvode.Simulate(u, ts, x0);
  const auto b = exact.Simulate(u, ts, x0);
  ASSERT_TRUE(a.Ok() && b.Ok());
  EXPECT_TRUE(CompareMatrices(b.y, a.y, kCvodeAgreementTol));
  EXPECT_TRUE(CompareMatrices(b.x, a.x, kCvodeAgreementTol));
  EXPECT_TRUE(CompareMatrices(b.z, a.z, kCvodeAgreementTol));
  EXPECT_TRUE(CompareMatrices(b.v, a.v, kCvodeAgreementTol));
  // Not a copy of each other: CVODE's error is there and larger than the round-off.
  EXPECT_GT((b.y - a.y).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(ContinuousSimulatorExactZoh, WithoutActuatorEqualsTheZohLsim) {
  Eigen::MatrixXd u(100, 2);
  for (int k = 0; k < 100; ++k) u.row(k) << std::cos(0.1 * k), (k % 30) < 15 ? 1.0 : 0.0;
  ContinuousSimulator exact(ResonantPlant(), nullptr, {}, ContinuousIntegrator::kExactZoh);
  const auto b = exact.Simulate(u, 1e-3);
  ASSERT_TRUE(b.Ok());
  EXPECT_TRUE(CompareMatrices(b.y, LsimZoh(ResonantPlant(), u, 1e-3).y, kExactZohRoundOffTol));
}

TEST(ContinuousSimulatorExactZoh, RefusesAnActuatorWhoseOutputMovesWithinAHeldSample) {
  SlewRateLimitOptions slew;
  slew.max_rate_v_per_s = 100.0;  // a ramp within the sample: not a constant
  const SlewRateLimit ramp(slew);
  EXPECT_THROW(ContinuousSimulator(ResonantPlant(), &ramp, {}, ContinuousIntegrator::kExactZoh), spm::InputError);
  ContinuousSimulator with_cvode(ResonantPlant(), &ramp, {});  // CVODE takes it
  // A held-constant element after a linear one: its input would vary within the sample.
  std::vector<std::unique_ptr<Actuator>> parts;
  parts.push_back(std::make_unique<LogCreep>());
  parts.push_back(std::make_unique<PrandtlIshlinskiiHysteresis>());
  const ActuatorChain creep_first(std::move(parts));
  EXPECT_THROW(ContinuousSimulator(ResonantPlant(), &creep_first, {}, ContinuousIntegrator::kExactZoh),
               spm::InputError);
  // Without a rate limit the slew element is the identity: accepted.
  const SlewRateLimit none{SlewRateLimitOptions{}};
  ContinuousSimulator identity(ResonantPlant(), &none, {}, ContinuousIntegrator::kExactZoh);
}

}  // namespace
