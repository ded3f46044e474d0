// The identification chain in one call (ident::IdentifyModel): delay removal, ERA, refinement on
// the noise-free FRF of the synthetic 12-state plant, checked against the plant's poles in closed
// form (z = exp(s ts)) and against the data themselves (FRF residual).
#include <gtest/gtest.h>

#include <numbers>

#include "compare_matrices.h"
#include "spm/ident/identify.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "synthetic_model.h"

namespace {

using spm::test::kDelaySamples;
using spm::test::kTs;

// The truth's exact FRF (delay included) on 300 log-spaced frequencies, 10 Hz .. 12 kHz, the grid
// of the swept-sine experiments (Braker & Pao Sec. II-B).
spm::ident::FrfData ExactData() {
  spm::ident::FrfData d;
  d.source = "synthetic exact";
  d.freq_hz = spm::sim::LogSpace(10.0, 12000.0, 300);
  d.response = spm::sim::FrequencyResponseSiso(spm::test::TruthDiscrete(), 2.0 * std::numbers::pi * d.freq_hz);
  return d;
}

spm::ident::IdentificationOptions Steps(bool refine) {
  spm::ident::IdentificationOptions o;
  o.delay.mode = spm::ident::DelayMode::kKnown;
  o.delay.delay_samples = kDelaySamples;
  o.era.order = 12;
  o.era.hankel_rows = o.era.hankel_cols = 200;
  o.refine = refine;
  return o;
}

std::vector<std::complex<double>> PolesOf(const spm::sim::StateSpace& g) {
  const Eigen::VectorXcd e = g.A.eigenvalues();
  return {e.data(), e.data() + e.size()};
}

double MaxRelFrfError(const spm::sim::StateSpace& g2, const spm::ident::FrfData& d) {
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(g2, 2.0 * std::numbers::pi * d.freq_hz);
  return ((g - d.response).cwiseAbs().array() / d.response.cwiseAbs().array()).maxCoeff();
}

// Exact data: ERA's interpolation onto the FFT grid leaves visible errors (up to ~20 % near
// Nyquist on this log grid); the refinement on the measured points removes them down to the
// optimizer's tolerance (1e-10), so the refined model is asked to round-off-like agreement.
constexpr double kRefinedPoleTol = 1e-6;   // |z| ~ 1: absolute = relative
constexpr double kRefinedFrfTol = 1e-6;    // relative, at every measured point

TEST(IdentifyModel, ExactFrfOfAKnownPlantIsIdentifiedBackToItsPolesAndFrequencyResponse) {
  const auto d = ExactData();
  const auto r = spm::ident::IdentifyModel(d, kTs, Steps(true));
  ASSERT_TRUE(r.refined.has_value());
  EXPECT_NE(r.refined->status, spm::ident::RefineStatus::kFailed);
  EXPECT_EQ(r.delay.delay_samples, kDelaySamples);
  EXPECT_EQ(r.era.order, 12);
  EXPECT_EQ(r.g1.NumStates(), 12);
  EXPECT_EQ(r.g2.NumStates(), 12 + kDelaySamples);
  EXPECT_TRUE(spm::test::CompareComplexSets(PolesOf(r.g1), spm::test::TruthPolesZ(), kRefinedPoleTol));
  EXPECT_LE(MaxRelFrfError(r.g2, d), kRefinedFrfTol);
}

TEST(IdentifyModel, WithoutRefinementTheModelIsEras) {
  const auto d = ExactData();
  const auto r = spm::ident::IdentifyModel(d, kTs, Steps(false));
  EXPECT_FALSE(r.refined.has_value());
  EXPECT_TRUE(spm::test::CompareMatrices(r.g1.A, r.era.g1.A, 0.0));
  EXPECT_TRUE(spm::test::CompareMatrices(r.g2.A, r.era.g2.A, 0.0));
  EXPECT_EQ(r.g2.NumStates(), 12 + kDelaySamples);
}

TEST(IdentifyModel, AnEraOrderAboveTheHankelSizeIsAnInputError) {
  auto steps = Steps(false);
  steps.era.hankel_rows = steps.era.hankel_cols = 5;
  EXPECT_THROW(spm::ident::IdentifyModel(ExactData(), kTs, steps), spm::InputError);
}

}  // namespace
