// Actuator nonlinearities in the sample loop: limits, ramps, loop symmetry, rate independence,
// closed forms of the play operator, the Bouc-Wen loading curve and the creep modes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "spm/sim/actuators.h"
#include "spm/sim/errors.h"

namespace {

using namespace spm::sim;

// Rounding of a sum of a few O(1) terms.
constexpr double kRoundingTol = 1e-12;
// RK4 along the input path with steps <= 1e-3 V: local error ~ (1e-3)^5 |h^(5)|, a few thousand
// steps: far below 1e-10 for the O(1) loops used here.
constexpr double kRk4PathTol = 1e-10;

// Triangle path: loading 0 -> +a in `per_quarter` samples, then `segments` half periods of
// 2 per_quarter samples each (+a -> -a, -a -> +a, ...).
std::vector<double> Triangle(double a, int per_quarter, int segments) {
  std::vector<double> u;
  const double step = a / per_quarter;
  for (int j = 1; j <= per_quarter; ++j) u.push_back(j * step);
  double start = a;
  for (int s = 0; s < segments; ++s) {
    const double direction = start > 0.0 ? -1.0 : 1.0;
    for (int j = 1; j <= 2 * per_quarter; ++j) u.push_back(start + direction * (j * step));
    start = -start;
  }
  return u;
}

TEST(Saturation, OutputNeverExceedsTheLimitAndPassesSmallInputs) {
  SaturationOptions options;
  options.u_max_v = 2.5;
  Saturation sat(options);
  for (int k = -400; k <= 400; ++k) {
    const double u = k * 0.02;
    const double v = sat.Step(u, 1e-3);
    EXPECT_LE(std::abs(v), 2.5);
    if (std::abs(u) <= 2.5) {
      EXPECT_EQ(v, u);
    }
  }
}

TEST(SlewRateLimit, StepBecomesARampOfCeilHeightOverDeltaSamples) {
  SlewRateLimitOptions options;
  options.max_delta_v_per_sample = 0.15;
  SlewRateLimit slew(options);
  slew.Reset(0.0);
  const double height = 1.0;  // ceil(1 / 0.15) = 7 samples of ramp
  std::vector<double> v;
  for (int k = 0; k < 12; ++k) v.push_back(slew.Step(height, 1e-3));
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(v[k], 0.15 * (k + 1), kRoundingTol) << k;
  for (int k = 6; k < 12; ++k) EXPECT_EQ(v[k], height) << k;
}

TEST(SlewRateLimit, RateInVoltsPerSecondLimitsTheChangePerSampleByRateTimesTs) {
  SlewRateLimitOptions options;
  options.max_rate_v_per_s = 100.0;  // 0.1 V per sample at ts = 1e-3 s
  SlewRateLimit slew(options);
  slew.Reset(0.0);
  double previous = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double u = 3.0 * std::sin(0.2 * k) + ((k / 17) % 2 ? 2.0 : -2.0);
    const double v = slew.Step(u, 1e-3);
    EXPECT_LE(std::abs(v - previous), 0.1 + kRoundingTol) << k;
    previous = v;
  }
}

TEST(PrandtlIshlinskii, SinglePlayLoadingCurveIsTheInputMinusTheThreshold) {
  PrandtlIshlinskiiOptions options;
  options.thresholds_v = {0.5};
  options.weights = {2.0};
  PrandtlIshlinskiiHysteresis pi(options);
  pi.Reset(0.0);
  for (int k = 1; k <= 30; ++k) {
    const double u = 0.1 * k;
    EXPECT_NEAR(pi.Step(u, 1e-3), 2.0 * std::max(0.0, u - 0.5), kRoundingTol);
  }
  // Reversal at 3.0: the play holds 2.5 until u has come down by 2 r = 1.0.
  EXPECT_NEAR(pi.Step(2.2, 1e-3), 2.0 * 2.5, kRoundingTol);
  EXPECT_NEAR(pi.Step(1.5, 1e-3), 2.0 * 2.0, kRoundingTol);
}

