// Tests of spm/sim/conversions.h: ZPK/TF -> state space, poles, transmission zeros, ZPK back,
// DC gain, para-conjugate.
#include "spm/sim/conversions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "compare_matrices.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace {

using spm::InputError;
using spm::sim::Complex;
using spm::sim::ComplexVector;
using spm::sim::StateSpace;
using spm::sim::TransferFunction;
using spm::sim::Zpk;
using spm::test::CompareComplexSets;
using spm::test::CompareMatrices;

// Poles/zeros of well-separated low-order models come out of the eigen solvers to a few eps
// times the condition number; 1e-10 relative leaves two orders of margin.
constexpr double kRootTol = 1e-10;
// FRF of a realization vs the rational function evaluated directly: a few eps per section.
constexpr double kFrfTol = 1e-11;
// DC gains from one LU solve of a well-conditioned 2-4 state A.
constexpr double kDcTol = 1e-12;

Complex EvalZpk(const Zpk& zpk, Complex s) {
  Complex v(zpk.gain, 0.0);
  for (const Complex& z : zpk.zeros) v *= (s - z);
  for (const Complex& p : zpk.poles) v /= (s - p);
  return v;
}

StateSpace Make(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D, double ts = 0.0) {
  StateSpace s;
  s.A = std::move(A); s.B = std::move(B); s.C = std::move(C); s.D = std::move(D); s.ts_s = ts;
  return s;
}

// A mixed model: complex and real zeros, complex and real poles, relative degree 2.
Zpk MixedZpk() {
  Zpk z;
  z.zeros = {{-1.0, 2.0}, {-1.0, -2.0}, {-0.5, 0.0}};
  z.poles = {{-0.1, 5.0}, {-0.1, -5.0}, {-2.0, 0.0}, {-3.0, 0.0}, {-0.2, 1.0}, {-0.2, -1.0}};
  z.gain = 7.5;
  return z;
}

TEST(ZpkToStateSpace, RecoversPolesZerosAndGainOfAMixedModel) {
  const Zpk zpk = MixedZpk();
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  EXPECT_EQ(ss.NumStates(), 6);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(ss), zpk.poles, kRootTol));
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(ss), zpk.zeros, kRootTol));
  const Zpk back = spm::sim::StateSpaceToZpk(ss);
  EXPECT_NEAR(back.gain, zpk.gain, kRootTol * zpk.gain);
  EXPECT_TRUE(CompareComplexSets(back.zeros, zpk.zeros, kRootTol));
}

TEST(ZpkToStateSpace, FirstOrderLagHasPoleAtMinusAAndDcGainKOverA) {
  // 3 / (s + 2): pole -2, DC gain 1.5, strictly proper.
  Zpk zpk;
  zpk.poles = {{-2.0, 0.0}};
  zpk.gain = 3.0;
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(ss), {{-2.0, 0.0}}, kRootTol));
  EXPECT_NEAR(spm::sim::DcGain(ss)(0, 0), 1.5, kDcTol);
  EXPECT_EQ(ss.D(0, 0), 0.0);
}

TEST(ZpkToStateSpace, ComplexZerosOverRealPolesAreRealizedExactly) {
  // (s^2 + 2 s + 5) / ((s + 1)(s + 4)(s + 6)): the zero pair needs two real poles in a section.
  Zpk zpk;
  zpk.zeros = {{-1.0, 2.0}, {-1.0, -2.0}};
  zpk.poles = {{-1.0, 0.0}, {-4.0, 0.0}, {-6.0, 0.0}};
  zpk.gain = 2.0;
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(ss), zpk.poles, kRootTol));
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(ss), zpk.zeros, kRootTol));
  // DC gain: 2 * 5 / 24.
  EXPECT_NEAR(spm::sim::DcGain(ss)(0, 0), 10.0 / 24.0, kDcTol);
}

TEST(ZpkToStateSpace, RepeatedRealPolesAndBiproperSectionsKeepTheFrf) {
  Zpk zpk;
  zpk.zeros = {{-0.3, 0.0}, {2.0, 0.0}, {-4.0, 0.0}};
  zpk.poles = {{-1.0, 0.0}, {-1.0, 0.0}, {-5.0, 0.0}};
  zpk.gain = -1.25;
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e3, 50);
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(ss, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex ref = EvalZpk(zpk, Complex(0.0, w(i)));
    EXPECT_LE(std::abs(g(i) - ref), kFrfTol * std::max(1.0, std::abs(ref))) << "w = " << w(i);
  }
}

TEST(ZpkToStateSpace, RealizationFrfEqualsTheZpkProductAtEveryFrequency) {
  const Zpk zpk = MixedZpk();
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-3, 1e3, 200);
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(ss, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex ref = EvalZpk(zpk, Complex(0.0, w(i)));
    EXPECT_LE(std::abs(g(i) - ref), kFrfTol * std::max(1.0, std::abs(ref))) << "w = " << w(i);
  }
}

