// Tests of spm/sim/frequency_response.h: Hessenberg FRF, phase unwrapping, margins, crossings.
#include "spm/sim/frequency_response.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "compare_matrices.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"

namespace {

using spm::InputError;
using spm::sim::Complex;
using spm::sim::StateSpace;
using spm::sim::Zpk;
using spm::test::CompareMatrices;

constexpr double kPi = std::numbers::pi;
// Single-frequency closed forms of O(1) magnitude: a few eps.
constexpr double kClosedFormTol = 1e-14;
// Hessenberg solve vs dense LU on the same (sI - A): both backward stable, difference ~
// eps * cond(sI - A) ~ 1e-13 for the random stable 22-state model below.
constexpr double kPathTol = 1e-10;
// Margins: the crossings are bisected to 1e-15 relative, the margins inherit a few eps times
// the slope of |L| or phase; 1e-10 leaves margin for the log/atan evaluation.
constexpr double kMarginTol = 1e-10;

StateSpace Make(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D, double ts = 0.0,
                int delay = 0) {
  StateSpace s;
  s.A = std::move(A); s.B = std::move(B); s.C = std::move(C); s.D = std::move(D);
  s.ts_s = ts; s.input_delay_samples = delay;
  return s;
}

// K / (s (s + 1)(s + 2)) as a cascade.
StateSpace TypeOneLoop(double K) {
  Zpk z;
  z.poles = {{0.0, 0.0}, {-1.0, 0.0}, {-2.0, 0.0}};
  z.gain = K;
  return spm::sim::ZpkToStateSpace(z);
}

TEST(FrequencyResponse, OfFirstOrderLagAtItsCornerIsOneOverOnePlusJ) {
  const StateSpace g = Make(-Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                            Eigen::MatrixXd::Zero(1, 1));
  const Eigen::VectorXcd r = spm::sim::FrequencyResponseSiso(g, Eigen::VectorXd::Ones(1));
  EXPECT_NEAR(std::abs(r(0) - Complex(0.5, -0.5)), 0.0, kClosedFormTol);
  EXPECT_NEAR(std::abs(r(0)), 1.0 / std::sqrt(2.0), kClosedFormTol);
}

TEST(FrequencyResponse, OfDiscreteDelayedLagIncludesTheDelayFactor) {
  // G(z) = z^-2 / (z - 0.5), ts = 1 ms: G(e^{jwT}) = e^{-2jwT} / (e^{jwT} - 0.5).
  const double T = 1e-3;
  const StateSpace g = Make(Eigen::MatrixXd::Constant(1, 1, 0.5), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                            Eigen::MatrixXd::Zero(1, 1), T, 2);
  const Eigen::VectorXd w = spm::sim::LogSpace(1.0, kPi / T, 30);
  const Eigen::VectorXcd r = spm::sim::FrequencyResponseSiso(g, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Complex z = std::polar(1.0, w(i) * T);
    const Complex ref = std::polar(1.0, -2.0 * w(i) * T) / (z - 0.5);
    EXPECT_NEAR(std::abs(r(i) - ref), 0.0, kClosedFormTol) << "w = " << w(i);
  }
}

TEST(FrequencyResponse, HessenbergSolveAgreesWithDenseSolveForTwentyTwoStatesMimo) {
  std::mt19937 rng(21);
  std::normal_distribution<double> N01;
  const int n = 22, m = 3, p = 2;
  Eigen::MatrixXd A(n, n), B(n, m), C(p, n), D(p, m);
  for (auto* M : {&A, &B, &C, &D}) for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = N01(rng);
  A -= 6.0 * Eigen::MatrixXd::Identity(n, n);
  const StateSpace g = Make(A, B, C, D);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e3, 300);
  const auto r = spm::sim::FrequencyResponse(g, w);
  ASSERT_EQ(r.size(), 300u);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Eigen::MatrixXcd sIA = Complex(0.0, w(i)) * Eigen::MatrixXcd::Identity(n, n) - A.cast<Complex>();
    const Eigen::MatrixXcd ref = D.cast<Complex>() + C.cast<Complex>() * sIA.partialPivLu().solve(B.cast<Complex>());
    ASSERT_TRUE(CompareMatrices(r[i], ref, kPathTol)) << "w = " << w(i);
  }
}

