// sim::WindingAboutMinusOne (loop_margins.h) on curves whose turns about -1 are known by
// construction: circles about -1 run k times either way, a circle that misses -1, a half turn.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "spm/sim/errors.h"
#include "spm/sim/loop_margins.h"

namespace {

constexpr double kPi = std::numbers::pi;
// Sum of 200 wrapped angles of exactly known steps: rounding only.
constexpr double kTol = 1e-12;

/// L on a circle of `radius` about `centre`, from angle 0 through `turns` full turns, n points.
Eigen::VectorXcd Circle(std::complex<double> centre, double radius, double turns, int n) {
  Eigen::VectorXcd l(n);
  for (int i = 0; i < n; ++i) l(i) = centre + std::polar(radius, 2.0 * kPi * turns * i / (n - 1));
  return l;
}

TEST(WindingAboutMinusOne, CountsTheTurnsOfACircleAboutMinusOneWithTheirSign) {
  EXPECT_NEAR(spm::sim::WindingAboutMinusOne(Circle(-1.0, 0.5, 1.0, 200)), 1.0, kTol);
  EXPECT_NEAR(spm::sim::WindingAboutMinusOne(Circle(-1.0, 0.5, -2.0, 400)), -2.0, kTol);
  EXPECT_NEAR(spm::sim::WindingAboutMinusOne(Circle(-1.0, 2.0, 0.5, 100)), 0.5, kTol);
}

TEST(WindingAboutMinusOne, IsZeroForACircleThatDoesNotEncloseMinusOne) {
  EXPECT_NEAR(spm::sim::WindingAboutMinusOne(Circle(1.0, 0.5, 1.0, 200)), 0.0, kTol);
}

TEST(WindingAboutMinusOne, RefusesAPointOnMinusOneAndTooFewPoints) {
  EXPECT_THROW(spm::sim::WindingAboutMinusOne(Eigen::VectorXcd::Constant(3, -1.0)), spm::InputError);
  EXPECT_THROW(spm::sim::WindingAboutMinusOne(Eigen::VectorXcd::Constant(1, 0.5)), spm::InputError);
}

}  // namespace
