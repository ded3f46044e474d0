// Tests of the RC analysis of Aridogan, Shan & Leang section 3 (spm/design/repetitive/rc_analysis.h):
// S_rc (eq. (4)), the +-90 deg crossover (eq. (10), Fig. 8), the k_rc bounds (eqs. (9), (12)),
// the small-gain margin (5) and the exact stability by the argument principle.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "compare_matrices.h"
#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "test_plants.h"

namespace spm::design {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = std::numbers::pi;
constexpr double kTs = 1e-4;


sim::StateSpace StandInT() { return PidLoopStateSpace(test::RcStandInPlant(), PidOptions{}); }

// A static T (no states) or T = t0 / z as discrete models.
sim::StateSpace StaticT(double t0) { return sim::StaticGain(Eigen::MatrixXd::Constant(1, 1, t0), kTs); }
sim::StateSpace DelayT(double t0) {
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Zero(1, 1);
  g.B = Eigen::MatrixXd::Constant(1, 1, 1.0);
  g.C = Eigen::MatrixXd::Constant(1, 1, t0);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = kTs;
  return g;
}

RcParameters Params(double krc, int m1, int m2, double fc, int N) {
  RcOptions o;
  o.krc = krc;
  o.m1 = m1;
  o.m2 = m2;
  o.q_cutoff_hz = fc;
  return MakeRcParameters(o, N, kTs);
}

double DenseSpectralRadius(const Eigen::MatrixXd& A, int* outside) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  *outside = 0;
  double rho = 0.0;
  for (int i = 0; i < ev.size(); ++i) {
    rho = std::max(rho, std::abs(ev(i)));
    if (std::abs(ev(i)) > 1.0) ++*outside;
  }
  return rho;
}

// Structured vs dense spectral radius: the dense eigenvalues of the clustered poles (N of them
// near one circle, nonnormal shift structure) carry errors of order 1e-12..1e-10; the
// structured result is Newton-refined to ~1e-15.
constexpr double kRadiusTol = 1e-9;

TEST(RcSensitivity, Eq4EqualsTheFrequencyResponseOfTheStateSpaceLoopFromRToE) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  RcOptions o;
  o.krc = 0.5;
  o.m1 = 4;
  o.m2 = 3;
  o.q_cutoff_hz = 400.0;
  const int N = 50;
  const RcParameters rc = MakeRcParameters(o, N, kTs);
  const sim::StateSpace cl = RcLoopStateSpace(plant, pid, o, N);  // r -> y
  Eigen::VectorXd w(6);
  w << 2 * kPi * 13.0, 2 * kPi * 111.0, 2 * kPi * 333.0, 2 * kPi * 1017.0, 2 * kPi * 2900.0, 2 * kPi * 4800.0;
  const Eigen::VectorXcd s_rc = RcSensitivity(PidLoopStateSpace(plant, pid), rc, w);
  const Eigen::VectorXcd ref = Eigen::VectorXcd::Ones(w.size()) - sim::FrequencyResponseSiso(cl, w);
  for (int i = 0; i < w.size(); ++i) {
    EXPECT_LT(std::abs(s_rc(i) - ref(i)), 1e-9 * std::max(1.0, std::abs(ref(i)))) << i;
  }
  // At the fundamental of the scan rate S_rc is smaller than S (internal model, limited by Q).
  Eigen::VectorXd wh(1);
  wh << 2 * kPi / (N * kTs);
  const Complex s = 1.0 - sim::FrequencyResponseSiso(PidLoopStateSpace(plant, pid), wh)(0);
  EXPECT_LT(std::abs(RcSensitivity(PidLoopStateSpace(plant, pid), rc, wh)(0)), 0.5 * std::abs(s));
}

TEST(LeadPhaseCrossover, WithoutLeadAgreesWithLibsimPhaseCrossings) {
  const sim::StateSpace T = StandInT();
  const Eigen::VectorXd w = sim::LogSpace(2 * kPi * 1.0, kPi / kTs * 0.999, 4000);
  const PhaseCrossover pc = LeadPhaseCrossover(T, 0, w);
  ASSERT_TRUE(pc.freq_hz.has_value());
  EXPECT_EQ(pc.boundary_deg, -90.0);
  const std::vector<double> ref = sim::PhaseCrossings(T, w, -90.0);
  ASSERT_FALSE(ref.empty());
  EXPECT_NEAR(*pc.freq_hz, ref[0] / (2 * kPi), 1e-8 * *pc.freq_hz);
}

