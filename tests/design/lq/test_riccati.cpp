// DARE / CARE: closed forms, DAREX benchmark solutions, residuals and agreement of the ordered
// Schur and doubling paths on random systems.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare_matrices.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/errors.h"

namespace spm::design {
namespace {

using Eigen::MatrixXd;

// Backward-stable solvers on well-conditioned problems: residual ~ n eps times the problem's
// condition (random 10-state problems reach a few 1e-12).
constexpr double kResidualTol = 1e-11;
// Agreement of two independent solvers / an exact reference on well-conditioned problems
// (condition numbers of the DAREX examples below are <= 1e3).
constexpr double kSolutionTol = 1e-10;

MatrixXd M1(double v) { return MatrixXd::Constant(1, 1, v); }

TEST(Dare, ScalarSolutionMatchesTheClosedForm) {
  // p = a^2 p - a^2 b^2 p^2 / (r + b^2 p) + q  <=>  b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0.
  const double a = 1.2, b = 0.5, q = 2.0, r = 0.3;
  const double c1 = r * (1 - a * a) - q * b * b;
  const double p = (-c1 + std::sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b);
  const double k = a * b * p / (r + b * b * p);
  for (auto method : {RiccatiMethod::kSchur, RiccatiMethod::kDoubling}) {
    const auto res = SolveDare(M1(a), M1(b), M1(q), M1(r), {}, method);
    ASSERT_TRUE(res.Ok()) << res.message;
    EXPECT_NEAR(res.P(0, 0), p, kSolutionTol * p);
    EXPECT_NEAR(res.K(0, 0), k, kSolutionTol * k);
    EXPECT_NEAR(res.closed_loop_poles[0].real(), a - b * k, kSolutionTol);
    EXPECT_LT(res.residual, kResidualTol);
  }
}

// DAREX: P. Benner, A. J. Laub, V. Mehrmann, "A collection of benchmark examples for the
// numerical solution of algebraic Riccati equations II: discrete-time case", Tech. Report
// SPC 95_23, TU Chemnitz-Zwickau, 1995 (darex.m), examples with exact solutions.
TEST(Dare, DarexExample1MatchesTheGoldenRatioSolution) {
  MatrixXd A(2, 2), B(2, 1), Q(2, 2);
  A << 4, 3, -4.5, -3.5;
  B << 1, -1;
  Q << 9, 6, 6, 4;
  const MatrixXd X = (1 + std::sqrt(5.0)) / 2 * Q;
  for (auto method : {RiccatiMethod::kSchur, RiccatiMethod::kDoubling}) {
    const auto res = SolveDare(A, B, Q, M1(1.0), {}, method);
    ASSERT_TRUE(res.Ok()) << res.message;
    EXPECT_TRUE(spm::test::CompareMatrices(res.P, X, kSolutionTol));
  }
}

TEST(Dare, DarexExample3WithSingularRMatchesTheIdentity) {
  MatrixXd A(2, 2), B(2, 1), Q(2, 2);
  A << 2, -1, 1, 0;
  B << 1, 0;
  Q << 0, 0, 0, 1;
  const auto res = SolveDare(A, B, Q, M1(0.0));
  ASSERT_TRUE(res.Ok()) << res.message;
  EXPECT_TRUE(spm::test::CompareMatrices(res.P, MatrixXd::Identity(2, 2), kSolutionTol));
}

TEST(Dare, DarexExample5WithNilpotentAMatchesTheExactSolution) {
  MatrixXd A(2, 2), B(2, 1), Q(2, 2), X(2, 2);
  A << 0, 1, 0, 0;
  B << 0, 1;
  Q << 1, 2, 2, 4;
  X << 1, 2, 2, 2 + std::sqrt(5.0);
  const auto res = SolveDare(A, B, Q, M1(1.0));
  ASSERT_TRUE(res.Ok()) << res.message;
  EXPECT_TRUE(spm::test::CompareMatrices(res.P, X, kSolutionTol));
}

TEST(Dare, DarexExample12IllScaledMatchesTheExactSolution) {
  const double d = 1e4;
  MatrixXd A(2, 2), B(2, 1), X(2, 2);
  A << 0, d, 0, 0;
  B << 0, 1;
  X << 1, 0, 0, 1 + d * d;
  const auto res = SolveDare(A, B, MatrixXd::Identity(2, 2), M1(1.0));
  ASSERT_TRUE(res.Ok()) << res.message;
  // Condition ~ d^2: relative accuracy ~ eps d^2 = 2e-8 in the worst entry.
  EXPECT_TRUE(spm::test::CompareMatrices(res.P, X, 1e-7));
}

TEST(Dare, DarexExample15DelayChainMatchesDiagOneToN) {
  // A = shift matrix (a pure delay chain like S of eq. (6)), B = e_n, Q = I, R = 1: X = diag(1..n).
  const int n = 20;
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1);
  for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
  B(n - 1, 0) = 1.0;
  MatrixXd X = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) X(i, i) = i + 1;
  for (auto method : {RiccatiMethod::kSchur, RiccatiMethod::kDoubling}) {
    const auto res = SolveDare(A, B, MatrixXd::Identity(n, n), M1(1.0), {}, method);
    ASSERT_TRUE(res.Ok()) << res.message;
    std::cout << "delay chain n = " << n << ": requested " << (method == RiccatiMethod::kSchur ? "schur" : "doubling")
              << ", used " << res.method_used << "\n";
    EXPECT_TRUE(spm::test::CompareMatrices(res.P, X, kSolutionTol));
  }
}

