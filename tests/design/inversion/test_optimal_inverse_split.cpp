// Ordered real Schur form, Bartels-Stewart Sylvester solver and the stable/unstable split
// (Zou & Devasia eqs. (17)-(18)).
#include "spm/design/inversion/optimal_inverse_split.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "compare_matrices.h"
#include "spm/design/inversion/optimal_inverse.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using sim::Complex;


// A random matrix with eigenvalues given as real values and complex pairs, mixed in order:
// V diag-blocks V^-1 with a random well-conditioned V.
Eigen::MatrixXd MatrixWithSpectrum(const std::vector<Complex>& spectrum, unsigned seed) {
  const int n = static_cast<int>(spectrum.size());
  Eigen::MatrixXd Lam = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n;) {
    const Complex l = spectrum[i];
    if (l.imag() != 0.0) {
      Lam(i, i) = Lam(i + 1, i + 1) = l.real();
      Lam(i, i + 1) = l.imag();
      Lam(i + 1, i) = -l.imag();
      i += 2;
    } else {
      Lam(i, i) = l.real();
      i += 1;
    }
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd;
  Eigen::MatrixXd V(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) V(i, j) = (i == j ? 3.0 : 0.0) + nd(rng);
  return V * Lam * V.inverse();
}

const std::vector<Complex> kMixed = {{2.0, 5.0}, {2.0, -5.0}, {-1.0, 0.0}, {3.0, 0.0}, {-0.5, 7.0},
                                     {-0.5, -7.0}, {0.3, 1.0}, {0.3, -1.0}, {-4.0, 0.0}, {1.5, 0.0}};

// Rounding of O(n) orthogonal transformations of a matrix of norm ~10: a few hundred eps.
constexpr double kRoundTol = 1e-12;

TEST(OrderedSchur, StableEigenvaluesComeFirstAndTheFactorizationHolds) {
  const Eigen::MatrixXd A = MatrixWithSpectrum(kMixed, 1);
  const OrderedSchur os = StableFirstSchur(A);
  EXPECT_EQ(os.num_selected, 4);  // -1, -0.5 +- 7i, -4
  EXPECT_LT(os.reorder_residual, kRoundTol);
  EXPECT_TRUE(test::CompareMatrices(os.U.transpose() * os.U, Eigen::MatrixXd::Identity(10, 10), kRoundTol));
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j + 1 < i; ++j) EXPECT_EQ(os.T(i, j), 0.0);
  Eigen::EigenSolver<Eigen::MatrixXd> e1(os.T.topLeftCorner(4, 4)), e2(os.T.bottomRightCorner(6, 6));
  for (int i = 0; i < 4; ++i) EXPECT_LT(e1.eigenvalues()(i).real(), 0.0);
  for (int i = 0; i < 6; ++i) EXPECT_GT(e2.eigenvalues()(i).real(), 0.0);
  std::vector<Complex> all;
  for (int i = 0; i < 4; ++i) all.push_back(e1.eigenvalues()(i));
  for (int i = 0; i < 6; ++i) all.push_back(e2.eigenvalues()(i));
  EXPECT_TRUE(test::CompareComplexSets(all, kMixed, 1e-10));
}

TEST(OrderedSchur, EigenvalueOnTheAxisIsRejected) {
  const Eigen::MatrixXd A = MatrixWithSpectrum({{0.0, 2.0}, {0.0, -2.0}, {-1.0, 0.0}}, 2);
  EXPECT_THROW(StableFirstSchur(A), InputError);
}

TEST(Sylvester, BartelsStewartSolutionHasRoundingLevelResidual) {
  const Eigen::MatrixXd A = MatrixWithSpectrum({{-1.0, 3.0}, {-1.0, -3.0}, {-2.0, 0.0}, {-0.1, 0.5}, {-0.1, -0.5}}, 3);
  const Eigen::MatrixXd B = MatrixWithSpectrum({{1.0, 0.0}, {0.5, 4.0}, {0.5, -4.0}, {2.0, 0.0}}, 4);
  std::mt19937 rng(5);
  std::normal_distribution<double> nd;
  Eigen::MatrixXd C(5, 4);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) C(i, j) = nd(rng);
  const Eigen::MatrixXd X = SolveSylvester(A, B, C);
  EXPECT_LT((A * X - X * B - C).norm() / C.norm(), 1e-12);
  // Independent: the Kronecker system (I (x) A - B^T (x) I) vec X = vec C.
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(20, 20);
  for (int j = 0; j < 4; ++j) {
    K.block(j * 5, j * 5, 5, 5) += A;
    for (int k = 0; k < 4; ++k) K.block(k * 5, j * 5, 5, 5).diagonal().array() -= B(j, k);
  }
  const Eigen::VectorXd x = K.fullPivLu().solve(Eigen::Map<const Eigen::VectorXd>(C.data(), 20));
  EXPECT_TRUE(test::CompareMatrices(X, Eigen::Map<const Eigen::MatrixXd>(x.data(), 5, 4), 1e-10));
}

TEST(Sylvester, CommonEigenvalueIsReported) {
  Eigen::MatrixXd A(1, 1), B(1, 1), C(1, 1);
  A << 2.0;
  B << 2.0;
  C << 1.0;
  EXPECT_THROW(SolveSylvester(A, B, C), NumericalError);
}

TEST(Split, StablePlusUnstablePartsEqualTheOptimalInverseOverFrequency) {
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  const OptimalInverse inv = DesignOptimalInverse(g, ZouDevasiaWeights(WeightOptions{}), 1.0 / 400.0);
  const StableUnstableSplit sp = SplitStableUnstable(inv.g_opt);
  EXPECT_EQ(sp.stable.NumStates(), 8);
  EXPECT_EQ(sp.unstable.NumStates(), 8);
  for (const auto& p : sim::Poles(sp.stable)) EXPECT_LT(p.real(), 0.0);
  for (const auto& p : sim::Poles(sp.unstable)) EXPECT_GT(p.real(), 0.0);
  EXPECT_TRUE(test::CompareComplexSets(
      [&] {
        auto a = sim::Poles(sp.stable);
        auto b = sim::Poles(sp.unstable);
        a.insert(a.end(), b.begin(), b.end());
        return a;
      }(),
      inv.poles, 1e-10));
  EXPECT_EQ(sp.unstable.D(0, 0), 0.0);
  const double res = SplitResidual(inv.g_opt, sp, sim::LogSpace(1e-3, 1e4, 400));
  std::cout << "[ diag ] split residual " << res << " sylvester residual " << sp.sylvester_residual
            << " reorder residual " << sp.reorder_residual << "\n";
  EXPECT_LT(res, 1e-9);
  EXPECT_LT(sp.sylvester_residual, 1e-12);
  EXPECT_LT(sp.reorder_residual, 1e-12);
}

}  // namespace
}  // namespace spm::design
