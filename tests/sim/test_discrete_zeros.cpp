// Transmission zeros of sampled models: the sampling zeros of a ZOH-discretized integrator chain
// (Astrom, Hagander & Sternby, "Zeros of sampled systems", Automatica 20(1), 1984: for 1/s^4 the
// discrete zeros are the roots of the Euler-Frobenius polynomial z^3 + 11 z^2 + 11 z + 1, i.e.
// -1 and -5 +- 2 sqrt(6), for every sample time).
#include <gtest/gtest.h>

#include <cmath>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"

namespace spm::sim {
namespace {

// Roots printed to full double precision by the closed form; QZ on a 5 x 5 pencil.
constexpr double kSamplingZeroTol = 1e-7;

TEST(DiscreteZeros, ZohOfFourIntegratorsHasTheEulerFrobeniusSamplingZerosAtAnySampleTime) {
  Zpk chain;
  chain.poles = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
  chain.gain = 1.0;
  const ComplexVector expected = {{-5.0 - 2.0 * std::sqrt(6.0), 0.0}, {-1.0, 0.0}, {-5.0 + 2.0 * std::sqrt(6.0), 0.0}};
  // 1e-3: C B = ts^4 / 24 ~ 4e-14 relative, where a relative-degree test mistakes the first
  // Markov parameter for zero.
  for (double ts : {1e-1, 1e-2, 1e-3}) {
    const StateSpace d = C2dZoh(ZpkToStateSpace(chain), ts);
    ComplexVector zeros;
    ASSERT_NO_THROW(zeros = TransmissionZeros(d)) << "ts = " << ts;
    EXPECT_TRUE(test::CompareComplexSets(zeros, expected, kSamplingZeroTol)) << "ts = " << ts;
  }
}

}  // namespace
}  // namespace spm::sim