TEST(Dare, RandomStabilizableSystemsHaveSmallResidualAndBothPathsAgree) {
  std::mt19937 rng(20261213);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 8, m = 1 + trial % 3, p = 1 + trial % 2;
    MatrixXd A(n, n), B(n, m), C(p, n);
    for (auto* M : {&A, &B, &C})
      for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = g(rng);
    // Spectral radius about 1.3: unstable modes that the control must stabilize.
    Eigen::EigenSolver<MatrixXd> es(A, false);
    A *= 1.3 / es.eigenvalues().cwiseAbs().maxCoeff();
    const MatrixXd Q = C.transpose() * C + 1e-3 * MatrixXd::Identity(n, n);
    const MatrixXd R = MatrixXd::Identity(m, m) * (0.5 + trial % 3);
    const auto schur = SolveDare(A, B, Q, R);
    const auto sda = SolveDare(A, B, Q, R, {}, RiccatiMethod::kDoubling);
    ASSERT_TRUE(schur.Ok()) << "trial " << trial << ": " << schur.message;
    EXPECT_EQ(schur.method_used, "schur") << "trial " << trial;  // no fallback: two independent paths
    ASSERT_TRUE(sda.Ok()) << "trial " << trial << ": " << sda.message;
    EXPECT_LT(schur.residual, kResidualTol) << "trial " << trial;
    EXPECT_LT(sda.residual, kResidualTol) << "trial " << trial;
    // Random problems may be moderately ill conditioned: agreement to 1e-8 relative.
    EXPECT_TRUE(spm::test::CompareMatrices(schur.P, sda.P, 1e-8 * std::max(1.0, schur.P.norm()), false))
        << "trial " << trial;
    for (const auto& z : schur.closed_loop_poles) EXPECT_LT(std::abs(z), 1.0);
  }
}

TEST(Dare, UnstabilizableSystemIsAnInputError) {
  MatrixXd A(2, 2), B(2, 1);
  A << 1.5, 0, 0, 0.5;
  B << 0, 1;
  EXPECT_THROW(SolveDare(A, B, MatrixXd::Identity(2, 2), M1(1.0)), spm::InputError);
}

TEST(Dare, UndetectableSystemIsAnInputError) {
  MatrixXd A(2, 2), B(2, 1), Q = MatrixXd::Zero(2, 2);
  A << 1.5, 0, 0, 0.5;
  B << 1, 1;
  Q(1, 1) = 1.0;
  EXPECT_THROW(SolveDare(A, B, Q, M1(1.0)), spm::InputError);
}

TEST(Dare, UnobservableModeOnTheUnitCircleGivesNoStabilizingSolutionStatus) {
  // A rotation (|lambda| = 1) with Q = 0: every pencil eigenvalue lies on the unit circle.
  const double th = 0.3;
  MatrixXd A(2, 2), B(2, 1);
  A << std::cos(th), std::sin(th), -std::sin(th), std::cos(th);
  B << 0, 1;
  RiccatiOptions opt;
  opt.check_pbh = false;
  const auto res = SolveDare(A, B, MatrixXd::Zero(2, 2), M1(1.0), opt);
  EXPECT_EQ(res.status, RiccatiStatus::kNoStabilizingSolution);
  EXPECT_FALSE(res.message.empty());
}

TEST(Dare, NonSymmetricWeightIsAnInputError) {
  MatrixXd Q(2, 2);
  Q << 1, 0.5, 0, 1;
  EXPECT_THROW(SolveDare(MatrixXd::Identity(2, 2) * 0.5, MatrixXd::Ones(2, 1), Q, M1(1.0)), spm::InputError);
}

TEST(Care, ScalarSolutionMatchesTheClosedForm) {
  // 2 a p - b^2 p^2 / r + q = 0  =>  p = (a r + sqrt(a^2 r^2 + b^2 q r)) / b^2.
  const double a = 0.7, b = 2.0, q = 3.0, r = 0.5;
  const double p = (a * r + std::sqrt(a * a * r * r + b * b * q * r)) / (b * b);
  const auto res = SolveCare(M1(a), M1(b), M1(q), M1(r));
  ASSERT_TRUE(res.Ok()) << res.message;
  EXPECT_NEAR(res.P(0, 0), p, kSolutionTol * p);
  EXPECT_NEAR(res.K(0, 0), b * p / r, kSolutionTol * b * p / r);
}

TEST(Care, RandomSystemsHaveSmallResidualAndStableClosedLoop) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 2 + trial, m = 1 + trial % 2;
    MatrixXd A(n, n), B(n, m), C(1, n);
    for (auto* M : {&A, &B, &C})
      for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = g(rng);
    const MatrixXd Q = C.transpose() * C + 1e-2 * MatrixXd::Identity(n, n);
    const auto res = SolveCare(A, B, Q, MatrixXd::Identity(m, m));
    ASSERT_TRUE(res.Ok()) << res.message;
    EXPECT_LT(res.residual, kResidualTol) << "trial " << trial;
    for (const auto& z : res.closed_loop_poles) EXPECT_LT(z.real(), 0.0);
  }
}

}  // namespace
}  // namespace spm::design
