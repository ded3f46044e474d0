// Tests of spm/sim/observability.h: the PBH test of (A, C) on models whose unobservable modes are
// known by construction (a zero entry of C on a diagonal or triangular A), invariance under a
// change of coordinates, repeated eigenvalues and the argument checks.
#include "spm/sim/observability.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"

namespace {

using spm::InputError;
using spm::sim::Complex;
using spm::sim::UncontrollableModes;
using spm::sim::UnobservableModes;

// Eigenvalues of the 2-4 state test matrices (well separated or exactly repeated) come out of
// Eigen's EigenSolver to a few eps; 1e-12 leaves margin.
constexpr double kEigTol = 1e-12;

TEST(UnobservableModes, AnObservableDiagonalPairHasNone) {
  const Eigen::MatrixXd A = Eigen::Vector3d(0.9, 0.5, -0.3).asDiagonal();
  const Eigen::MatrixXd C = Eigen::RowVector3d(1.0, 2.0, -1.0);
  EXPECT_TRUE(UnobservableModes(A, C).empty());
}

TEST(UnobservableModes, AStateThatCDoesNotReadIsTheUnobservableMode) {
  const Eigen::MatrixXd A = Eigen::Vector3d(0.9, 0.5, -1.0).asDiagonal();
  const Eigen::MatrixXd C = Eigen::RowVector3d(1.0, 0.0, 1.0);
  const auto modes = UnobservableModes(A, C);
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_NEAR(std::abs(modes[0].lambda - Complex(0.5, 0.0)), 0.0, kEigTol);
  EXPECT_LE(modes[0].sigma_min, 1e-10);
}

TEST(UnobservableModes, ModesOnAndOutsideTheUnitCircleAreFoundLargestFirst) {
  const Eigen::MatrixXd A = Eigen::Vector4d(1.2, 0.5, -1.0, 0.3).asDiagonal();
  const Eigen::MatrixXd C = Eigen::RowVector4d(0.0, 1.0, 0.0, 1.0);
  const auto modes = UnobservableModes(A, C);
  ASSERT_EQ(modes.size(), 2u);
  EXPECT_NEAR(std::abs(modes[0].lambda - Complex(1.2, 0.0)), 0.0, kEigTol);
  EXPECT_NEAR(std::abs(modes[1].lambda - Complex(-1.0, 0.0)), 0.0, kEigTol);
}

TEST(UnobservableModes, TheRightEigenvectorDecidesInANonNormalMatrix) {
  // A = [0.9 1; 0 0.5]: the eigenvector of 0.9 is e_1. C = [0 1] does not see it (the
  // observability matrix [0 1; 0 0.5] has rank 1); C = [1 0] sees both modes.
  Eigen::Matrix2d A;
  A << 0.9, 1.0, 0.0, 0.5;
  const auto hidden = UnobservableModes(A, Eigen::RowVector2d(0.0, 1.0));
  ASSERT_EQ(hidden.size(), 1u);
  EXPECT_NEAR(std::abs(hidden[0].lambda - Complex(0.9, 0.0)), 0.0, kEigTol);
  EXPECT_TRUE(UnobservableModes(A, Eigen::RowVector2d(1.0, 0.0)).empty());
}

TEST(UnobservableModes, AComplexPairIsReportedOnceAndSurvivesAChangeOfCoordinates) {
  // Block diagonal: a pair 0.8 e^{+-j 0.5} that C does not read, a real mode at 0.4 it does.
  const double r = 0.8, w = 0.5;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  A.topLeftCorner<2, 2>() << r * std::cos(w), r * std::sin(w), -r * std::sin(w), r * std::cos(w);
  A(2, 2) = 0.4;
  const Eigen::RowVector3d C(0.0, 0.0, 1.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  Eigen::Matrix3d T;
  for (int i = 0; i < 9; ++i) T(i / 3, i % 3) = normal(rng);
  T += 3.0 * Eigen::Matrix3d::Identity();  // well conditioned
  const Eigen::Matrix3d Ti = T.inverse();
  for (const auto& [a, c] : {std::pair<Eigen::MatrixXd, Eigen::MatrixXd>{A, C},
                             std::pair<Eigen::MatrixXd, Eigen::MatrixXd>{T * A * Ti, C * Ti}}) {
    const auto modes = UnobservableModes(a, c);
    ASSERT_EQ(modes.size(), 1u);
    EXPECT_NEAR(std::abs(modes[0].lambda - std::polar(r, w)), 0.0, 1e-10);
  }
}

TEST(UnobservableModes, ARepeatedEigenvalueWithTwoBlocksIsUnobservableThroughOneOutput) {
  // diag(0.5, 0.5): a two-dimensional eigenspace, one output cannot see all of it.
  const Eigen::MatrixXd A = 0.5 * Eigen::Matrix2d::Identity();
  EXPECT_FALSE(UnobservableModes(A, Eigen::RowVector2d(1.0, 1.0)).empty());
}

TEST(UnobservableModes, AMinimalCascadeRealizationIsObservable) {
  // ZpkToStateSpace realizes a ZPK model minimally (no zero on a pole).
  spm::sim::Zpk zpk;
  zpk.poles = {{-1.0, 10.0}, {-1.0, -10.0}, {-3.0, 0.0}, {-50.0, 0.0}};
  zpk.zeros = {{-2.0, 20.0}, {-2.0, -20.0}};
  zpk.gain = 7.0;
  const auto sys = spm::sim::ZpkToStateSpace(zpk);
  EXPECT_TRUE(UnobservableModes(sys.A, sys.C).empty());
}

// An upper-triangular A whose last state B does not drive and that no other state feeds: the
// eigenvalue 0.5 of that state is the uncontrollable mode (the PBH test on [A - lambda I, B]).
TEST(UncontrollableModes, AStateThatBDoesNotDriveIsTheUncontrollableMode) {
  Eigen::MatrixXd A(3, 3);
  A << 0.9, 0.2, 0.1,
       0.0, -0.4, 0.3,
       0.0, 0.0, 0.5;
  const Eigen::MatrixXd B = Eigen::Vector3d(1.0, 1.0, 0.0);
  const auto modes = UncontrollableModes(A, B);
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_NEAR(std::abs(modes[0].lambda - Complex(0.5, 0.0)), 0.0, kEigTol);
  const Eigen::MatrixXd B_all = Eigen::Vector3d(1.0, 1.0, 1.0);
  EXPECT_TRUE(UncontrollableModes(A, B_all).empty());
  EXPECT_THROW(UncontrollableModes(A, Eigen::MatrixXd::Ones(2, 1)), InputError);
}

TEST(UnobservableModes, BadArgumentsAreInputErrors) {
  const Eigen::MatrixXd A = Eigen::Matrix2d::Identity();
  EXPECT_THROW(UnobservableModes(A, Eigen::RowVector3d(1.0, 0.0, 0.0)), InputError);
  EXPECT_THROW(UnobservableModes(A, Eigen::RowVector2d(NAN, 0.0)), InputError);
  EXPECT_THROW(UnobservableModes(A, Eigen::RowVector2d(1.0, 0.0), 0.0), InputError);
  EXPECT_TRUE(UnobservableModes(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(1, 0)).empty());
}

}  // namespace
