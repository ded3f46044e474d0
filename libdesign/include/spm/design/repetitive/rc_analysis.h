#pragma once
// Analysis of the plug-in RC loop of Aridogan, Shan & Leang (ASME JDSMC 2009), section 3:
// the RC sensitivity S_rc (eq. (4)), the phase theta_T + theta_2 and its +-90 deg crossover
// (eq. (10), Fig. 8), the k_rc bounds of eqs. (9) and (12), the small-gain margin of
// condition (5), and the exact stability of the closed loop with its N - m1 delay states.
//
// Notation (as in repetitive.h): T = G_o / (1 + G_o) the complementary sensitivity of the loop
// without RC (a discrete SISO state-space model, e.g. PidLoopStateSpace), S = 1 - T,
// Q(z) = a / (z + b) with pole p = -b, D = N - m1, H = Q z^-D, theta_2 = m2 omega T_s.
// Frequencies omega are angular, rad/s; reported frequencies are in Hz.
#include <Eigen/Dense>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// The RC loop as the analysis sees it: Q, gain, leads, period. Built from RcOptions by
/// MakeRcParameters or directly (a QFilter with a = 1, b = 0 is Q = 1/z, allowed by eq. (15)).
struct RcParameters {
  QFilter q;                  ///< Q(z) = a / (z + b), |a| + |b| = 1, b in (-1, 0]
  double krc = 0.4;           ///< k_rc > 0
  int m1 = 0;                 ///< lead z^m1 in the loop (samples), >= 0
  int m2 = 0;                 ///< lead z^m2 on the output (samples), >= 0
  int samples_per_period = 400;  ///< N >= 2, m1 + m2 < N

  /// Throws InputError "Violated constraint: ..." (krc > 0, m1, m2 >= 0, m1 + m2 < N, N >= 2,
  /// |a| + |b| = 1 to 1e-12, -1 < b <= 0, sample time > 0).
  void Validate() const;
};

/// RcParameters from RcOptions (DesignQFilter at rc.q_cutoff_hz). Throws as RcOptions::ValidateFor.
RcParameters MakeRcParameters(const RcOptions& rc, int samples_per_period, double sample_time_s);

/// Uniform grid omega_i = i pi / (T_s (n - 1)), i = 0..n-1, from 0 to the Nyquist frequency
/// (rad/s), both ends included. Throws InputError (n < 2, sample_time_s <= 0).
Eigen::VectorXd NyquistGrid(double sample_time_s, int n);

/// S_rc(e^{j omega T_s}) of eq. (4): [1 - H] S / (1 - H [1 - k_rc z^m2 T]) at each omega, with
/// T from sim::FrequencyResponseSiso and H, z^m2 in closed form. Sizes: omega n, result n.
/// Throws InputError (T not discrete SISO, sample times of T and Q differ, invalid parameters).
Eigen::VectorXcd RcSensitivity(const sim::StateSpace& T, const RcParameters& rc, const Eigen::VectorXd& omega);

/// theta_T(omega) + theta_2(omega) in degrees: the phase of T unwrapped along the grid
/// (sim::UnwrappedPhaseDeg, from its principal value at omega[0]) plus m2 omega T_s (eq. (1)).
/// Throws InputError (T not discrete SISO, m2 < 0).
Eigen::VectorXd LeadPhaseDeg(const sim::StateSpace& T, int m2, const Eigen::VectorXd& omega);

/// The +-90 deg crossover of eq. (10): the lowest omega > omega[0] at which
/// |theta_T + theta_2| = 90 deg (first grid interval where it is reached, then bisection on the
/// model to 1e-13 relative, the phase followed continuously from the grid). Empty when the
/// phase stays inside (-90, 90) deg over the grid. Grid: increasing, phase change between
/// neighbours < 90 deg. Throws InputError (grid not increasing, < 2 points, bad T).
struct PhaseCrossover {
  std::optional<double> freq_hz;  ///< crossover frequency (Hz)
  double boundary_deg = 0.0;      ///< which boundary is crossed: -90 or +90 (0 when none)
};
PhaseCrossover LeadPhaseCrossover(const sim::StateSpace& T, int m2, const Eigen::VectorXd& omega);

