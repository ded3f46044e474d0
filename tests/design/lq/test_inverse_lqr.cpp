// Inverse LQR (Braker & Pao (37)-(39)): a gain from a known (Q, R) is recovered by both
// formulations; a gain no LQR can produce is flagged with the closest achievable gain.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare_matrices.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/errors.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;

constexpr double kRecoverTol = 1e-6;  // the brief: residual < 1e-6

TEST(InverseLqr, GainFromAKnownWeightPairIsRecoveredByBothFormulations) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 4;
  MatrixXd A(n, n), B(n, 1), C(2, n);
  for (auto* M : {&A, &B, &C})
    for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = g(rng);
  Eigen::EigenSolver<MatrixXd> es(A, false);
  A *= 0.95 / es.eigenvalues().cwiseAbs().maxCoeff();
  const MatrixXd Q0 = C.transpose() * C + 0.1 * MatrixXd::Identity(n, n);
  const MatrixXd R0 = MatrixXd::Constant(1, 1, 2.0);
  const auto lqr = SolveDare(A, B, Q0, R0);
  ASSERT_TRUE(lqr.Ok());
  const auto res = InverseLqr(A, B, lqr.K);
  std::cout << "ipopt: " << res.ipopt.solver.native_name << " residual " << res.ipopt.k_residual_rel << " ("
            << res.ipopt.solver.iterations << " it); nlopt: " << res.nlopt.solver.native_name << " residual "
            << res.nlopt.k_residual_rel << " (" << res.nlopt.solver.iterations << " evals)\n";
  EXPECT_EQ(res.status, InverseLqrStatus::kReachable) << res.message;
  EXPECT_LT(res.ipopt.k_residual_rel, kRecoverTol);
  EXPECT_LT(res.nlopt.k_residual_rel, kRecoverTol);
  EXPECT_LT(res.ipopt.riccati_residual, 1e-8);
  EXPECT_TRUE(spm::test::CompareComplexSets(res.poles, res.requested_poles, 1e-5));
  EXPECT_TRUE(res.lmi39_certified);
  // The found Q is a valid weight: symmetric positive semidefinite.
  Eigen::SelfAdjointEigenSolver<MatrixXd> qe(res.Q);
  EXPECT_GE(qe.eigenvalues()(0), -1e-10 * res.Q.norm());
}

TEST(InverseLqr, GainBeyondTheLqrReachableSetIsFlaggedWithTheClosestGain) {
  // Scalar x+ = 0.5 x + u: LQR gives a - b k = a r / (r + b^2 p) in (0, 0.5], never negative.
  // K = 0.9 places the pole at -0.4: not reachable; the closest LQR gains approach k = 0.5.
  const MatrixXd A = MatrixXd::Constant(1, 1, 0.5), B = MatrixXd::Constant(1, 1, 1.0);
  const MatrixXd K = MatrixXd::Constant(1, 1, 0.9);
  const auto res = InverseLqr(A, B, K);
  EXPECT_EQ(res.status, InverseLqrStatus::kNotReachable);
  EXPECT_NE(res.message.find("not reachable"), std::string::npos);
  ASSERT_EQ(res.K.size(), 1);
  EXPECT_GT(res.K(0, 0), 0.0);
  EXPECT_LE(res.K(0, 0), 0.5 + 1e-9);
  EXPECT_NEAR(res.k_residual_rel, 0.4 / 0.9, 1e-3);  // closest achievable: k -> 0.5
}

TEST(InverseLqr, DestabilizingGainIsNotReachable) {
  const MatrixXd A = MatrixXd::Constant(1, 1, 0.5), B = MatrixXd::Constant(1, 1, 1.0);
  const auto res = InverseLqr(A, B, MatrixXd::Constant(1, 1, 2.0));  // pole at -1.5
  EXPECT_EQ(res.status, InverseLqrStatus::kNotReachable);
  EXPECT_FALSE(res.ipopt.ran);
}

TEST(InverseLqr, SteinSolverMatchesTheScalarClosedForm) {
  const MatrixXd X = SolveStein(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Constant(1, 1, 3.0));
  EXPECT_NEAR(X(0, 0), 3.0 / (1 - 0.25), 1e-14);
}

TEST(InverseLqr, WrongSizesAreInputErrors) {
  EXPECT_THROW(InverseLqr(MatrixXd::Identity(2, 2) * 0.5, MatrixXd::Ones(2, 1), MatrixXd::Ones(1, 3)), spm::InputError);
}

}  // namespace
}  // namespace spm::design