TEST(LeadPhaseCrossover, PureDelayHasTheClosedFormCrossover) {
  // T = 0.5 / z: theta_T + theta_2 = (m2 - 1) w T_s, |.| = 90 deg at f = 1 / (4 |m2 - 1| T_s).
  const sim::StateSpace T = DelayT(0.5);
  const Eigen::VectorXd w = NyquistGrid(kTs, 2001);
  const auto v = CrossoverVsM2(T, 4, w);
  ASSERT_EQ(v.size(), 5u);
  ASSERT_TRUE(v[0].freq_hz.has_value());
  EXPECT_NEAR(*v[0].freq_hz, 2500.0, 1e-7);
  EXPECT_EQ(v[0].boundary_deg, -90.0);
  EXPECT_FALSE(v[1].freq_hz.has_value());  // zero phase everywhere
  EXPECT_NEAR(*v[2].freq_hz, 2500.0, 1e-7);
  EXPECT_EQ(v[2].boundary_deg, 90.0);
  EXPECT_NEAR(*v[3].freq_hz, 1250.0, 1e-7);
  EXPECT_NEAR(*v[4].freq_hz, 2500.0 / 3.0, 1e-7);
}

TEST(LeadPhaseCrossover, LeadRaisesTheCrossoverOfTheStandInLoop) {
  // Fig. 8: adding z^m2 raises the +-90 deg crossover (up to a maximum).
  const sim::StateSpace T = StandInT();
  const Eigen::VectorXd w = NyquistGrid(kTs, 4001).tail(4000);
  const auto v = CrossoverVsM2(T, 3, w);
  ASSERT_TRUE(v[0].freq_hz && v[1].freq_hz);
  EXPECT_GT(*v[1].freq_hz, *v[0].freq_hz);
}

TEST(KrcBound, Eq9IsExactlyTheEdgeOfCondition7OnItsBand) {
  // (9) and (10) <=> |1 - k A e^{j phi}| < 1: the margin without Q changes sign at k_max.
  const sim::StateSpace T = StandInT();
  const PhaseCrossover pc = LeadPhaseCrossover(T, 0, NyquistGrid(kTs, 4001).tail(4000));
  ASSERT_TRUE(pc.freq_hz);
  // Band below the crossover (the paper imposes (9) there).
  Eigen::VectorXd band = Eigen::VectorXd::LinSpaced(2000, 2 * kPi * 1.0, 2 * kPi * 0.95 * *pc.freq_hz);
  const KrcBound b = KrcBoundEq9(T, 0, band);
  ASSERT_TRUE(b.satisfiable);
  RcParameters rc = Params(b.krc_max * (1.0 - 1e-6), 0, 0, 250.0, 400);
  EXPECT_GT(SmallGainMarginOver(T, rc, band, false).min_margin, 0.0);
  rc.krc = b.krc_max * (1.0 + 1e-6);
  EXPECT_LT(SmallGainMarginOver(T, rc, band, false).min_margin, 0.0);
  // Eq. (12): the bound divided by (1 + gamma).
  const KrcBound b12 = KrcBoundEq9(T, 0, band, 0.25);
  EXPECT_NEAR(b12.krc_max, b.krc_max / 1.25, 1e-14 * b.krc_max);
  // Over the whole Nyquist band (10) fails above the crossover: no positive gain.
  EXPECT_FALSE(KrcBoundEq9(T, 0, NyquistGrid(kTs, 2001)).satisfiable);
}

TEST(KrcBound, SmallGainBoundWithQIsTheEdgeOfTheMarginAndAtLeastEq9) {
  const sim::StateSpace T = StandInT();
  const Eigen::VectorXd w = NyquistGrid(kTs, 4001);
  for (int m2 : {0, 3}) {
    RcParameters rc = Params(1.0, 0, m2, 250.0, 400);
    const KrcBound b = KrcBoundSmallGain(T, rc, w);
    ASSERT_TRUE(b.satisfiable) << m2;
    rc.krc = b.krc_max * (1.0 - 1e-6);
    EXPECT_GT(SmallGainMarginOver(T, rc, w).min_margin, 0.0) << m2;
    rc.krc = b.krc_max * (1.0 + 1e-6);
    EXPECT_LT(SmallGainMarginOver(T, rc, w).min_margin, 0.0) << m2;
    // Where (10) holds, k_+ >= 2 cos(phi) / A: the bound with Q is at least eq. (9)'s on any band.
    const PhaseCrossover pc = LeadPhaseCrossover(T, m2, w.tail(4000));
    ASSERT_TRUE(pc.freq_hz);
    const Eigen::VectorXd band = Eigen::VectorXd::LinSpaced(500, 1.0, 2 * kPi * 0.9 * *pc.freq_hz);
    EXPECT_GE(KrcBoundSmallGain(T, rc, band).krc_max, KrcBoundEq9(T, m2, band).krc_max) << m2;
  }
}