/// Fig. 8 inset: the crossover for m2 = 0..m2_max (entry i belongs to m2 = i).
/// Throws as LeadPhaseCrossover and for m2_max < 0.
std::vector<PhaseCrossover> CrossoverVsM2(const sim::StateSpace& T, int m2_max, const Eigen::VectorXd& omega);

/// T on a frequency grid, evaluated once for the analyses that share it (the crossover of every
/// m2, the Table 1 cells of a calibration evaluation): T checked as LeadPhaseDeg does (discrete
/// SISO, its input delay appended as states), the grid omega (rad/s) and
/// response = sim::FrequencyResponseSiso(T, omega). The overloads that take it return what the
/// (T, omega) ones return, bit for bit: the same values, without one Hessenberg reduction and
/// O(n^2) solve per grid point per call (issue 17: ~40 such responses per calibration evaluation).
struct TOnGrid {
  sim::StateSpace T;           ///< checked T, input delay as states
  Eigen::VectorXd omega;       ///< the grid (rad/s)
  Eigen::VectorXcd response;   ///< T(e^{j omega_i T_s})
};
/// Throws InputError (T not discrete SISO, an empty grid, a non-finite frequency).
TOnGrid MakeTOnGrid(const sim::StateSpace& T, const Eigen::VectorXd& omega);

/// CrossoverVsM2(g.T, m2_max, g.omega) from the stored response (bisection on g.T as there).
/// Throws as CrossoverVsM2.
std::vector<PhaseCrossover> CrossoverVsM2(const TOnGrid& g, int m2_max);

/// A bound on k_rc over a frequency grid and where it is attained.
struct KrcBound {
  double krc_max = 0.0;   ///< sup of admissible k_rc (<= 0: no positive gain is admissible)
  double at_freq_hz = 0.0;  ///< grid frequency where the minimum is attained
  bool satisfiable = false;  ///< krc_max > 0
};

/// Eq. (9) (gamma = 0) and eq. (12) (gamma > 0): k_rc < 2 cos(theta_T + theta_2) / (A (1 + gamma))
/// for every omega of the grid, A = |T|; krc_max is the minimum over the grid (frequencies with
/// A = 0 impose nothing). The phase is the nominal theta_T (eq. (12)'s theta_Ta of the perturbed
/// T_a is unknown; the nominal phase is used, the magnitude bound (1 + gamma) A kept). Eqs. (9)
/// and (10) together are equivalent to |1 - k_rc A e^{j(theta_T + theta_2)}| < 1 (eq. (7)), i.e. to
/// SmallGainMargin(..., include_q = false) > 0. The grid is the band on which (9) is imposed
/// (the paper imposes it below the crossover; over the whole Nyquist band it is usually
/// unsatisfiable). Throws InputError (gamma < 0 or not finite, m2 < 0, bad T, empty grid).
KrcBound KrcBoundEq9(const sim::StateSpace& T, int m2, const Eigen::VectorXd& omega, double gamma = 0.0);

/// The exact k_rc bound of condition (5) with Q kept: |Q| |1 - k A e^{j phi}| < 1 for all grid
/// omega holds iff 0 < k < k_+(omega) = [cos phi + sqrt(cos^2 phi + 1/|Q|^2 - 1)] / A for all
/// omega (the positive root of the quadratic; k_+ >= 2 cos phi / A, equality where |Q| = 1).
/// krc_max = min over the grid of k_+. Uses rc.q and rc.m2 (rc.krc is ignored).
/// Throws InputError (bad T, invalid parameters).
KrcBound KrcBoundSmallGain(const sim::StateSpace& T, const RcParameters& rc, const Eigen::VectorXd& omega);

