// Modal form round trips, discrete Lyapunov equation and balanced truncation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/ident/balanced_truncation.h"
#include "spm/ident/modal.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "synthetic_model.h"

namespace {

TEST(Modal, ModalFormHasTheSameResponseAndPolesAsTheModel) {
  const auto g = spm::test::TruthDiscrete();
  const auto m = spm::ident::ToModal(g);
  EXPECT_EQ(m.pairs.size(), 5u);
  EXPECT_EQ(m.reals.size(), 2u);
  EXPECT_EQ(m.delay_samples, spm::test::kDelaySamples);
  const Eigen::VectorXd f = spm::sim::LogSpace(10, 12400, 200);
  const Eigen::VectorXcd g_ref = spm::sim::FrequencyResponseSiso(g, 2.0 * std::numbers::pi * f);
  EXPECT_TRUE(spm::test::CompareMatrices(spm::ident::ModalResponse(m, f), g_ref, 1e-9));
  const auto back = spm::ident::FromModal(m);
  EXPECT_TRUE(spm::test::CompareMatrices(spm::sim::FrequencyResponseSiso(back, 2.0 * std::numbers::pi * f), g_ref, 1e-9));
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(m.pairs[i].omega_n_rad_s, 2.0 * std::numbers::pi * spm::test::TruthPairs()[i].freq_hz, 1e-6);
    EXPECT_NEAR(m.pairs[i].zeta, spm::test::TruthPairs()[i].zeta, 1e-9);
  }
}

TEST(BalancedTruncation, LyapunovSolutionSatisfiesTheEquation) {
  const auto g = spm::test::TruthDiscrete();
  const Eigen::MatrixXd P = spm::ident::DiscreteLyapunov(g.A, g.B * g.B.transpose());
  const Eigen::MatrixXd res = P - g.A * P * g.A.transpose() - g.B * g.B.transpose();
  EXPECT_LT(res.norm(), 1e-10 * P.norm());
  Eigen::MatrixXd unstable = Eigen::MatrixXd::Identity(2, 2) * 1.01;
  EXPECT_THROW(spm::ident::DiscreteLyapunov(unstable, Eigen::MatrixXd::Identity(2, 2)), spm::NumericalError);
}

TEST(BalancedTruncation, ErrorStaysBelowTwiceTheSumOfDiscardedHankelSingularValues) {
  const auto g = spm::test::TruthDiscrete();
  const auto r = spm::ident::BalancedTruncation(g, 8);
  EXPECT_EQ(r.reduced.NumStates(), 8);
  const Eigen::VectorXd w = 2.0 * std::numbers::pi * Eigen::VectorXd::LinSpaced(3000, 0.0, 12500.0);
  const double err = (spm::sim::FrequencyResponseSiso(g, w) - spm::sim::FrequencyResponseSiso(r.reduced, w))
                         .cwiseAbs().maxCoeff();
  EXPECT_LE(err, r.error_bound * (1 + 1e-9));
  // Full order: the same system (invariant FRF).
  const auto full = spm::ident::BalancedTruncation(g, 12);
  EXPECT_TRUE(spm::test::CompareMatrices(spm::sim::FrequencyResponseSiso(full.reduced, w),
                                         spm::sim::FrequencyResponseSiso(g, w), 1e-9));
  // The full-order balanced realization has equal diagonal gramians P = Q = diag(sigma) (in
  // discrete time a truncated one is not exactly balanced, so the check is at full order).
  const auto& b = full.reduced;
  const Eigen::MatrixXd P = spm::ident::DiscreteLyapunov(b.A, b.B * b.B.transpose());
  const Eigen::MatrixXd Q = spm::ident::DiscreteLyapunov(b.A.transpose(), b.C.transpose() * b.C);
  const Eigen::MatrixXd S = full.hankel_singular_values.asDiagonal();
  EXPECT_TRUE(spm::test::CompareMatrices(P, S, 1e-8));
  EXPECT_TRUE(spm::test::CompareMatrices(Q, S, 1e-8));
}

TEST(BalancedTruncation, OrderOutOfRangeIsAnInputError) {
  const auto g = spm::test::TruthDiscrete();
  EXPECT_THROW(spm::ident::BalancedTruncation(g, 0), spm::InputError);
  EXPECT_THROW(spm::ident::BalancedTruncation(g, 13), spm::InputError);
}

}  // namespace