TEST(FrequencyResponse, MatchesTheZpkProductOfALightlyDampedModel) {
  // Residual: the realization's FRF equals k prod(jw - z) / prod(jw - p) at every frequency.
  Zpk z;
  z.zeros = {{-0.01, 80.0}, {-0.01, -80.0}, {5.0, 0.0}};
  z.poles = {{-0.02, 50.0}, {-0.02, -50.0}, {-0.05, 120.0}, {-0.05, -120.0}, {-1.0, 0.0}};
  z.gain = 300.0;
  const StateSpace g = spm::sim::ZpkToStateSpace(z);
  const Eigen::VectorXd w = spm::sim::LogSpace(0.1, 1e3, 3000);
  const Eigen::VectorXcd r = spm::sim::FrequencyResponseSiso(g, w);
  // Near a resonance with damping 4e-4 the condition of jw - p is ~1/(zeta w): 1e-9 relative.
  constexpr double kResonanceTol = 1e-9;
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    Complex ref(z.gain, 0.0);
    for (const Complex& q : z.zeros) ref *= Complex(0.0, w(i)) - q;
    for (const Complex& q : z.poles) ref /= Complex(0.0, w(i)) - q;
    ASSERT_LE(std::abs(r(i) - ref), kResonanceTol * std::abs(ref)) << "w = " << w(i);
  }
}

TEST(FrequencyResponse, OfStaticGainIsTheGainAtEveryFrequency) {
  Eigen::MatrixXd K(2, 2);
  K << 1, 2, 3, 4;
  const StateSpace g = Make(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 2), Eigen::MatrixXd(2, 0), K);
  for (const auto& r : spm::sim::FrequencyResponse(g, spm::sim::LogSpace(1.0, 10.0, 3))) {
    EXPECT_TRUE(CompareMatrices(r, Eigen::MatrixXcd(K.cast<Complex>()), 0.0));
  }
}

TEST(FrequencyResponse, RejectsNonFiniteFrequenciesAndInvalidModels) {
  const StateSpace g = Make(-Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                            Eigen::MatrixXd::Zero(1, 1));
  EXPECT_THROW(spm::sim::FrequencyResponse(g, Eigen::VectorXd::Constant(2, std::nan(""))), InputError);
  EXPECT_THROW(spm::sim::FrequencyResponse(g, Eigen::VectorXd::Constant(1, INFINITY)), InputError);
  StateSpace bad = g;
  bad.C.resize(1, 2);
  bad.C.setOnes();
  EXPECT_THROW(spm::sim::FrequencyResponse(bad, Eigen::VectorXd::Ones(1)), InputError);
  StateSpace mimo = Make(-Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 2), Eigen::MatrixXd::Ones(1, 1),
                         Eigen::MatrixXd::Zero(1, 2));
  EXPECT_THROW(spm::sim::FrequencyResponseSiso(mimo, Eigen::VectorXd::Ones(1)), InputError);
}

TEST(UnwrappedPhaseDeg, OfAPureDelayIsLinearInFrequency) {
  // e^{-j w tau} with phase running to -20 turns.
  const double tau = 0.1;
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(2000, 0.0, 1250.0);
  Eigen::VectorXcd r(w.size());
  for (Eigen::Index i = 0; i < w.size(); ++i) r(i) = std::polar(1.0, -w(i) * tau);
  const Eigen::VectorXd ph = spm::sim::UnwrappedPhaseDeg(r);
  const Eigen::VectorXd ref = -w * tau * 180.0 / kPi;
  EXPECT_TRUE(CompareMatrices(ph, ref, 1e-12));
}

TEST(ComputeMargins, OfKOverSTimesSPlusOneTimesSPlusTwoMatchTheClosedForms) {
  // L = K / (s (s+1)(s+2)) with K = sqrt(10): |L(j1)| = K / (1 * sqrt2 * sqrt5) = 1, so the gain
  // crossover is w_c = 1 and PM = 180 - 90 - atan(1) - atan(1/2) deg. Phase crossover where
  // atan w + atan(w/2) = 90 deg, i.e. w^2 / 2 = 1: w_pc = sqrt 2, |L| = K / 6, GM = 20 log10(6/K).
  const double K = std::sqrt(10.0);
  const spm::sim::Margins m = spm::sim::ComputeMargins(TypeOneLoop(K), spm::sim::LogSpace(1e-2, 1e2, 200));
  ASSERT_TRUE(m.gain_crossover_rad && m.phase_margin_deg && m.phase_crossover_rad && m.gain_margin_db);
  EXPECT_NEAR(*m.gain_crossover_rad, 1.0, kMarginTol);
  EXPECT_NEAR(*m.phase_margin_deg, 90.0 - 45.0 - std::atan(0.5) * 180.0 / kPi, kMarginTol);
  EXPECT_NEAR(*m.phase_crossover_rad, std::sqrt(2.0), kMarginTol);
  EXPECT_NEAR(*m.gain_margin_db, 20.0 * std::log10(6.0 / K), kMarginTol);
}