TEST(ZpkToStateSpace, StaticGainHasNoStates) {
  Zpk zpk;
  zpk.gain = 4.0;
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  EXPECT_EQ(ss.NumStates(), 0);
  EXPECT_EQ(ss.D(0, 0), 4.0);
}

TEST(ZpkToStateSpace, DiscreteZpkKeepsTheSampleTime) {
  Zpk zpk;
  zpk.poles = {{0.5, 0.0}};
  zpk.gain = 0.5;
  zpk.ts_s = 1e-3;
  const StateSpace ss = spm::sim::ZpkToStateSpace(zpk);
  EXPECT_EQ(ss.ts_s, 1e-3);
  // 0.5 / (1 - 0.5) = 1.
  EXPECT_NEAR(spm::sim::DcGain(ss)(0, 0), 1.0, kDcTol);
}

TEST(ZpkToStateSpace, RejectsImproperUnpairedAndNonFiniteInput) {
  Zpk improper;
  improper.zeros = {{-1.0, 0.0}, {-2.0, 0.0}};
  improper.poles = {{-1.0, 0.0}};
  EXPECT_THROW(spm::sim::ZpkToStateSpace(improper), InputError);
  Zpk unpaired;
  unpaired.poles = {{-1.0, 2.0}, {-3.0, 0.0}};
  EXPECT_THROW(spm::sim::ZpkToStateSpace(unpaired), InputError);
  Zpk nan_pole;
  nan_pole.poles = {{std::nan(""), 0.0}};
  EXPECT_THROW(spm::sim::ZpkToStateSpace(nan_pole), InputError);
  Zpk nan_gain;
  nan_gain.poles = {{-1.0, 0.0}};
  nan_gain.gain = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(spm::sim::ZpkToStateSpace(nan_gain), InputError);
  Zpk bad_ts;
  bad_ts.ts_s = -1.0;
  EXPECT_THROW(spm::sim::ZpkToStateSpace(bad_ts), InputError);
}

TEST(TfToStateSpace, DcGainOfKnownTransferFunctionIsNumOverDenAtZero) {
  // (2 s + 6) / (s^2 + 3 s + 2): DC gain 3, poles -1, -2, zero -3.
  TransferFunction tf;
  tf.num = Eigen::Vector2d(2.0, 6.0);
  tf.den = Eigen::Vector3d(1.0, 3.0, 2.0);
  const StateSpace ss = spm::sim::TfToStateSpace(tf);
  EXPECT_NEAR(spm::sim::DcGain(ss)(0, 0), 3.0, kDcTol);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(ss), {{-1.0, 0.0}, {-2.0, 0.0}}, kRootTol));
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(ss), {{-3.0, 0.0}}, kRootTol));
}

TEST(TfToStateSpace, BiproperScaledTransferFunctionMatchesDirectEvaluation) {
  // (4 s^3 + 0 s^2 + 2 s + 1) / (2 s^3 + 10 s^2 + 1e3 s + 2e3), with a leading zero in num.
  TransferFunction tf;
  tf.num.resize(5);
  tf.num << 0.0, 4.0, 0.0, 2.0, 1.0;
  tf.den.resize(4);
  tf.den << 2.0, 10.0, 1e3, 2e3;
  const StateSpace ss = spm::sim::TfToStateSpace(tf);
  EXPECT_EQ(ss.NumStates(), 3);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e4, 60);
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(ss, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex s(0.0, w(i));
    const Complex num = ((4.0 * s + 0.0) * s + 2.0) * s + 1.0;
    const Complex den = ((2.0 * s + 10.0) * s + 1e3) * s + 2e3;
    EXPECT_LE(std::abs(g(i) - num / den), kFrfTol * std::max(1.0, std::abs(num / den)));
  }
}

TEST(TfToStateSpace, RejectsImproperZeroLeadingDenominatorAndNaN) {
  TransferFunction improper;
  improper.num = Eigen::Vector3d(1.0, 0.0, 1.0);
  improper.den = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THROW(spm::sim::TfToStateSpace(improper), InputError);
  TransferFunction lead0;
  lead0.num = Eigen::VectorXd::Ones(1);
  lead0.den = Eigen::Vector2d(0.0, 1.0);
  EXPECT_THROW(spm::sim::TfToStateSpace(lead0), InputError);
  TransferFunction nan;
  nan.num = Eigen::Vector2d(1.0, std::nan(""));
  nan.den = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THROW(spm::sim::TfToStateSpace(nan), InputError);
  TransferFunction empty;
  empty.den = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THROW(spm::sim::TfToStateSpace(empty), InputError);
}