/// The band on which eqs. (9) and (12) are imposed for a lead m2 (section 3.2): below the cutoff
/// of Q, where |Q| ~ 1 and eq. (6) applies, and below the +-90 deg crossover of eq. (10) for m2,
/// beyond which (10) fails:
///   band_hz = min(q_cutoff_hz, LeadPhaseCrossover(T, m2, omega).freq_hz or 1 / (2 T_s) when none),
///   omega = the points omega_i, i >= 1, of the grid with omega_i / (2 pi) < band_hz (rad/s).
struct KrcPassBand {
  double band_hz = 0.0;   ///< upper edge of the band (Hz)
  Eigen::VectorXd omega;  ///< grid points inside it (rad/s), in grid order; may be empty
};
/// Sizes: omega n >= 2 (increasing), result at most n - 1 points. Throws as LeadPhaseCrossover.
KrcPassBand KrcPassBandOf(const sim::StateSpace& T, int m2, double q_cutoff_hz, const Eigen::VectorXd& omega);

/// The k_rc bounds of eq. (9) and eq. (12) for a lead m2 over KrcPassBandOf(T, m2, q_cutoff_hz, omega).
struct KrcPassBandBounds {
  int m2 = 0;            ///< lead z^m2 (samples)
  double band_hz = 0.0;  ///< KrcPassBand::band_hz
  double gamma = 0.0;    ///< uncertainty bound of eq. (12)
  KrcBound eq9;          ///< KrcBoundEq9(T, m2, band, 0)
  KrcBound eq12;         ///< KrcBoundEq9(T, m2, band, gamma)
};
/// Throws as KrcPassBandOf and KrcBoundEq9 (an empty band: InputError).
KrcPassBandBounds KrcBoundsOverPassBand(const sim::StateSpace& T, int m2, double q_cutoff_hz,
                                        const Eigen::VectorXd& omega, double gamma);

/// Assumption 2 of Aridogan et al.: the loop without RC (T, e.g. PidLoopStateSpace) is
/// asymptotically stable, every pole of T (sim::Poles, the eigenvalues of A_T) inside |z| < 1.
struct Assumption2Check {
  double spectral_radius = 0.0;  ///< max |pole of T| (0 for a static T)
  bool holds = false;            ///< every pole has |z| < 1
};
/// Throws InputError (T invalid), NumericalError (eigenvalues of A_T did not converge).
Assumption2Check CheckAssumption2(const sim::StateSpace& T);
/// CheckAssumption2, throwing InputError("Violated constraint: Assumption 2, the PID loop without
/// RC is asymptotically stable (closed-loop spectral radius < 1)", where, "spectral radius R")
/// when it does not hold (RC cannot be plugged into an unstable loop).
Assumption2Check RequireAssumption2(const sim::StateSpace& T, const std::string& where);

/// Margin of the small-gain condition (5): m(omega) = 1 - |Q(e^{jw})| |1 - k_rc e^{j theta_2} T(e^{jw})|
/// (|z^-D| = 1 drops out); include_q = false gives condition (6)/(7) (|Q| replaced by 1).
struct SmallGainMargin {
  double min_margin = 0.0;   ///< min over the grid of m(omega); > 0: condition (5) holds on the grid
  double at_freq_hz = 0.0;   ///< where the minimum is attained
  Eigen::VectorXd margin;    ///< m(omega_i)
};
/// Throws InputError (bad T, invalid parameters, empty grid).
SmallGainMargin SmallGainMarginOver(const sim::StateSpace& T, const RcParameters& rc, const Eigen::VectorXd& omega,
                                    bool include_q = true);

/// SmallGainMarginOver(g.T, rc, g.omega, include_q) from the stored response. Throws as it.
SmallGainMargin SmallGainMarginOver(const TOnGrid& g, const RcParameters& rc, bool include_q = true);