TEST(ComputeMargins, OfFirstOrderLoopHaveNoPhaseCrossover) {
  // L = 10 / (s + 1): |L| = 1 at w = sqrt(99), PM = 180 - atan(sqrt 99); phase never -180.
  const StateSpace L = Make(-Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                            Eigen::MatrixXd::Constant(1, 1, 10.0), Eigen::MatrixXd::Zero(1, 1));
  const spm::sim::Margins m = spm::sim::ComputeMargins(L, spm::sim::LogSpace(1e-2, 1e3, 100));
  ASSERT_TRUE(m.gain_crossover_rad.has_value());
  EXPECT_NEAR(*m.gain_crossover_rad, std::sqrt(99.0), kMarginTol * 10);
  EXPECT_NEAR(*m.phase_margin_deg, 180.0 - std::atan(std::sqrt(99.0)) * 180.0 / kPi, kMarginTol);
  EXPECT_FALSE(m.phase_crossover_rad.has_value());
  EXPECT_FALSE(m.gain_margin_db.has_value());
}

TEST(ComputeMargins, RejectsBadGridsAndMimoLoops) {
  const StateSpace L = TypeOneLoop(1.0);
  EXPECT_THROW(spm::sim::ComputeMargins(L, Eigen::Vector3d(1.0, 3.0, 2.0)), InputError);
  EXPECT_THROW(spm::sim::ComputeMargins(L, Eigen::Vector2d(0.0, 1.0)), InputError);
  EXPECT_THROW(spm::sim::ComputeMargins(L, Eigen::VectorXd::Ones(1)), InputError);
  EXPECT_THROW(spm::sim::ComputeMargins(L, Eigen::Vector2d(1.0, std::nan(""))), InputError);
  const StateSpace mimo = Make(-Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(2, 2),
                               Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Zero(2, 2));
  EXPECT_THROW(spm::sim::ComputeMargins(mimo, Eigen::Vector2d(1.0, 2.0)), InputError);
}

// 1 / (s + a) as a one-state model.
StateSpace Lag(double a) {
  return Make(-a * Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
              Eigen::MatrixXd::Zero(1, 1));
}

TEST(MagnitudeCrossings, OfAFirstOrderLagAtHalfPowerIsItsCorner) {
  // |1 / (jw + 1)| = 1 / sqrt(1 + w^2) = 1 / sqrt(2) at w = 1, and nowhere else.
  const auto w = spm::sim::MagnitudeCrossings(Lag(1.0), spm::sim::LogSpace(1e-3, 1e3, 200), 1.0 / std::sqrt(2.0));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0], 1.0, kMarginTol);
}

TEST(MagnitudeCrossings, OfARatioOfTwoLagsSolveItsClosedForm) {
  // |G / H| with G = 1/(s + 1), H = 1/(s + 10): sqrt((100 + w^2) / (1 + w^2)) = 5 at
  // w^2 = (100 - 25) / (25 - 1) = 75 / 24.
  const StateSpace h = Lag(10.0);
  const auto w = spm::sim::MagnitudeCrossings(Lag(1.0), spm::sim::LogSpace(1e-2, 1e3, 100), 5.0, &h);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0], std::sqrt(75.0 / 24.0), kMarginTol);
  // Below 1 (the ratio falls from 10 to 1): no crossing of 0.5.
  EXPECT_TRUE(spm::sim::MagnitudeCrossings(Lag(1.0), spm::sim::LogSpace(1e-2, 1e3, 100), 0.5, &h).empty());
}

TEST(MagnitudeCrossings, RejectsANonPositiveLevelAndMixedTimeDomains) {
  const Eigen::VectorXd grid = spm::sim::LogSpace(1e-2, 1e2, 10);
  EXPECT_THROW(spm::sim::MagnitudeCrossings(Lag(1.0), grid, 0.0), InputError);
  StateSpace d = Lag(0.5);
  d.ts_s = 1e-3;
  EXPECT_THROW(spm::sim::MagnitudeCrossings(Lag(1.0), grid, 1.0, &d), InputError);
}