TEST(Poles, AreTheEigenvaluesOfAUpperTriangularA) {
  Eigen::Matrix3d A;
  A << -1, 2, 3, 0, -4, 5, 0, 0, 2;
  const StateSpace ss = Make(A, Eigen::Vector3d::Ones(), Eigen::RowVector3d::Ones(), Eigen::MatrixXd::Zero(1, 1));
  const ComplexVector p = spm::sim::Poles(ss);
  ASSERT_EQ(p.size(), 3u);
  // Sorted by real part.
  EXPECT_NEAR(p[0].real(), -4.0, kRootTol);
  EXPECT_NEAR(p[1].real(), -1.0, kRootTol);
  EXPECT_NEAR(p[2].real(), 2.0, kRootTol);
}

TEST(Poles, RejectsNaNEntries) {
  StateSpace ss = Make(Eigen::MatrixXd::Constant(1, 1, std::nan("")), Eigen::MatrixXd::Ones(1, 1),
                       Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  EXPECT_THROW(spm::sim::Poles(ss), InputError);
}

TEST(TransmissionZeros, OfTwoByTwoPlantWithCoupledRhpZeroIsAtPlusOne) {
  // G = [1/(s+1) 2/(s+3); 1/(s+1) 1/(s+1)] (minimal, 3 states):
  // det G = (1 - s) / ((s+1)^2 (s+3)) -> one zero at s = 1.
  Eigen::Matrix3d A = Eigen::Vector3d(-1.0, -3.0, -1.0).asDiagonal();
  Eigen::MatrixXd B(3, 2);
  B << 1, 0, 0, 1, 0, 1;
  Eigen::MatrixXd C(2, 3);
  C << 1, 2, 0, 1, 0, 1;
  const StateSpace ss = Make(A, B, C, Eigen::MatrixXd::Zero(2, 2));
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(ss), {{1.0, 0.0}}, kRootTol));
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZerosQz(ss), {{1.0, 0.0}}, kRootTol));
}

TEST(TransmissionZeros, WithInvertibleFeedthroughAreEigenvaluesOfAMinusBDInvC) {
  std::mt19937 rng(7);
  std::normal_distribution<double> N01;
  const int n = 5, m = 2;
  Eigen::MatrixXd A(n, n), B(n, m), C(m, n), D(m, m);
  for (auto* M : {&A, &B, &C, &D}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
  D += 2.0 * Eigen::MatrixXd::Identity(m, m);
  const StateSpace ss = Make(A, B, C, D);
  const Eigen::MatrixXd Z = A - B * D.inverse() * C;
  Eigen::EigenSolver<Eigen::MatrixXd> es(Z);
  ComplexVector ref(es.eigenvalues().data(), es.eigenvalues().data() + n);
  EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZeros(ss), ref, kRootTol));
}

TEST(TransmissionZeros, DeflatedAndQzPathsAgreeOnRandomRelativeDegreeOneSystems) {
  std::mt19937 rng(11);
  std::normal_distribution<double> N01;
  // Random systems: zeros are well conditioned with probability ~1; QZ's finite eigenvalues
  // keep about 1e-10 relative accuracy there.
  constexpr double kPathTol = 1e-8;
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 6, m = 1 + trial % 2;
    Eigen::MatrixXd A(n, n), B(n, m), C(m, n);
    for (auto* M : {&A, &B, &C}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
    const StateSpace ss = Make(A, B, C, Eigen::MatrixXd::Zero(m, m));
    const ComplexVector z1 = spm::sim::TransmissionZeros(ss);
    EXPECT_EQ(z1.size(), static_cast<size_t>(n - m));
    EXPECT_TRUE(CompareComplexSets(spm::sim::TransmissionZerosQz(ss), z1, kPathTol)) << "trial " << trial;
  }
}

TEST(TransmissionZeros, ResidualOfTheRosenbrockPencilVanishesAtEachZero) {
  // For each zero z the pencil [A - zI, B; C, D] is singular: smallest singular value ~ eps.
  const StateSpace ss = spm::sim::ZpkToStateSpace(MixedZpk());
  // Singular value of a 7x7 pencil of norm ~10 at an exact zero: ~1e-15 * 10; 1e-10 relative.
  constexpr double kPencilTol = 1e-10;
  for (const Complex& z : spm::sim::TransmissionZeros(ss)) {
    const int n = ss.NumStates();
    Eigen::MatrixXcd P(n + 1, n + 1);
    P.topLeftCorner(n, n) = ss.A.cast<Complex>() - z * Eigen::MatrixXcd::Identity(n, n);
    P.topRightCorner(n, 1) = ss.B.cast<Complex>();
    P.bottomLeftCorner(1, n) = ss.C.cast<Complex>();
    P(n, n) = ss.D(0, 0);
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(P);
    EXPECT_LE(svd.singularValues()(n), kPencilTol * svd.singularValues()(0)) << "zero " << z;
  }
}