TEST(PrandtlIshlinskii, PeriodicLoopIsPointSymmetric) {
  PrandtlIshlinskiiHysteresis pi;  // default thresholds 0..4 V
  pi.Reset(0.0);
  const int q = 50;
  const double a = 5.0;
  const std::vector<double> u = Triangle(a, q, 4);  // load, then two full cycles
  std::vector<double> v;
  for (double x : u) v.push_back(pi.Step(x, 1e-3));
  // Loading [0, q), then halves of 2q samples: the second cycle's descending half is
  // [5q, 7q) and its ascending half [7q, 9q).
  const int desc0 = 5 * q, asc0 = 7 * q;
  for (int j = 0; j < 2 * q; ++j) {
    // u_desc(j) = a - (j+1) a/q, u_asc(j) = -a + (j+1) a/q = -u_desc(j): v_asc = -v_desc.
    ASSERT_NEAR(u[asc0 + j], -u[desc0 + j], kRoundingTol);
    EXPECT_NEAR(v[asc0 + j], -v[desc0 + j], kRoundingTol) << j;
  }
}

TEST(PrandtlIshlinskii, SameInputPathAtTwoSpeedsGivesTheSameOutput) {
  const int q = 20, speed = 3;
  const std::vector<double> slow = Triangle(4.5, speed * q, 3);
  const std::vector<double> fast = Triangle(4.5, q, 3);
  PrandtlIshlinskiiHysteresis a, b;
  a.Reset(0.0);
  b.Reset(0.0);
  std::vector<double> v_slow, v_fast;
  for (double x : slow) v_slow.push_back(a.Step(x, 1e-4));
  for (double x : fast) v_fast.push_back(b.Step(x, 1e-3));
  ASSERT_EQ(v_slow.size(), speed * v_fast.size());
  for (size_t k = 0; k < v_fast.size(); ++k) {
    const size_t k_slow = speed * (k + 1) - 1;  // same input value
    ASSERT_NEAR(slow[k_slow], fast[k], kRoundingTol);
    EXPECT_NEAR(v_slow[k_slow], v_fast[k], kRoundingTol) << k;
  }
}

TEST(BoucWen, LoadingCurveFromRestMatchesTheClosedFormForNEqualsOne) {
  // dh/du = alpha d - (beta + gamma) h for du > 0, h >= 0:
  // h(u) = alpha d / (beta + gamma) (1 - exp(-(beta + gamma) u)).
  BoucWenOptions options;
  options.alpha = 0.4;
  options.beta = 0.3;
  options.gamma = 0.1;
  BoucWenHysteresis bw(options);
  bw.Reset(0.0);
  for (int k = 1; k <= 20; ++k) {
    const double u = 0.5 * k;
    const double v = bw.Step(u, 1e-3);
    const double h = 0.4 / 0.4 * (1.0 - std::exp(-0.4 * u));
    EXPECT_NEAR(bw.HysteresisState(), h, kRk4PathTol) << u;
    EXPECT_NEAR(v, u - h, kRk4PathTol);
  }
}

TEST(BoucWen, SameInputPathAtTwoSpeedsGivesTheSameOutputAndHStaysBounded) {
  for (double n : {1.0, 2.0}) {
    BoucWenOptions options;
    options.alpha = 0.3;
    options.beta = 0.2;
    options.gamma = 0.05;
    options.n = n;
    const double h_bound = std::pow(options.alpha * options.d / (options.beta + options.gamma), 1.0 / n);
    // n = 1 is integrated in closed form (rounding only); n = 2 by RK4 along the path.
    const double tol = n == 1.0 ? kRoundingTol : kRk4PathTol;
    const int q = 10, speed = 4;
    const std::vector<double> slow = Triangle(6.0, speed * q, 4);
    const std::vector<double> fast = Triangle(6.0, q, 4);
    BoucWenHysteresis a(options), b(options);
    a.Reset(0.0);
    b.Reset(0.0);
    std::vector<double> v_slow;
    for (double x : slow) {
      v_slow.push_back(a.Step(x, 1e-4));
      EXPECT_LE(std::abs(a.HysteresisState()), h_bound);
    }
    for (size_t k = 0; k < fast.size(); ++k) {
      const double v = b.Step(fast[k], 1e-3);
      EXPECT_NEAR(v_slow[speed * (k + 1) - 1], v, tol) << "n " << n << ", k " << k;
    }
  }
}