TEST(BandwidthRad, OfTwoRealPolesSolvesTheHalfPowerQuartic) {
  // G = 10 / ((s + 1)(s + 10)), G(0) = 1: |G|^2 = 100 / ((1 + w^2)(100 + w^2)) = 1/2 at
  // w^4 + 101 w^2 - 100 = 0, w^2 = (sqrt(101^2 + 400) - 101) / 2.
  Zpk z;
  z.poles = {{-1.0, 0.0}, {-10.0, 0.0}};
  z.gain = 10.0;
  const auto w = spm::sim::BandwidthRad(spm::sim::ZpkToStateSpace(z), spm::sim::LogSpace(1e-3, 1e3, 400));
  ASSERT_TRUE(w.has_value());
  EXPECT_NEAR(*w, std::sqrt((std::sqrt(101.0 * 101.0 + 400.0) - 101.0) / 2.0), kMarginTol);
}

TEST(BandwidthRad, IsEmptyWhenTheGridEndsBeforeTheHalfPowerPoint) {
  // 1/(s + 1) keeps |G| > |G(0)| / sqrt(2) up to w = 1: a grid ending at 0.5 has no crossing.
  EXPECT_FALSE(spm::sim::BandwidthRad(Lag(1.0), spm::sim::LogSpace(1e-3, 0.5, 50)).has_value());
}

TEST(MagnitudeDb, IsTwentyLogTenOfTheModulus) {
  Eigen::VectorXcd g(3);
  g << Complex(10.0, 0.0), Complex(0.0, -0.1), Complex(0.6, 0.8);
  const Eigen::VectorXd db = spm::sim::MagnitudeDb(g);
  ASSERT_EQ(db.size(), 3);
  EXPECT_NEAR(db(0), 20.0, kClosedFormTol);
  EXPECT_NEAR(db(1), -20.0, kClosedFormTol * 20);
  EXPECT_NEAR(db(2), 0.0, kClosedFormTol * 20);
}

TEST(PhaseCrossings, OfTripleLagAreWhereThreeArctangentsReachTheTarget) {
  // 1/(s+1)^3: phase -3 atan w; -90 deg at w = tan 30 deg = 1/sqrt3, -180 deg at w = sqrt3.
  Zpk z;
  z.poles = {{-1.0, 0.0}, {-1.0, 0.0}, {-1.0, 0.0}};
  const StateSpace g = spm::sim::ZpkToStateSpace(z);
  const Eigen::VectorXd w = spm::sim::LogSpace(1e-2, 1e2, 100);
  const std::vector<double> c90 = spm::sim::PhaseCrossings(g, w, -90.0);
  ASSERT_EQ(c90.size(), 1u);
  EXPECT_NEAR(c90[0], 1.0 / std::sqrt(3.0), kMarginTol);
  const std::vector<double> c180 = spm::sim::PhaseCrossings(g, w, -180.0);
  ASSERT_EQ(c180.size(), 1u);
  EXPECT_NEAR(c180[0], std::sqrt(3.0), kMarginTol);
  // The unwrapped phase never reaches -300 deg (limit -270): no crossing.
  EXPECT_TRUE(spm::sim::PhaseCrossings(g, w, -300.0).empty());
}

TEST(PhaseCrossings, OfADiscreteDelayFindEveryTurn) {
  // z^-nd with ts = 1 ms and nd = 10: phase -w ts nd; -180 deg at w = pi / (ts nd).
  const double T = 1e-3;
  const StateSpace g = Make(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1), Eigen::MatrixXd(1, 0),
                            Eigen::MatrixXd::Ones(1, 1), T, 10);
  const std::vector<double> c = spm::sim::PhaseCrossings(g, spm::sim::LogSpace(1.0, 3000.0, 2000), -180.0);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0], kPi / (T * 10), kMarginTol * 1e3);
  EXPECT_THROW(spm::sim::PhaseCrossings(g, Eigen::Vector2d(1.0, 2.0), std::nan("")), InputError);
}

TEST(LogSpace, HasExactEndpointsAndAConstantRatio) {
  const Eigen::VectorXd w = spm::sim::LogSpace(0.1, 1000.0, 5);
  EXPECT_EQ(w(0), 0.1);
  EXPECT_EQ(w(4), 1000.0);
  for (int i = 1; i < 5; ++i) EXPECT_NEAR(w(i) / w(i - 1), 10.0, 1e-13);
}

TEST(LogSpace, RejectsNonPositiveReversedAndTooShortRanges) {
  EXPECT_THROW(spm::sim::LogSpace(0.0, 1.0, 5), InputError);
  EXPECT_THROW(spm::sim::LogSpace(2.0, 1.0, 5), InputError);
  EXPECT_THROW(spm::sim::LogSpace(1.0, 2.0, 1), InputError);
  EXPECT_THROW(spm::sim::LogSpace(1.0, INFINITY, 5), InputError);
}

}  // namespace