TEST(ExactStability, StructuredSpectralRadiusEqualsDenseEigenvaluesForSmallN) {
  const sim::StateSpace plant = test::RcStandInPlant();
  const PidOptions pid;
  const sim::StateSpace T = PidLoopStateSpace(plant, pid);
  struct Case {
    double krc;
    int m1, m2;
    double fc;
    int N;
  };
  const Case cases[] = {{0.4, 0, 0, 250.0, 20},  {1.1, 6, 7, 2000.0, 50}, {0.4, 6, 0, 250.0, 50},
                        {1.5, 0, 0, 4000.0, 20}, {3.0, 2, 1, 1000.0, 50}, {0.8, 10, 9, 3000.0, 50}};
  for (const Case& c : cases) {
    RcOptions o;
    o.krc = c.krc;
    o.m1 = c.m1;
    o.m2 = c.m2;
    o.q_cutoff_hz = c.fc;
    const sim::StateSpace cl = RcLoopStateSpace(plant, pid, o, c.N);
    int dense_out = 0;
    const double dense = DenseSpectralRadius(cl.A, &dense_out);
    const RcStability s = ExactStability(T, MakeRcParameters(o, c.N, kTs));
    EXPECT_EQ(s.order, cl.NumStates());
    EXPECT_TRUE(s.decided);
    EXPECT_TRUE(s.newton_converged) << c.krc << " " << c.N;
    EXPECT_NEAR(s.spectral_radius, dense, kRadiusTol * dense) << "krc " << c.krc << " N " << c.N;
    EXPECT_EQ(s.unstable_poles, dense_out) << "krc " << c.krc << " N " << c.N;
    EXPECT_EQ(s.stable, dense < 1.0);
    EXPECT_LE(s.radius_lo, dense * (1 + kRadiusTol));
    EXPECT_GE(s.radius_hi, dense * (1 - kRadiusTol));
  }
}

TEST(ExactStability, UnitPlantAndUnitControllerHaveTheClosedFormRadius) {
  // Plant = 1, G_c = 1: T = 1/2; Q = 1/z (a = 1, b = 0, allowed by eq. (15)); m2 = 0:
  // z^(D+1) = 1 - k/2, so every pole has modulus |1 - k/2|^(1/(D+1)) (D + 1 poles on one circle),
  // stable iff 0 < k < 4.
  RcParameters rc;
  rc.q = QFilter{1.0, 0.0, kTs, 0.0};
  const std::pair<double, int> cases[] = {{0.4, 2000}, {1.0, 500}, {3.9, 500}, {5.0, 2000}, {8.0, 200}};
  for (const auto& [k, N] : cases) {
    rc.samples_per_period = N;
    rc.krc = k;
    const RcStability s = ExactStability(StaticT(0.5), rc);
    const double rho = std::pow(std::abs(1.0 - 0.5 * k), 1.0 / (N + 1));
    EXPECT_NEAR(s.spectral_radius, rho, 1e-13) << k;
    EXPECT_EQ(s.stable, k < 4.0) << k;
    EXPECT_EQ(s.unstable_poles, k < 4.0 ? 0 : N + 1) << k;
    EXPECT_EQ(s.order, N + 1);
  }
  // T = 0.5 / z with m2 = 1: z (z^(D+1) - (1 - k/2)) = 0, the same circle plus a pole at 0.
  const int N = 1000;
  rc.samples_per_period = N;
  rc.m2 = 1;
  rc.krc = 0.4;
  const RcStability s = ExactStability(DelayT(0.5), rc);
  EXPECT_EQ(s.order, N + 2);
  EXPECT_NEAR(s.spectral_radius, std::pow(0.8, 1.0 / (N + 1)), 1e-13);
  // k = 2 cancels the generator: z^D (z - p) = 0, the spectral radius is Q's pole p.
  RcParameters rq = Params(2.0, 0, 0, 250.0, 400);
  const RcStability sq = ExactStability(StaticT(0.5), rq);
  EXPECT_NEAR(sq.spectral_radius, -rq.q.b, 1e-12);
  EXPECT_TRUE(sq.stable);
}

