// Tests of spm/sim/modal_response.h: the modal frequency response against partial fractions in
// closed form and against the Hessenberg path (FrequencyResponseSiso, a different algorithm),
// its error estimate against the actual error, and the refusal of a nearly defective A.
#include "spm/sim/modal_response.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace {

using spm::InputError;
using spm::sim::Complex;
using spm::sim::StateSpace;

constexpr double kPi = std::numbers::pi;
// Partial fractions of O(1) magnitude with well-separated poles: a few eps times kappa(V) ~ 10.
constexpr double kClosedFormTol = 1e-13;
// Modal vs Hessenberg: both backward stable; the difference ~ eps kappa(V) times the
// cancellation of the terms, ~1e-13 for the random stable models below (the brief's 1e-10).
constexpr double kPathTol = 1e-10;

StateSpace Diagonal2(double ts) {
  // x1' = -1 x1 + u, x2' = -3 x2 + 2 u, y = x1 + 0.5 x2 + 0.25 u: G = 0.25 + 1/(s+1) + 1/(s+3).
  StateSpace s;
  s.A = Eigen::Vector2d(-1.0, -3.0).asDiagonal();
  s.B = Eigen::Vector2d(1.0, 2.0);
  s.C = Eigen::RowVector2d(1.0, 0.5);
  s.D = Eigen::MatrixXd::Constant(1, 1, 0.25);
  s.ts_s = ts;
  return s;
}

TEST(ModalFrequencyResponse, EqualsThePartialFractionsOfADiagonalModel) {
  const StateSpace s = Diagonal2(0.0);
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(50, 0.0, 20.0);
  const auto m = spm::sim::MakeModalSiso(s);
  ASSERT_TRUE(m.Ok()) << m.message;
  const auto r = spm::sim::ModalFrequencyResponse(m.model, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex jw(0.0, w(i));
    const Complex g = 0.25 + 1.0 / (jw + 1.0) + 1.0 / (jw + 3.0);
    EXPECT_LT(std::abs(r.response(i) - g), kClosedFormTol * std::abs(g)) << w(i);
  }
  EXPECT_LT(r.max_rel_error, 1e-12);
}

TEST(ModalFrequencyResponse, OfADiscreteModelWithInputDelayIsTheClosedFormTimesTheDelay) {
  StateSpace s = Diagonal2(0.01);
  s.A = Eigen::Vector2d(0.5, -0.2).asDiagonal();
  s.input_delay_samples = 3;
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(40, 0.0, kPi / 0.01);
  const auto m = spm::sim::MakeModalSiso(s);
  ASSERT_TRUE(m.Ok());
  const auto r = spm::sim::ModalFrequencyResponse(m.model, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex z = std::polar(1.0, w(i) * 0.01);
    const Complex g = (0.25 + 1.0 / (z - 0.5) + 1.0 / (z + 0.2)) * std::pow(z, -3);
    EXPECT_LT(std::abs(r.response(i) - g), kClosedFormTol * std::abs(g)) << w(i);
  }
}

TEST(ModalFrequencyResponse, MatchesTheHessenbergPathOnRandomStableModelsWithinItsEstimate) {
  std::mt19937 rng(17);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 14;
    StateSpace s;
    s.A = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return nd(rng); });
    const double rho = s.A.eigenvalues().cwiseAbs().maxCoeff();
    s.A *= 0.95 / rho;  // a stable discrete model
    s.B = Eigen::MatrixXd::NullaryExpr(n, 1, [&] { return nd(rng); });
    s.C = Eigen::MatrixXd::NullaryExpr(1, n, [&] { return nd(rng); });
    s.D = Eigen::MatrixXd::Constant(1, 1, 0.1);
    s.ts_s = 1e-4;
    const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(500, 0.0, kPi / s.ts_s);
    const auto m = spm::sim::MakeModalSiso(s);
    ASSERT_TRUE(m.Ok()) << m.message;
    const auto r = spm::sim::ModalFrequencyResponse(m.model, w);
    const Eigen::VectorXcd h = spm::sim::FrequencyResponseSiso(s, w);
    double worst = 0.0;
    for (Eigen::Index i = 0; i < w.size(); ++i) worst = std::max(worst, std::abs(r.response(i) - h(i)) / std::abs(h(i)));
    EXPECT_LT(worst, kPathTol) << trial;
    // The estimate covers the actual difference (the Hessenberg path's own error is smaller).
    EXPECT_LE(worst, r.max_rel_error) << trial;
  }
}

TEST(MakeModalSiso, RefusesANearlyDefectiveMatrix) {
  // A Jordan block perturbed by 1e-20: eigenvalues 0.5 +- 1e-10, eigenvectors nearly parallel
  // (kappa(V) ~ 1e10, or infinite where the eigensolver returns one eigenvector twice).
  StateSpace s;
  s.A.resize(2, 2);
  s.A << 0.5, 1.0, 1e-20, 0.5;
  s.B = Eigen::Vector2d(0.0, 1.0);
  s.C = Eigen::RowVector2d(1.0, 0.0);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.ts_s = 1.0;
  const auto m = spm::sim::MakeModalSiso(s, 1e8);
  EXPECT_EQ(m.status, spm::sim::ModalStatus::kIllConditioned);
  EXPECT_FALSE(m.model.eigvec_condition <= 1e8);
  EXPECT_NE(m.message.find("condition"), std::string::npos);
}

TEST(MakeModalSiso, RejectsAMimoModelAndANonFiniteFrequency) {
  StateSpace s = Diagonal2(0.0);
  s.C = Eigen::MatrixXd::Identity(2, 2);
  s.D = Eigen::MatrixXd::Zero(2, 1);
  EXPECT_THROW(spm::sim::MakeModalSiso(s), InputError);
  const auto m = spm::sim::MakeModalSiso(Diagonal2(0.0));
  EXPECT_THROW(spm::sim::ModalFrequencyResponse(m.model, Eigen::VectorXd::Constant(1, NAN)), InputError);
}

}  // namespace
