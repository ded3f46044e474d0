// Tests of spm/sim/interconnect.h: series, parallel, feedback, static gains.
#include "spm/sim/interconnect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "test_plants.h"

namespace {

using spm::InputError;
using spm::sim::Complex;
using spm::sim::StateSpace;
using spm::test::CompareComplexSets;
using spm::test::CompareMatrices;

// FRF algebra of O(1) random blocks: products and one small inverse, a few eps * cond.
constexpr double kAlgebraTol = 1e-11;
// Poles/DC gains of first-order closed forms.
constexpr double kClosedFormTol = 1e-13;

using spm::test::MakeStateSpace;

StateSpace Random(std::mt19937& rng, int n, int m, int p, double ts = 0.0, int delay = 0) {
  std::normal_distribution<double> N01;
  Eigen::MatrixXd A(n, n), B(n, m), C(p, n), D(p, m);
  for (auto* M : {&A, &B, &C, &D}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
  if (ts > 0) A *= 0.8 / std::sqrt(static_cast<double>(n)); else A -= 3.0 * Eigen::MatrixXd::Identity(n, n);
  D *= 0.3;
  return MakeStateSpace(A, B, C, D, ts, delay);
}

StateSpace Lag(double a, double ts = 0.0) {  // 1 / (s + a), continuous
  return MakeStateSpace(Eigen::MatrixXd::Constant(1, 1, -a), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
              Eigen::MatrixXd::Zero(1, 1), ts);
}

TEST(Series, FrfIsTheProductOfThePartsFrfs) {
  std::mt19937 rng(2);
  const StateSpace g1 = Random(rng, 3, 2, 3), g2 = Random(rng, 4, 3, 1);
  const StateSpace s = spm::sim::Series(g1, g2);
  EXPECT_EQ(s.NumStates(), 7);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e2, 40);
  const auto f1 = spm::sim::FrequencyResponse(g1, w), f2 = spm::sim::FrequencyResponse(g2, w),
             fs = spm::sim::FrequencyResponse(s, w);
  for (size_t i = 0; i < fs.size(); ++i) EXPECT_TRUE(CompareMatrices(fs[i], Eigen::MatrixXcd(f2[i] * f1[i]), kAlgebraTol));
}

TEST(Series, OfDelayedDiscreteModelsAddsTheDelays) {
  std::mt19937 rng(4);
  const StateSpace g1 = Random(rng, 2, 1, 1, 1e-3, 3), g2 = Random(rng, 3, 1, 1, 1e-3, 2);
  const StateSpace s = spm::sim::Series(g1, g2);
  EXPECT_EQ(s.input_delay_samples, 0);
  EXPECT_EQ(s.NumStates(), 2 + 3 + 3 + 2);
  const Eigen::VectorXd w = spm::sim::LogSpace(1.0, 3000.0, 40);
  const auto f1 = spm::sim::FrequencyResponse(g1, w), f2 = spm::sim::FrequencyResponse(g2, w),
             fs = spm::sim::FrequencyResponse(s, w);
  for (size_t i = 0; i < fs.size(); ++i) EXPECT_TRUE(CompareMatrices(fs[i], Eigen::MatrixXcd(f2[i] * f1[i]), kAlgebraTol));
}

TEST(Series, RejectsSizeAndSampleTimeMismatch) {
  std::mt19937 rng(6);
  EXPECT_THROW(spm::sim::Series(Random(rng, 2, 1, 2), Random(rng, 2, 1, 1)), InputError);
  EXPECT_THROW(spm::sim::Series(Random(rng, 2, 1, 1, 1e-3), Random(rng, 2, 1, 1, 2e-3)), InputError);
  EXPECT_THROW(spm::sim::Series(Random(rng, 2, 1, 1), Random(rng, 2, 1, 1, 1e-3)), InputError);
  StateSpace nan = Random(rng, 2, 1, 1);
  nan.A(1, 1) = std::nan("");
  EXPECT_THROW(spm::sim::Series(nan, Random(rng, 2, 1, 1)), InputError);
}

TEST(Parallel, FrfIsTheSumOfThePartsFrfs) {
  std::mt19937 rng(8);
  const StateSpace g1 = Random(rng, 3, 2, 2), g2 = Random(rng, 2, 2, 2);
  const StateSpace s = spm::sim::Parallel(g1, g2);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e2, 40);
  const auto f1 = spm::sim::FrequencyResponse(g1, w), f2 = spm::sim::FrequencyResponse(g2, w),
             fs = spm::sim::FrequencyResponse(s, w);
  for (size_t i = 0; i < fs.size(); ++i) EXPECT_TRUE(CompareMatrices(fs[i], Eigen::MatrixXcd(f1[i] + f2[i]), kAlgebraTol));
}

TEST(Parallel, RejectsSizeAndSampleTimeMismatch) {
  std::mt19937 rng(10);
  EXPECT_THROW(spm::sim::Parallel(Random(rng, 2, 1, 2), Random(rng, 2, 1, 1)), InputError);
  EXPECT_THROW(spm::sim::Parallel(Random(rng, 2, 1, 1, 1e-3), Random(rng, 2, 1, 1, 1e-4)), InputError);
}