TEST(TransmissionZeros, RejectsNonSquareSystems) {
  const StateSpace ss = Make(-Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(2, 2),
                             Eigen::MatrixXd::Ones(1, 2), Eigen::MatrixXd::Zero(1, 2));
  EXPECT_THROW(spm::sim::TransmissionZeros(ss), InputError);
  EXPECT_THROW(spm::sim::TransmissionZerosQz(ss), InputError);
}

TEST(TransmissionZeros, RejectsSizeMismatchedModels) {
  const StateSpace ss = Make(-Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(3, 1),
                             Eigen::MatrixXd::Ones(1, 2), Eigen::MatrixXd::Zero(1, 1));
  EXPECT_THROW(spm::sim::TransmissionZeros(ss), InputError);
}

TEST(StateSpaceToZpk, OfTfRealizationGivesLeadingCoefficientRatioAsGain) {
  // (6 s + 12) / (2 s^2 + 2 s + 10): gain 3, zero -2, poles -0.5 +- j sqrt(4.75).
  TransferFunction tf;
  tf.num = Eigen::Vector2d(6.0, 12.0);
  tf.den = Eigen::Vector3d(2.0, 2.0, 10.0);
  const Zpk zpk = spm::sim::StateSpaceToZpk(spm::sim::TfToStateSpace(tf));
  EXPECT_NEAR(zpk.gain, 3.0, kRootTol);
  EXPECT_TRUE(CompareComplexSets(zpk.zeros, {{-2.0, 0.0}}, kRootTol));
  const double wd = std::sqrt(4.75);
  EXPECT_TRUE(CompareComplexSets(zpk.poles, {{-0.5, wd}, {-0.5, -wd}}, kRootTol));
}

TEST(StateSpaceToZpk, RejectsMimoModels) {
  const StateSpace ss = Make(-Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(2, 2),
                             Eigen::MatrixXd::Ones(2, 2), Eigen::MatrixXd::Zero(2, 2));
  EXPECT_THROW(spm::sim::StateSpaceToZpk(ss), InputError);
}

TEST(DcGain, OfDiscreteFirstOrderIsBOverOneMinusA) {
  const StateSpace ss = Make(Eigen::MatrixXd::Constant(1, 1, 0.8), Eigen::MatrixXd::Constant(1, 1, 0.4),
                             Eigen::MatrixXd::Constant(1, 1, 1.0), Eigen::MatrixXd::Constant(1, 1, 0.1), 1e-3);
  EXPECT_NEAR(spm::sim::DcGain(ss)(0, 0), 0.1 + 0.4 / 0.2, kDcTol);
}

TEST(DcGain, RejectsIntegratorsAndDiscretePolesAtOne) {
  const StateSpace integ = Make(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1),
                                Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  EXPECT_THROW(spm::sim::DcGain(integ), InputError);
  const StateSpace accum = Make(Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                                Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 1e-3);
  EXPECT_THROW(spm::sim::DcGain(accum), InputError);
}

TEST(ParaConjugate, FrfIsTheConjugateTransposeOnTheImaginaryAxis) {
  // G~(jw) = G^T(-jw) = conj(G(jw))^T for a real model.
  std::mt19937 rng(3);
  std::normal_distribution<double> N01;
  Eigen::MatrixXd A(4, 4), B(4, 2), C(3, 4), D(3, 2);
  for (auto* M : {&A, &B, &C, &D}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
  A -= 3.0 * Eigen::MatrixXd::Identity(4, 4);
  const StateSpace g = Make(A, B, C, D);
  const StateSpace gt = spm::sim::ParaConjugate(g);
  EXPECT_EQ(gt.NumInputs(), 3);
  EXPECT_EQ(gt.NumOutputs(), 2);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e2, 20);
  const auto f = spm::sim::FrequencyResponse(g, w);
  const auto ft = spm::sim::FrequencyResponse(gt, w);
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_TRUE(CompareMatrices(ft[i], Eigen::MatrixXcd(f[i].adjoint()), kFrfTol));
  }
  // Poles mirrored in the imaginary axis.
  ComplexVector mirrored;
  for (const Complex& p : spm::sim::Poles(g)) mirrored.push_back(-p);
  EXPECT_TRUE(CompareComplexSets(spm::sim::Poles(gt), mirrored, kRootTol));
}

TEST(ParaConjugate, RejectsDiscreteModels) {
  const StateSpace ss = Make(Eigen::MatrixXd::Constant(1, 1, 0.5), Eigen::MatrixXd::Ones(1, 1),
                             Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 1e-3);
  EXPECT_THROW(spm::sim::ParaConjugate(ss), InputError);
}

}  // namespace