/// Numerical settings of the exact stability analysis (section "stability" of a study).
struct RcStabilityOptions {
  /// Initial samples of the half circle per turn of z^D: M0 = samples_per_turn (D + m2 + n + 2)
  /// (n = states of T); each interval is then refined adaptively. Range [4, 64].
  int samples_per_turn = 8;
  /// Maximum bisection depth of one interval of the winding count. Range [10, 60].
  int max_refine_depth = 48;
  /// Relative half-width of the certified radius bracket around the Newton pole (and the final
  /// width of the fallback bisection). Range [1e-15, 1e-3].
  double radius_rel_tol = 1e-11;
  /// Maximum Newton iterations of the final refinement. Range [1, 100].
  int max_newton_iterations = 30;
  /// false: stop after the count on |z| = 1 (stable, decided, unstable_poles); spectral_radius,
  /// the bracket and dominant_pole are then NaN (about 25 times cheaper, for large sweeps).
  bool compute_radius = true;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("samples_per_turn", samples_per_turn, "", "initial samples of the circle per turn of z^D; [4, 64]");
    v("max_refine_depth", max_refine_depth, "", "max bisection depth of one winding interval; [10, 60]");
    v("radius_rel_tol", radius_rel_tol, "", "relative half-width of the certified radius bracket; [1e-15, 1e-3]");
    v("max_newton_iterations", max_newton_iterations, "", "Newton iterations of the dominant pole; [1, 100]");
    v("compute_radius", compute_radius, "", "also bracket the spectral radius (false: stability count only)");
  }
};

/// Exact stability of the full RC loop and its spectral radius.
struct RcStability {
  bool stable = false;         ///< every closed-loop pole strictly inside the unit circle
  bool decided = false;        ///< false: a pole lies on |z| = 1 to working precision (marginal)
  int unstable_poles = 0;      ///< number of poles with |z| > 1 (winding count on |z| = 1)
  int order = 0;               ///< number of closed-loop poles, D + 1 + n (n = states of T)
  double spectral_radius = 0.0;  ///< max |pole|
  double radius_lo = 0.0, radius_hi = 0.0;  ///< certified bracket: N_out(radius_lo) >= 1, N_out(radius_hi) = 0
  sim::Complex dominant_pole;  ///< a pole of modulus spectral_radius (Im >= 0), Newton-refined
  bool newton_converged = false;  ///< dominant_pole converged and lies in the bracket
  double dominant_freq_hz = 0.0;  ///< arg(dominant_pole) / (2 pi T_s)
  long evaluations = 0;        ///< evaluations of the characteristic function (cost)
};

/// Exact stability of the loop of Fig. 2(a) with all its N - m1 delay states, without a dense
/// eigenproblem of that size. The closed-loop poles are the roots of the characteristic
/// polynomial of the interconnection (det(zI - A_cl) = det(zI - A_RC) det(zI - A_T) (1 + RC T))
///   P(z) = z^D (z - p) d_T(z) - (1 - p)(d_T(z) - k_rc z^m2 n_T(z)),  degree D + 1 + n,
/// d_T = det(zI - A_T), n_T = d_T T (equivalently z^D = F(z) = Q(z) [1 - k_rc z^m2 T(z)] away
/// from the poles of T). P is never expanded: Phi = P / d_T = z^D (z - p) - (1 - p)(1 - k_rc z^m2 T)
/// is evaluated with T(z), T'(z) from one Hessenberg reduction of A_T (O(n^2) per point).
/// Method:
///  1. Counting (argument principle): the number of poles inside |z| < r is
///     wind_r(Phi) + #{eig(A_T) : |lambda| < r} (eig(A_T) from a dense n x n eigensolver, n low),
///     so N_out(r) = D + 1 + n - that. The winding is summed over the half circle (P is real)
///     from the principal increments of arg Phi between samples; an interval is split until
///     2 max|dPhi/dtheta| (endpoints) times its width is below max(|Phi|) at its ends, which
///     keeps the curve in a disk that excludes 0. Phi / z^D is used for r >= 1 (no overflow).
///     Stability: N_out(1) = 0 with a decided count; `decided` is false when the curve passes
///     through 0 to working precision (a pole on the circle).
///  2. Spectral radius: bisection on r with N_out(r) (N_out(lo) >= 1, N_out(hi) = 0) to 1e-6
///     relative, then Newton on Phi from the sample of the last inner circle closest to a zero,
///     and a certificate: N_out(|z*| (1 + radius_rel_tol)) = 0 and N_out(|z*| (1 - radius_rel_tol))
///     >= 1 (so |z*| is the spectral radius to radius_rel_tol; [radius_lo, radius_hi] is that
///     bracket). Without the certificate (Newton landed on a smaller pole of a cluster or did not
///     converge) the bisection continues to radius_rel_tol and Newton is retried, accepted
///     inside the bracket (widened by 1e-6); failing that spectral_radius is the bracket midpoint
///     and newton_converged is false.
/// Unstable T (Assumption 2 violated): for large D a loop pole lies within ~|lambda|^-D of each
/// unstable pole lambda of T; the count is exact but the bisection stops at |lambda| (radius
/// nudged off poles of T by up to 1e-8 relative), spectral_radius = |lambda|, dominant_pole =
/// lambda, newton_converged = false. A pole of T on |z| = 1 (to 1e-10) gives decided = false.
/// Cost: O((D + n) n^2) per circle and ~25 circles. Valid for any T (Assumption 2, a stable
/// PID loop, is not needed: the poles of T are counted explicitly).
/// Preconditions: T discrete SISO with ts_s = rc.q.sample_time_s; D = N - m1 <= 1e6.
/// Throws InputError (invalid inputs); NumericalError when the radius bracket cannot be found.
RcStability ExactStability(const sim::StateSpace& T, const RcParameters& rc, const RcStabilityOptions& options = {});

