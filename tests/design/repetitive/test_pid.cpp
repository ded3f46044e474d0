// Tests of the discrete PID of Aridogan, Shan & Leang eq. (14) (spm/design/repetitive/pid.h).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/design/repetitive/pid.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/simulate.h"

namespace spm::design {
namespace {

using Complex = std::complex<double>;

// Rounding of a 2-state realization evaluated at |z| = 1 (entries ~ 1e4): a few ulps of the
// largest term.
constexpr double kFrfTol = 1e-12;
// Two evaluations of the same recursion in a different order over 2000 samples.
constexpr double kSimTol = 1e-12;

TEST(Pid, StateSpaceHasTheTransferFunctionOfEq14WithTheSampleTimeExplicit) {
  const PidOptions o;  // paper: Kp = 1, Ki = 1450 1/s, Kd = 0.0002 s, Ts = 1e-4 s
  const sim::StateSpace g = PidToStateSpace(o);
  ASSERT_EQ(g.NumStates(), 2);
  Eigen::VectorXd omega(5);
  omega << 2 * std::numbers::pi * 1.0, 2 * std::numbers::pi * 25.0, 2 * std::numbers::pi * 486.0,
      2 * std::numbers::pi * 2000.0, 2 * std::numbers::pi * 4999.0;
  const Eigen::VectorXcd h = sim::FrequencyResponseSiso(g, omega);
  for (int i = 0; i < omega.size(); ++i) {
    const Complex z = std::polar(1.0, omega(i) * o.sample_time_s);
    const Complex ref = o.kp + o.ki_per_s * o.sample_time_s * z / (z - 1.0) +
                        o.kd_s * (z - 1.0) / (o.sample_time_s * z);
    EXPECT_LT(std::abs(h(i) - ref), kFrfTol * std::max(1.0, std::abs(ref))) << "omega " << omega(i);
  }
}

TEST(Pid, ReadingWithSampleTimeGivesThePapersPidErrorLevels) {
  // |1/(1 + G_c)| for a unit plant: about 2 % at 5 Hz and 10 % at 25 Hz, the order of the PID
  // errors of the paper (Table 2: 2.01 % and 9.16 %), while the literal per-sample reading
  // (K_i z/(z-1) with K_i = 1450) would give 0.01 % at 25 Hz.
  const PidOptions o;
  auto sens = [&](double f_hz, double ki_factor) {
    const Complex z = std::polar(1.0, 2 * std::numbers::pi * f_hz * o.sample_time_s);
    const Complex gc = o.kp + o.ki_per_s * ki_factor * z / (z - 1.0) + o.kd_s * (z - 1.0) / (o.sample_time_s * z);
    return std::abs(1.0 / (1.0 + gc));
  };
  EXPECT_NEAR(sens(5.0, o.sample_time_s), 0.0216, 0.001);
  EXPECT_NEAR(sens(25.0, o.sample_time_s), 0.106, 0.002);
  EXPECT_LT(sens(25.0, 1.0), 1e-3);
}

TEST(Pid, SampleBySampleLawEqualsTheStateSpaceModelOnARandomInput) {
  PidOptions o;
  o.kp = 0.7;
  o.ki_per_s = 900.0;
  o.kd_s = 3e-4;
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  const int n = 2000;
  Eigen::MatrixXd e(n, 1);
  for (int k = 0; k < n; ++k) e(k, 0) = nd(gen);
  const sim::LsimResult ref = sim::Lsim(PidToStateSpace(o), e);
  PidController pid(o);
  Eigen::VectorXd u(n);
  for (int k = 0; k < n; ++k) u(k) = pid.Step(e(k, 0));
  EXPECT_TRUE(spm::test::CompareMatrices(u, Eigen::VectorXd(ref.y.col(0)), kSimTol));
  pid.Reset();
  EXPECT_EQ(pid.Integral(), 0.0);
  EXPECT_EQ(pid.PreviousError(), 0.0);
}

TEST(Pid, StepResponseIsProportionalPlusRampPlusDerivativeKick) {
  // Unit step error: u[0] = Kp + Ki Ts + Kd/Ts, u[k] = Kp + Ki Ts (k + 1) for k >= 1.
  const PidOptions o;
  PidController pid(o);
  const double u0 = pid.Step(1.0);
  EXPECT_NEAR(u0, 1.0 + 0.145 + 2.0, 1e-12);
  for (int k = 1; k < 10; ++k) {
    EXPECT_NEAR(pid.Step(1.0), 1.0 + 0.145 * (k + 1), 1e-12) << k;
  }
}

TEST(Pid, InvalidGainsOrSampleTimeThrowInputError) {
  PidOptions o;
  o.sample_time_s = 0.0;
  EXPECT_THROW(PidToStateSpace(o), InputError);
  o = PidOptions{};
  o.ki_per_s = -1.0;
  EXPECT_THROW(PidController{o}, InputError);
  o = PidOptions{};
  o.kd_s = std::nan("");
  EXPECT_THROW(o.Validate(), InputError);
}

TEST(Pid, VisitFieldsListsEveryFieldOnce) {
  PidOptions o;
  int count = 0;
  o.VisitFields([&](const char*, auto&, const char*, const char*) { ++count; });
  EXPECT_EQ(count, 4);
}

}  // namespace
}  // namespace spm::design
