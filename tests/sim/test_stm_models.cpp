// The STM piezo models of Zou & Devasia (external reference): x- and y-dynamics, eqs. (26)-(27)
// of /work/shared/papers/000_b26e6b2a000ce9a4.txt (s in rad/ms). Both are nonminimum phase.
#include <gtest/gtest.h>

#include <cmath>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/frequency_response.h"

namespace {

using spm::sim::Complex;
using spm::sim::ComplexVector;
using spm::sim::StateSpace;
using spm::sim::Zpk;
using spm::test::CompareComplexSets;

// Brief requirement: poles and zeros recovered from the ZPK -> SS realization to 1e-9
// relative (the eigenproblems of the 6-state cascade have condition ~10, so ~1e-14 is typical).
constexpr double kPaperRootTol = 1e-9;
// Gain recovered from the first Markov parameter C A B of the cascade: a few eps.
constexpr double kGainTol = 1e-12;
// FRF against the direct ZPK product, relative to |G|: both are a few eps per factor, but
// near the lightly damped resonances |G| varies fast: 1e-10.
constexpr double kFrfTol = 1e-10;

// Zou & Devasia eq. (26): G_x(s) = K_xp prod(s - z_q) / prod(s - p_r), K_xp = 29.28.
// (The paper prints "9.274 +- 41.659" without the i; the pair is complex.)
Zpk StmX() {
  Zpk z;
  z.gain = 29.28;
  z.zeros = {{9.274, 41.659}, {9.274, -41.659}, {-2.484, 30.434}, {-2.484, -30.434}};
  z.poles = {{-0.188, 31.326}, {-0.188, -31.326}, {-0.857, 24.570}, {-0.857, -24.570},
             {-7.263, 0.0}, {-3.198, 0.0}};
  return z;
}

// Zou & Devasia eq. (27): K_yp = 15.26.
Zpk StmY() {
  Zpk z;
  z.gain = 15.26;
  z.zeros = {{-0.7135, 26.6719}, {-0.7135, -26.6719}, {44.8250, 63.1009}, {44.8250, -63.1009}};
  z.poles = {{-0.3722, 25.6469}, {-0.3722, -25.6469}, {-0.2239, 31.3441}, {-0.2239, -31.3441},
             {-8.566, 0.0}, {-3.866, 0.0}};
  return z;
}

Complex EvalZpk(const Zpk& zpk, Complex s) {
  Complex v(zpk.gain, 0.0);
  for (const Complex& z : zpk.zeros) v *= (s - z);
  for (const Complex& p : zpk.poles) v /= (s - p);
  return v;
}

class StmModel : public ::testing::TestWithParam<const char*> {
 protected:
  Zpk Paper() const { return std::string(GetParam()) == "x" ? StmX() : StmY(); }
};

TEST_P(StmModel, RealizationHasThePaperPolesToOneBillionth) {
  const StateSpace ss = spm::sim::ZpkToStateSpace(Paper());
  EXPECT_EQ(ss.NumStates(), 6);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(ss), Paper().poles, kPaperRootTol));
}

TEST_P(StmModel, RealizationHasThePaperZerosToOneBillionth) {
  const StateSpace ss = spm::sim::ZpkToStateSpace(Paper());
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(ss), Paper().zeros, kPaperRootTol));
  // The undeflated QZ path (relative degree 2: index-3 infinite eigenvalues) finds them too.
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZerosQz(ss), Paper().zeros, kPaperRootTol));
}

TEST_P(StmModel, ZpkRoundTripRecoversThePaperGain) {
  const Zpk back = spm::sim::StateSpaceToZpk(spm::sim::ZpkToStateSpace(Paper()));
  EXPECT_NEAR(back.gain, Paper().gain, kGainTol * Paper().gain);
  EXPECT_TRUE(CompareComplexSets(back.poles, Paper().poles, kPaperRootTol));
  EXPECT_TRUE(CompareComplexSets(back.zeros, Paper().zeros, kPaperRootTol));
}

TEST_P(StmModel, IsNonminimumPhaseWithOneRightHalfPlaneZeroPair) {
  int rhp = 0;
  for (const Complex& z : spm::sim::TransmissionZeros(spm::sim::ZpkToStateSpace(Paper()))) rhp += z.real() > 0;
  EXPECT_EQ(rhp, 2);
}

TEST_P(StmModel, DcGainEqualsTheZpkProductAtZero) {
  const Zpk zpk = Paper();
  const double ref = EvalZpk(zpk, Complex(0.0, 0.0)).real();
  EXPECT_NEAR(spm::sim::DcGain(spm::sim::ZpkToStateSpace(zpk))(0, 0), ref, 1e-12 * std::abs(ref));
}

TEST_P(StmModel, FrfEqualsTheZpkProductAcrossTheResonances) {
  const Zpk zpk = Paper();
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  const Eigen::VectorXd w = spm::sim::LogSpace(0.1, 300.0, 2000);  // rad/ms
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(ss, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex ref = EvalZpk(zpk, Complex(0.0, w(i)));
    ASSERT_LE(std::abs(g(i) - ref), kFrfTol * std::abs(ref)) << "w = " << w(i) << " rad/ms";
  }
}

TEST_P(StmModel, ParaConjugateHasMirroredPolesAndZeros) {
  // Zou & Devasia eq. (6) uses G^T(-s): poles and zeros mirrored in the imaginary axis.
  const StateSpace gm = spm::sim::ParaConjugate(spm::sim::ZpkToStateSpace(Paper()));
  ComplexVector mp, mz;
  for (const Complex& p : Paper().poles) mp.push_back(-p);
  for (const Complex& z : Paper().zeros) mz.push_back(-z);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(gm), mp, kPaperRootTol));
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(gm), mz, kPaperRootTol));
}

TEST_P(StmModel, ZeroOrderHoldMapsEachPoleToItsExponential) {
  // ts = 0.01 ms in the model's own time unit (rad/ms): z = e^{p ts}.
  constexpr double kTsMs = 0.01;
  const StateSpace d = spm::sim::C2dZoh(spm::sim::ZpkToStateSpace(Paper()), kTsMs);
  ComplexVector ref;
  for (const Complex& p : Paper().poles) ref.push_back(std::exp(p * kTsMs));
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(d), ref, 1e-12));
}

INSTANTIATE_TEST_SUITE_P(ZouDevasia, StmModel, ::testing::Values("x", "y"),
                         [](const auto& info) { return std::string(info.param) + "_dynamics"; });

}  // namespace