/// What ExactStability needs of T alone, prepared once for many calls with the same T (a grid
/// sweep over k_rc, m1, m2 and Q): T with its input delay as states, the poles of T, the
/// Hessenberg form of A_T, and T(z), T'(z) at the initial samples z = e^{j pi i / M0},
/// i = 0..M0, of the count on |z| = 1 and at the midpoints of the first two bisection levels of
/// each interval (where most refinements fall), one table per M0 = samples_per_turn
/// (D + m2 + n + 2), and z^D, z^-D at the initial samples, one table per (M0, D) (filled on
/// first use under a lock; at most kMaxTableSamples samples in all of each kind, beyond that
/// the samples are evaluated directly). ExactStability with it returns bit-identical results to
/// ExactStability(T, ...) (the same arithmetic on the same values; only the O(n^2) resolvent
/// solves of the table samples are saved). Copies share the tables. Thread-safe.
class RcStabilityCache {
 public:
  /// Upper bound on the cached samples of each kind (T tables: 48 bytes a sample, 48 MiB; z^D
  /// tables: 32 bytes, 32 MiB). The 10 000-point grid of the benchmark (N = 400, 19 distinct M0,
  /// 100 distinct (M0, D)) needs 12 MiB and 11 MiB.
  static constexpr long kMaxTableSamples = 1L << 20;

  /// An empty cache: ExactStability(cache, ...) throws InputError until built from a T.
  RcStabilityCache() = default;
  /// Throws InputError (T not a discrete SISO model), NumericalError (eigenvalues of A_T).
  explicit RcStabilityCache(const sim::StateSpace& T);

  /// True when built from a T.
  bool Valid() const { return impl_ != nullptr; }
  /// Samples currently held in the tables of both kinds (for tests and memory accounting).
  long TableSamples() const;

  struct Impl;  ///< defined in rc_analysis.cpp

 private:
  std::shared_ptr<Impl> impl_;
  friend RcStability ExactStability(const RcStabilityCache&, const RcParameters&, const RcStabilityOptions&);
};

/// ExactStability(T, rc, options) for the T the cache was built from (same results, bit for
/// bit; see RcStabilityCache). Throws as ExactStability, and InputError for an empty cache.
RcStability ExactStability(const RcStabilityCache& cache, const RcParameters& rc,
                           const RcStabilityOptions& options = {});

}  // namespace spm::design