TEST(Feedback, UnityNegativeFeedbackOfOneOverSPlusOneIsOneOverSPlusTwo) {
  const StateSpace cl = spm::sim::Feedback(Lag(1.0), spm::sim::StaticGain(Eigen::MatrixXd::Ones(1, 1)));
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(cl), {{-2.0, 0.0}}, kClosedFormTol));
  EXPECT_NEAR(spm::sim::DcGain(cl)(0, 0), 0.5, kClosedFormTol);
}

TEST(Feedback, UnityPositiveFeedbackOfOneOverSPlusOneIsAnIntegrator) {
  const StateSpace cl = spm::sim::Feedback(Lag(1.0), spm::sim::StaticGain(Eigen::MatrixXd::Ones(1, 1)), -1.0);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(cl), {{0.0, 0.0}}, kClosedFormTol));
}

TEST(Feedback, FrfIsOneOverIPlusGHTimesGForMimoWithFeedthrough) {
  std::mt19937 rng(12);
  const StateSpace g = Random(rng, 4, 2, 3), h = Random(rng, 3, 3, 2);
  for (double sign : {1.0, -1.0}) {
    const StateSpace cl = spm::sim::Feedback(g, h, sign);
    const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e2, 40);
    const auto fg = spm::sim::FrequencyResponse(g, w), fh = spm::sim::FrequencyResponse(h, w),
               fc = spm::sim::FrequencyResponse(cl, w);
    for (size_t i = 0; i < fc.size(); ++i) {
      // y = G e, e = u - sign H y  =>  y = (I + sign G H)^-1 G u.
      const Eigen::MatrixXcd ref = (Eigen::MatrixXcd::Identity(3, 3) + sign * fg[i] * fh[i]).lu().solve(fg[i]);
      EXPECT_TRUE(CompareMatrices(fc[i], ref, kAlgebraTol)) << "sign " << sign << " w " << w(i);
    }
  }
}

TEST(Feedback, StaticLoopWithFeedthroughSolvesTheAlgebraicLoop) {
  // G = 2, H = 1, negative feedback: 2 / (1 + 2) = 2/3.
  const StateSpace cl = spm::sim::Feedback(spm::sim::StaticGain(Eigen::MatrixXd::Constant(1, 1, 2.0)),
                                           spm::sim::StaticGain(Eigen::MatrixXd::Ones(1, 1)));
  EXPECT_NEAR(cl.D(0, 0), 2.0 / 3.0, kClosedFormTol);
}

TEST(Feedback, OfDelayedDiscreteLoopMatchesTheFrfAlgebra) {
  std::mt19937 rng(14);
  const StateSpace g = Random(rng, 3, 1, 1, 4e-5, 9), h = Random(rng, 2, 1, 1, 4e-5, 0);
  const StateSpace cl = spm::sim::Feedback(g, h);
  const Eigen::VectorXd w = spm::sim::LogSpace(10.0, 7e4, 60);
  const Eigen::VectorXcd fg = spm::sim::FrequencyResponseSiso(g, w), fh = spm::sim::FrequencyResponseSiso(h, w),
                         fc = spm::sim::FrequencyResponseSiso(cl, w);
  const Eigen::VectorXcd ref = fg.array() / (1.0 + fg.array() * fh.array());
  EXPECT_TRUE(CompareMatrices(fc, ref, kAlgebraTol));
}

TEST(Feedback, RejectsAlgebraicLoopsBadSignsAndMismatches) {
  const StateSpace one = spm::sim::StaticGain(Eigen::MatrixXd::Ones(1, 1));
  EXPECT_THROW(spm::sim::Feedback(one, one, -1.0), InputError);  // 1 - 1 = 0
  EXPECT_THROW(spm::sim::Feedback(Lag(1.0), one, 0.5), InputError);
  EXPECT_THROW(spm::sim::Feedback(Lag(1.0), spm::sim::StaticGain(Eigen::MatrixXd::Ones(2, 1))), InputError);
  EXPECT_THROW(spm::sim::Feedback(Lag(1.0, 1e-3), one), InputError);
}

TEST(StaticGain, HasNoStatesAndTheGivenGainAndSampleTime) {
  Eigen::MatrixXd K(2, 3);
  K << 1, 2, 3, 4, 5, 6;
  const StateSpace s = spm::sim::StaticGain(K, 1e-3);
  EXPECT_EQ(s.NumStates(), 0);
  EXPECT_EQ(s.NumInputs(), 3);
  EXPECT_EQ(s.NumOutputs(), 2);
  EXPECT_EQ(s.ts_s, 1e-3);
  EXPECT_TRUE(CompareMatrices(spm::sim::DcGain(s), K, 0.0));
}

TEST(StaticGain, RejectsNaNAndNegativeSampleTime) {
  EXPECT_THROW(spm::sim::StaticGain(Eigen::MatrixXd::Constant(1, 1, std::nan(""))), InputError);
  EXPECT_THROW(spm::sim::StaticGain(Eigen::MatrixXd::Ones(1, 1), -1.0), InputError);
}

}  // namespace
