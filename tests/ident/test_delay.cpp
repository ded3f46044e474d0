// Delay removal e^{+j w ts n_d} and delay estimation from the phase slope.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/ident/delay.h"
#include "spm/sim/errors.h"

namespace {

constexpr double kTs = 4e-5;

// First-order G(z) = b / (z - a) times z^-n_d on a grid (closed form).
spm::ident::FrfData Delayed(int nd, const Eigen::VectorXd& f) {
  spm::ident::FrfData d;
  d.source = "closed form";
  d.freq_hz = f;
  d.response.resize(f.size());
  for (int k = 0; k < f.size(); ++k) {
    const auto z = std::polar(1.0, 2.0 * std::numbers::pi * f(k) * kTs);
    d.response(k) = 0.2 / (z - 0.8) * std::pow(z, -nd);
  }
  return d;
}

TEST(Delay, RemovingTheKnownDelayLeavesTheDelayFreeResponse) {
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(200, 10.0, 12000.0);
  const auto r = spm::ident::RemoveDelay(Delayed(9, f), kTs, 9);
  EXPECT_TRUE(spm::test::CompareMatrices(r.response, Delayed(0, f).response, 1e-13));
  const auto back = spm::ident::AddDelay(r, kTs, 9);
  EXPECT_TRUE(spm::test::CompareMatrices(back.response, Delayed(9, f).response, 1e-13));
}

TEST(Delay, EstimatedDelayOfAFirstOrderLagWithNineSamplesIsNine) {
  // b/(z - a) contributes about one sample of phase slope near Nyquist (model_delay_samples = 1).
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(300, 10.0, 12400.0);
  spm::ident::DelayOptions o;
  o.mode = spm::ident::DelayMode::kEstimate;
  const auto r = spm::ident::HandleDelay(Delayed(9, f), kTs, o);
  EXPECT_TRUE(r.estimated);
  EXPECT_EQ(r.delay_samples, 9) << "slope " << r.fit.slope_samples;
  // d/dtheta of -arg(e^{j theta} - a) = (1 - a cos theta) / (1 + a^2 - 2 a cos theta): 0.61 at
  // theta = pi/2, 0.556 at pi (a = 0.8), so the band [f_max/2, f_max] sees 9 + 0.56..0.61.
  EXPECT_GT(r.fit.slope_samples, 9.0 + 1.0 / 1.8 - 0.01);
  EXPECT_LT(r.fit.slope_samples, 9.0 + 1.0 / 1.64 + 0.01);
}

TEST(Delay, KnownModeRemovesTheGivenDelay) {
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(50, 10.0, 5000.0);
  spm::ident::DelayOptions o;
  o.delay_samples = 4;
  const auto r = spm::ident::HandleDelay(Delayed(4, f), kTs, o);
  EXPECT_FALSE(r.estimated);
  EXPECT_EQ(r.delay_samples, 4);
  EXPECT_TRUE(spm::test::CompareMatrices(r.frf.response, Delayed(0, f).response, 1e-13));
}

TEST(Delay, NegativeDelayAndBadOptionsAreInputErrors) {
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(50, 10.0, 5000.0);
  try {
    spm::ident::RemoveDelay(Delayed(0, f), kTs, -3);
    ADD_FAILURE() << "no InputError";
  } catch (const spm::InputError& e) {
    EXPECT_EQ(e.Where(), "delay_samples");
    EXPECT_EQ(e.Value(), "-3");
  }
  spm::ident::DelayOptions o;
  o.delay_samples = -1;
  EXPECT_THROW(spm::ident::HandleDelay(Delayed(0, f), kTs, o), spm::InputError);
  EXPECT_THROW(spm::ident::RemoveDelay(Delayed(0, f), -kTs, 1), spm::InputError);
  // One point only in the slope band.
  EXPECT_THROW(spm::ident::FitPhaseSlope(Delayed(0, Eigen::VectorXd::LinSpaced(2, 10.0, 100.0)), kTs, 60.0, 0.0),
               spm::InputError);
}

}  // namespace
