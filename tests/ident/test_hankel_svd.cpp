// Partial SVD of Hankel matrices (Golub-Kahan-Lanczos with FFT products) and ERA on it (issue 17,
// target 2), checked against a different algorithm: the full dense SVD (Eigen::BDCSVD) of the
// explicitly formed Hankel matrix, and dense matrix products.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "spm/ident/era.h"
#include "spm/ident/hankel_svd.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "test_plants.h"

namespace {

using spm::ident::EraOptions;
using spm::ident::EraSvd;

constexpr double kTs = 4e-5;
// Issue 17, target 2: singular values within 1e-10 sigma_1 (absolute) of the full SVD, the
// model's FRF within 1e-8 (relative, at every frequency).
constexpr double kSigmaTol = 1e-10;
constexpr double kFrfTol = 1e-8;
// FFT products against dense ones: round-off eps log2(L) sqrt(L) |g| |x| for L = 1024.
constexpr double kProductTol = 1e-12;

// h_0 = D, h_k = C A^(k-1) B of the 12-state lightly damped piezo-like plant (zeta 0.008..0.02),
// plus seeded white noise of `noise` (so that the Hankel matrix has full numerical rank, as
// measured data do).
Eigen::VectorXd PiezoMarkov(int count, double noise) {
  spm::sim::StateSpace g = spm::test::PiezoLikeG1(kTs, 0);
  Eigen::VectorXd h(count);
  h(0) = g.D(0, 0);
  Eigen::VectorXd x = g.B.col(0);
  std::mt19937_64 gen(5);
  std::normal_distribution<double> nd(0.0, noise);
  for (int k = 1; k < count; ++k) {
    h(k) = (g.C * x)(0) + (noise > 0 ? nd(gen) : 0.0);
    x = g.A * x;
  }
  return h;
}

Eigen::MatrixXd DenseHankel(const Eigen::VectorXd& g, int rows, int cols) {
  Eigen::MatrixXd H(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) H(i, j) = g(i + j);
  return H;
}

double MaxRelativeFrfDifference(const spm::sim::StateSpace& a, const spm::sim::StateSpace& b) {
  const Eigen::VectorXd w = 2 * std::numbers::pi * Eigen::VectorXd::LinSpaced(400, 1.0, 0.5 / kTs * 0.999);
  const Eigen::VectorXcd ga = spm::sim::FrequencyResponseSiso(a, w), gb = spm::sim::FrequencyResponseSiso(b, w);
  return ((ga - gb).cwiseAbs().array() / gb.cwiseAbs().array()).maxCoeff();
}

TEST(HankelSvd, FftProductsEqualTheDenseHankelProducts) {
  const Eigen::VectorXd g = PiezoMarkov(600, 1e-4).segment(1, 300 + 200 - 1);
  const Eigen::MatrixXd H = DenseHankel(g, 300, 200);
  const Eigen::MatrixXd X = Eigen::MatrixXd::Random(200, 3), Y = Eigen::MatrixXd::Random(300, 2);
  const Eigen::MatrixXd hx = H * X, hty = H.transpose() * Y;
  EXPECT_LE((spm::ident::HankelTimes(g, 300, 200, X) - hx).norm(), kProductTol * hx.norm());
  EXPECT_LE((spm::ident::HankelTimes(g, 300, 200, Y, true) - hty).norm(), kProductTol * hty.norm());
  EXPECT_THROW(spm::ident::HankelTimes(g, 300, 200, Y), spm::InputError);  // 300 rows for a 200-column H
}

TEST(HankelSvd, LeadingSingularValuesAgreeWithTheFullSvdOnANoisyLightlyDampedPlant) {
  // 12 modes above a noise floor: the leading 41 (the gap criterion's max_order + 1) include 29
  // noise singular values, the hard case for a Krylov method.
  const int r = 500, c = 400, count = 41;
  const Eigen::VectorXd g = PiezoMarkov(r + c + 1, 1e-5).segment(1, r + c - 1);
  const auto p = spm::ident::PartialHankelSvd(g, r, c, count, 1e-12, 400);
  ASSERT_TRUE(p.Ok()) << p.message;
  const Eigen::VectorXd full = Eigen::BDCSVD<Eigen::MatrixXd>(DenseHankel(g, r, c)).singularValues();
  ASSERT_EQ(p.sigma.size(), count);
  EXPECT_LE((p.sigma - full.head(count)).cwiseAbs().maxCoeff(), kSigmaTol * full(0));
  EXPECT_LE(p.max_residual_rel, 1e-12);
  // The vectors are orthonormal and the reported residual is the true one.
  EXPECT_LE((p.U.transpose() * p.U - Eigen::MatrixXd::Identity(count, count)).norm(), 1e-12);
  EXPECT_LE((p.V.transpose() * p.V - Eigen::MatrixXd::Identity(count, count)).norm(), 1e-12);
  const Eigen::MatrixXd res = DenseHankel(g, r, c) * p.V - p.U * p.sigma.asDiagonal();
  EXPECT_LE(res.colwise().norm().maxCoeff(), 1e-12 * full(0));
}

TEST(HankelSvd, TooFewStepsIsReportedAsNotConverged) {
  const Eigen::VectorXd g = PiezoMarkov(801, 1e-5).segment(1, 799);
  const auto p = spm::ident::PartialHankelSvd(g, 400, 400, 30, 1e-12, 30);
  EXPECT_FALSE(p.Ok());
  EXPECT_EQ(p.lanczos_steps, 30);
  EXPECT_GT(p.max_residual_rel, 1e-12);
  EXPECT_NE(p.message.find("not converged in 30 steps"), std::string::npos) << p.message;
}

TEST(HankelSvd, EraOnThePartialSvdGivesTheModelOfTheFullSvd) {
  EraOptions o;
  o.hankel_rows = 450;
  o.hankel_cols = 350;
  o.order = 12;
  const Eigen::VectorXd h = PiezoMarkov(o.hankel_rows + o.hankel_cols + 1, 1e-6);
  EraOptions full = o;
  full.svd = EraSvd::kFull;
  const auto rp = spm::ident::EraFromMarkov(h, kTs, 9, o);  // auto: min(450, 350) >= 400? no: 350
  ASSERT_EQ(rp.svd.method, EraSvd::kFull);
  o.svd = EraSvd::kPartial;
  const auto p = spm::ident::EraFromMarkov(h, kTs, 9, o);
  const auto f = spm::ident::EraFromMarkov(h, kTs, 9, full);
  ASSERT_EQ(p.svd.method, EraSvd::kPartial) << p.svd.note;
  EXPECT_EQ(p.hankel_singular_values.size(), 13);  // order + 1 computed, all of them written
  EXPECT_EQ(f.hankel_singular_values.size(), 350);
  EXPECT_LE((p.hankel_singular_values - f.hankel_singular_values.head(13)).cwiseAbs().maxCoeff(),
            kSigmaTol * f.hankel_singular_values(0));
  EXPECT_LE(p.svd.max_residual_rel, o.partial_svd_tol);
  EXPECT_LE(MaxRelativeFrfDifference(p.g1, f.g1), kFrfTol);
  EXPECT_LE(MaxRelativeFrfDifference(p.g2, f.g2), kFrfTol);
}

TEST(HankelSvd, GapCriterionOnThePartialSvdChoosesTheOrderOfTheFullSvd) {
  // Exact Markov parameters: rank 12, the Lanczos process breaks down after 12 steps and goes on
  // from random vectors (the round-off singular values).
  EraOptions o;
  o.hankel_rows = o.hankel_cols = 400;
  const Eigen::VectorXd h = PiezoMarkov(801, 0.0);
  EraOptions full = o;
  full.svd = EraSvd::kFull;
  const auto p = spm::ident::EraFromMarkov(h, kTs, 0, o);  // auto: 400 x 400 takes the partial SVD
  const auto f = spm::ident::EraFromMarkov(h, kTs, 0, full);
  ASSERT_EQ(p.svd.method, EraSvd::kPartial) << p.svd.note;
  EXPECT_EQ(p.hankel_singular_values.size(), o.max_order + 1);
  EXPECT_EQ(p.order, f.order);
  EXPECT_EQ(p.order, 12) << p.order_reason;
  EXPECT_EQ(p.numerical_rank, f.numerical_rank);
  EXPECT_LE((p.hankel_singular_values - f.hankel_singular_values.head(o.max_order + 1)).cwiseAbs().maxCoeff(),
            kSigmaTol * f.hankel_singular_values(0));
  EXPECT_LE(MaxRelativeFrfDifference(p.g1, f.g1), kFrfTol);
}

TEST(HankelSvd, UnconvergedPartialSvdFallsBackToTheFullSvdAndSaysSo) {
  EraOptions o;
  o.hankel_rows = o.hankel_cols = 60;
  o.order = 12;
  o.svd = EraSvd::kPartial;
  o.partial_svd_tol = 1e-300;  // below round-off: never met
  const auto r = spm::ident::EraFromMarkov(PiezoMarkov(121, 1e-5), kTs, 0, o);
  EXPECT_EQ(r.svd.method, EraSvd::kFull);
  EXPECT_NE(r.svd.note.find("full SVD used"), std::string::npos) << r.svd.note;
  EXPECT_EQ(r.hankel_singular_values.size(), 60);
}

TEST(HankelSvd, PartialSvdWithTheEnergyCriterionIsAnInputError) {
  EraOptions o;
  o.svd = EraSvd::kPartial;
  o.order_criterion = spm::ident::EraOrderCriterion::kEnergy;
  EXPECT_THROW(o.Validate(), spm::InputError);
  o.order = 8;  // a given order needs no criterion
  EXPECT_NO_THROW(o.Validate());
}

}  // namespace
