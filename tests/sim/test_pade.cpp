// Tests of the Pade delay approximation (spm/sim/pade.h): the poles of the [1/1] and [2/2]
// approximants against their closed forms, and the bad orders.
#include <gtest/gtest.h>

#include <cmath>

#include "spm/sim/errors.h"
#include "spm/sim/pade.h"

namespace spm::sim {
namespace {

// Closed forms and eigenvalues of small, well-conditioned matrices: a few hundred ulps.
constexpr double kTol = 1e-10;

TEST(PadePoles, FirstAndSecondOrderMatchTheirClosedForms) {
  const double tau = 3e-4;
  // [1/1]: (1 - x/2) / (1 + x/2), pole x = -2.
  const auto p1 = PadePoles(tau, 1);
  ASSERT_EQ(p1.size(), 1u);
  EXPECT_NEAR(p1[0].real() * tau, -2.0, kTol);
  EXPECT_NEAR(p1[0].imag(), 0.0, kTol);
  // [2/2]: denominator 1 + x/2 + x^2/12, roots x = -3 +- j sqrt(3).
  const auto p2 = PadePoles(tau, 2);
  ASSERT_EQ(p2.size(), 2u);
  for (const auto& p : p2) {
    EXPECT_NEAR(p.real() * tau, -3.0, kTol);
    EXPECT_NEAR(std::abs(p.imag()) * tau, std::sqrt(3.0), kTol);
  }
  EXPECT_THROW(PadePoles(0.0, 2), InputError);
  EXPECT_THROW(PadePoles(tau, 11), InputError);
}

}  // namespace
}  // namespace spm::sim