TEST(ExactStability, SmallGainConditionImpliesExactStabilityOnRandomParameters) {
  // Property: condition (5) holding on a fine grid => no closed-loop pole outside the circle.
  const sim::StateSpace T = StandInT();
  const Eigen::VectorXd w = NyquistGrid(kTs, 4001);
  std::mt19937 gen(2009);
  std::uniform_real_distribution<double> uk(0.05, 2.5), ulogf(std::log(100.0), std::log(4900.0));
  std::uniform_int_distribution<int> um(0, 10);
  const int Ns[] = {40, 100, 400};
  int small_gain_cases = 0, unstable_cases = 0;
  for (int i = 0; i < 40; ++i) {
    const RcParameters rc = Params(uk(gen), um(gen), um(gen), std::exp(ulogf(gen)), Ns[i % 3]);
    const SmallGainMargin m = SmallGainMarginOver(T, rc, w);
    const RcStability s = ExactStability(T, rc);
    ASSERT_TRUE(s.decided);
    if (m.min_margin > 0.0) {
      ++small_gain_cases;
      EXPECT_TRUE(s.stable) << "krc " << rc.krc << " m1 " << rc.m1 << " m2 " << rc.m2 << " fc " << rc.q.cutoff_hz;
      EXPECT_LT(s.spectral_radius, 1.0);
    }
    if (!s.stable) ++unstable_cases;
  }
  // The property is not vacuous: both kinds of cases occur.
  EXPECT_GE(small_gain_cases, 5);
  EXPECT_GE(unstable_cases, 5);
}

// (Its speed is benchmarked in tests/bench/bench_rc.cpp, not asserted here.)
TEST(ExactStability, HandlesTwoThousandDelayStates) {
  const sim::StateSpace T = StandInT();
  const RcStability s = ExactStability(T, Params(0.4, 6, 0, 250.0, 2000));
  EXPECT_TRUE(s.stable);
  EXPECT_TRUE(s.newton_converged);
  EXPECT_EQ(s.order, 2000 - 6 + 1 + T.NumStates());
  // The bracket certifies the radius: the dominant pole solves z^D = Q (1 - k z^m2 T).
  EXPECT_LT(s.radius_hi - s.radius_lo, 1e-10);
}

TEST(ExactStability, UnstableLoopWithoutRcAgreesWithDenseEigenvalues) {
  // T = 0.3 / (z - 1.2) violates Assumption 2. The full loop is Feedback(RC block, T): its
  // dense eigenvalues are the reference. For large D a loop pole sits within 1.2^-D of z = 1.2
  // (the radius is then 1.2 to working precision); |Q (1 - k T)| > 1 near DC adds a cluster of
  // poles just outside the unit circle.
  sim::StateSpace T = DelayT(0.3);
  T.A(0, 0) = 1.2;
  for (int N : {20, 50, 400}) {
    RcOptions o;
    o.krc = 0.4;
    o.q_cutoff_hz = 250.0;
    const sim::StateSpace cl = sim::Feedback(RepetitiveToStateSpace(o, N, kTs), T);
    int dense_out = 0;
    const double dense = DenseSpectralRadius(cl.A, &dense_out);
    const RcStability s = ExactStability(T, MakeRcParameters(o, N, kTs));
    EXPECT_FALSE(s.stable);
    EXPECT_TRUE(s.decided);
    EXPECT_EQ(s.unstable_poles, dense_out) << N;
    EXPECT_NEAR(s.spectral_radius, dense, kRadiusTol * dense) << N;
  }
}

TEST(ExactStability, InvalidParametersAreInputErrors) {
  RcParameters rc = Params(0.4, 0, 0, 250.0, 100);
  rc.q.b = 0.2;  // not a low-pass with |a| + |b| = 1
  EXPECT_THROW(ExactStability(StandInT(), rc), InputError);
  rc = Params(0.4, 0, 0, 250.0, 100);
  sim::StateSpace T = StandInT();
  T.ts_s = 2e-4;
  EXPECT_THROW(ExactStability(T, rc), InputError);
  RcStabilityOptions o;
  o.samples_per_turn = 2;
  EXPECT_THROW(ExactStability(StandInT(), rc, o), InputError);
}