TEST(LogCreep, StepResponseOfTheModesMatchesTheirClosedForm) {
  LogCreepOptions options;
  options.gamma_per_decade = 0.02;
  LogCreep creep(options);
  creep.Reset(0.0);
  const double ts = 1e-3;
  const auto& tau = creep.ModeTimeConstants();
  for (int k = 0; k < 500; ++k) {
    const double v = creep.Step(1.0, ts);
    double expected = 1.0;
    for (double t_i : tau) expected += creep.ModeGain() * -std::expm1(-k * ts / t_i);
    EXPECT_NEAR(v, expected, kRoundingTol) << k;
  }
}

TEST(LogCreep, StepResponseGrowsByGammaPerDecadeInsideTheModeRange) {
  // Source of the tolerance: with 3 modes per decade over [0.01, 1000] s the mode sum's slope
  // between t = 1 s and 10 s is 0.9974 gamma (computed offline from the closed form): < 1 %.
  constexpr double kLogLawRipple = 0.01;
  LogCreepOptions options;
  options.gamma_per_decade = 0.05;
  options.tau_min_s = 0.01;
  options.tau_max_s = 1000.0;
  LogCreep creep(options);
  creep.Reset(0.0);
  const double ts = 1e-3;
  double v1 = 0.0, v10 = 0.0;
  for (int k = 0; k <= 10000; ++k) {
    const double v = creep.Step(1.0, ts);
    if (k == 1000) v1 = v;
    if (k == 10000) v10 = v;
  }
  EXPECT_NEAR((v10 - v1) / options.gamma_per_decade, 1.0, kLogLawRipple);
}

TEST(ActuatorChain, SaturationThenSlewRampsToTheLimit) {
  std::vector<std::unique_ptr<Actuator>> parts;
  SaturationOptions sat;
  sat.u_max_v = 2.0;
  SlewRateLimitOptions slew;
  slew.max_delta_v_per_sample = 0.5;
  parts.push_back(std::make_unique<Saturation>(sat));
  parts.push_back(std::make_unique<SlewRateLimit>(slew));
  ActuatorChain chain(std::move(parts));
  chain.Reset(0.0);
  const std::vector<double> expected = {0.5, 1.0, 1.5, 2.0, 2.0, 2.0};
  for (double e : expected) EXPECT_NEAR(chain.Step(10.0, 1e-3), e, kRoundingTol);
  auto copy = chain.Clone();
  EXPECT_NEAR(copy->Step(-10.0, 1e-3), 1.5, kRoundingTol);  // the clone carries the state
}

TEST(ActuatorOptions, InvalidValuesThrowAViolatedConstraint) {
  SaturationOptions sat;
  sat.u_max_v = -1.0;
  EXPECT_THROW(Saturation{sat}, spm::InputError);
  PrandtlIshlinskiiOptions pi;
  pi.thresholds_v = {0.0, 1.0};
  pi.weights = {1.0};
  EXPECT_THROW(PrandtlIshlinskiiHysteresis{pi}, spm::InputError);
  BoucWenOptions bw;
  bw.gamma = 1.0;  // |gamma| > beta
  try {
    BoucWenHysteresis h(bw);
    FAIL() << "no throw";
  } catch (const spm::InputError& e) {
    EXPECT_NE(e.What().find("Violated constraint"), std::string::npos);
  }
  LogCreepOptions creep;
  creep.tau_max_s = 0.001;
  EXPECT_THROW(LogCreep{creep}, spm::InputError);
}

}  // namespace