// Equal, or both NaN (the radius fields of a count-only analysis).
bool SameValue(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// Every field of two analyses, exactly: the cache must not change a bit (sweep results are
// compared across thread counts and shards bit for bit, which is stronger than 1e-12).
void ExpectSameStability(const RcStability& a, const RcStability& b, const std::string& what) {
  EXPECT_EQ(a.stable, b.stable) << what;
  EXPECT_EQ(a.decided, b.decided) << what;
  EXPECT_EQ(a.unstable_poles, b.unstable_poles) << what;
  EXPECT_EQ(a.order, b.order) << what;
  EXPECT_EQ(a.evaluations, b.evaluations) << what;
  EXPECT_EQ(a.newton_converged, b.newton_converged) << what;
  EXPECT_TRUE(SameValue(a.spectral_radius, b.spectral_radius)) << what;
  EXPECT_TRUE(SameValue(a.radius_lo, b.radius_lo)) << what;
  EXPECT_TRUE(SameValue(a.radius_hi, b.radius_hi)) << what;
  EXPECT_TRUE(SameValue(a.dominant_pole.real(), b.dominant_pole.real())) << what;
  EXPECT_TRUE(SameValue(a.dominant_pole.imag(), b.dominant_pole.imag())) << what;
  EXPECT_TRUE(SameValue(a.dominant_freq_hz, b.dominant_freq_hz)) << what;
}

// Parameter sets with shared and distinct M0 = samples_per_turn (D + m2 + n + 2), stable and
// unstable, low and high cutoffs.
std::vector<RcParameters> CacheTestParameters(int N) {
  std::vector<RcParameters> out;
  for (double krc : {0.4, 1.1, 1.9}) {
    for (int m1 : {0, 6}) {
      for (int m2 : {0, 6}) {
        for (double fc : {250.0, 4000.0}) out.push_back(Params(krc, m1, m2, fc, N));
      }
    }
  }
  return out;
}

TEST(RcStabilityCache, ResultsAreBitIdenticalToTheUncachedAnalysis) {
  const sim::StateSpace T = StandInT();
  const RcStabilityCache cache(T);
  const std::vector<RcParameters> params = CacheTestParameters(100);
  for (bool radius : {false, true}) {
    RcStabilityOptions o;
    o.compute_radius = radius;
    for (int pass = 0; pass < 2; ++pass) {  // first use builds the tables, the second reuses them
      for (size_t i = 0; i < params.size(); ++i) {
        ExpectSameStability(ExactStability(cache, params[i], o), ExactStability(T, params[i], o),
                            "point " + std::to_string(i) + " radius " + std::to_string(radius));
      }
    }
  }
  EXPECT_GT(cache.TableSamples(), 0);
}

TEST(RcStabilityCache, InputDelayOfTIsAppendedAsInTheDirectAnalysis) {
  sim::StateSpace T = StandInT();
  T.input_delay_samples = 2;
  const RcStabilityCache cache(T);
  for (const RcParameters& rc : CacheTestParameters(60)) {
    ExpectSameStability(ExactStability(cache, rc), ExactStability(T, rc), "delayed T");
  }
}

TEST(RcStabilityCache, ThreadsSharingOneCacheGetTheSerialResults) {
  const sim::StateSpace T = StandInT();
  const std::vector<RcParameters> params = CacheTestParameters(100);
  RcStabilityOptions o;
  o.compute_radius = false;
  std::vector<RcStability> serial;
  for (const RcParameters& rc : params) serial.push_back(ExactStability(T, rc, o));
  const RcStabilityCache cache(T);
  constexpr int kThreads = 4;
  std::vector<std::vector<RcStability>> got(kThreads, std::vector<RcStability>(params.size()));
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t) {
    pool.emplace_back([&, t] {
      for (size_t i = 0; i < params.size(); ++i) {
        const size_t k = (i + static_cast<size_t>(t) * 5) % params.size();  // different orders
        got[static_cast<size_t>(t)][k] = ExactStability(cache, params[k], o);
      }
    });
  }
  for (auto& th : pool) th.join();
  for (int t = 0; t < kThreads; ++t) {
    for (size_t i = 0; i < params.size(); ++i) ExpectSameStability(got[static_cast<size_t>(t)][i], serial[i], "thread");
  }
}

TEST(RcStabilityCache, EmptyCacheAndSampleTimeMismatchAreInputErrors) {
  const RcParameters rc = Params(0.4, 0, 0, 250.0, 100);
  EXPECT_FALSE(RcStabilityCache().Valid());
  EXPECT_THROW(ExactStability(RcStabilityCache(), rc), InputError);
  sim::StateSpace T = StandInT();
  T.ts_s = 2e-4;
  EXPECT_THROW(ExactStability(RcStabilityCache(T), rc), InputError);
}

}  // namespace
}  // namespace spm::design
