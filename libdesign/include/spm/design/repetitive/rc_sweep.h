#pragma once
// Parameter sweeps of the plug-in RC loop (Aridogan, Shan & Leang, Figs. 9-10 and Table 1):
// many closed-loop simulations of the same plant, PID and reference with different
// (k_rc, m1, m2, Q cutoff), each by the sample-by-sample RcLoop (circular buffer, O(n^2) work
// per sample for the plant, O(1) for PID and RC, independent of N), in parallel over points.
#include <Eigen/Dense>
#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// Settings of a sweep (section "sweep" of a study).
struct RcSweepOptions {
  int error_periods = 2;   ///< periods at the end of the record over which e_max, e_rms are taken; >= 1
  int threads = 0;         ///< worker threads; 0 = std::thread::hardware_concurrency(); >= 0
  /// A run counts as diverged (and stops) once |y| > divergence_factor * max|r|. > 1.
  double divergence_factor = 1e3;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("error_periods", error_periods, "", "periods at the end of the record for e_max/e_rms (paper: 2); >= 1");
    v("threads", threads, "", "worker threads, 0 = all cores; >= 0");
    v("divergence_factor", divergence_factor, "", "|y| > factor * max|r| stops a run as diverged; > 1");
  }
};

/// Result of one sweep point.
struct RcSweepResult {
  bool diverged = false;         ///< |y| exceeded divergence_factor max|r| (errors are +inf)
  double e_max_pct = 0.0;        ///< eq. (16) over the last error_periods periods
  double e_rms_pct = 0.0;        ///< eq. (17) over the last error_periods periods
  double max_abs_error = 0.0;    ///< max |y - r| over that window (unit of r)
  double rms_error = 0.0;        ///< rms of y - r over that window (unit of r)
  Eigen::VectorXd cycle_max_abs_error;  ///< max |y - r| per period (convergence), len/N entries
};

/// Simulates the RC loop for every point (each an RcOptions: krc, m1, m2, q_cutoff_hz) over the
/// reference record r (samples at pid.sample_time_s, a whole number of periods of N samples)
/// from zero initial state, and measures the errors. Points are independent: the results are
/// the same for every thread count (bit-identical). progress(done, total), if given, is called
/// from the worker threads under a lock, at most about 100 times.
/// Preconditions: r.size() >= error_periods N, r finite. Throws InputError (options, any
/// point's RcOptions::ValidateFor, plant, reference) before any simulation starts.
std::vector<RcSweepResult> SweepRcLoops(const sim::StateSpace& plant, const PidOptions& pid, const Eigen::VectorXd& r,
                                        int samples_per_period, const std::vector<RcOptions>& points,
                                        const RcSweepOptions& options = {},
                                        const std::function<void(long, long)>& progress = {});

/// One point of SweepRcLoops on an existing loop (Reset first), without allocation for the
/// trajectory: the kernel of the sweep. Throws nothing beyond what RcLoop::Step does.
RcSweepResult RunSweepPoint(RcLoop& loop, const Eigen::VectorXd& r, int samples_per_period, int error_periods,
                            double divergence_factor);

/// RunSweepPoint of two loops with the same plant on the same r, stepped side by side as an
/// RcLoopPair until one diverges (then the other goes on alone): each result is bit-identical
/// to RunSweepPoint's, the pair about 1.5 times faster than two single runs. Throws InputError
/// when the plants differ (RcLoopPair).
std::array<RcSweepResult, 2> RunSweepPointPair(RcLoop& a, RcLoop& b, const Eigen::VectorXd& r, int samples_per_period,
                                               int error_periods, double divergence_factor);

/// Cycles until the error has settled: 1 + the last cycle index c with
/// cycle_max_abs_error[c] > (1 + tolerance) * cycle_max_abs_error[last] (0 when every cycle is
/// within; -1 for an empty vector or a non-finite last value). Throws InputError (tolerance <= 0).
int CyclesToConverge(const Eigen::VectorXd& cycle_max_abs_error, double tolerance);

/// Fig. 10's reading of an m1 sweep (entry i of results_by_m1 is the point m1 = i):
///   best_m1 = the m1 of the smallest e_max among the points that did not diverge (the first on
///   ties; -1 when all diverged), worst_e_max_pct = the largest such e_max (0 when none), and
///   e_max_normalized[i] = e_max_pct[i] / worst_e_max_pct (NaN when worst_e_max_pct = 0), the
///   ordinate of Fig. 10.
struct M1Choice {
  int best_m1 = -1;                    ///< lead with the smallest e_max (samples); -1: none
  double worst_e_max_pct = 0.0;        ///< largest e_max of the points that did not diverge (%)
  std::vector<double> e_max_normalized;  ///< one per point; a diverged point keeps its e_max / worst
};
/// Sizes: result.e_max_normalized has results_by_m1.size() entries. Throws nothing.
M1Choice ChooseM1(const std::vector<RcSweepResult>& results_by_m1);

/// What a grid sweep's recommendation looks at of one point.
struct GridPointOutcome {
  bool exact_stable = false;  ///< ExactStability(...).stable
  bool diverged = false;      ///< the simulation diverged
  double e_max_pct = 0.0;     ///< eq. (16)
};
/// The recommended grid point: exactly stable, not diverged, the smallest e_max (the first on
/// ties). Returns its index in `points`, -1 when none qualifies. Throws nothing.
long BestStableGridPoint(const std::vector<GridPointOutcome>& points);

struct RcMarginTables;  ///< internal (rc_sweep.cpp): |Q| per Q filter and the lead per m2 on omega

/// What every point of a grid sweep shares: G_p(z), the PID, T = PidLoopStateSpace(G_p, PID),
/// T on a 0..Nyquist grid (computed once), the T-only data of ExactStability and the factors
/// of the small-gain margin that depend on one parameter (both filled as the sweep meets new
/// N, m1, m2 and cutoffs; the results are bit-identical to computing them per point), and the
/// settings. When T or omega is changed after MakeRcGridContext, stability_cache and
/// margin_tables must be rebuilt (or reset to empty, which computes them per point).
struct RcGridContext {
  sim::StateSpace plant;          ///< G_p(z), discrete SISO
  PidOptions pid;                 ///< eq. (14)
  sim::StateSpace T;              ///< complementary sensitivity of the PID loop
  Eigen::VectorXd omega;          ///< NyquistGrid(T_s, grid_points), rad/s
  Eigen::VectorXcd T_response;    ///< T(e^{j omega T_s}) on omega
  RcStabilityCache stability_cache;  ///< RcStabilityCache(T); empty: ExactStability(T, ...) per point
  std::shared_ptr<RcMarginTables> margin_tables;  ///< for omega; null: the factors per point
  RcStabilityOptions stability;   ///< ExactStability settings (compute_radius: the radius or the count only)
  int error_periods = 2;          ///< last periods for e_max, e_rms
  double divergence_factor = 1e3; ///< |y| > factor max|r| stops a run
  double converge_tolerance = 0.1;  ///< CyclesToConverge tolerance
};
/// Builds the context. Throws InputError (plant, PID, grid_points < 2, options).
RcGridContext MakeRcGridContext(const sim::StateSpace& plant, const PidOptions& pid, int grid_points,
                                const RcStabilityOptions& stability, int error_periods, double divergence_factor,
                                double converge_tolerance);

/// Result of one grid point.
struct RcGridPointResult {
  RcStability stability;           ///< ExactStability of the loop (radius NaN when not computed)
  double small_gain_margin = 0.0;  ///< min over the grid of 1 - |Q| |1 - k_rc e^{j m2 w T_s} T| (condition (5))
  RcSweepResult simulation;        ///< RunSweepPoint on r
  int cycles_to_converge = -1;     ///< CyclesToConverge of the simulation (-1 when diverged)
};
/// One grid point: exact stability, the small-gain margin of (5) (the same as
/// SmallGainMarginOver(T, ..., omega).min_margin, from the stored T response: O(grid) work) and
/// the simulation of the RC loop over r (N samples per period). Thread-safe for a shared
/// context. Throws InputError (rc.ValidateFor(N), r shorter than error_periods N).
RcGridPointResult EvaluateRcGridPoint(const RcGridContext& context, const RcOptions& rc, int samples_per_period,
                                      const Eigen::VectorXd& r);

/// EvaluateRcGridPoint of two points with the same N and r, their simulations run as one
/// RunSweepPointPair: both results bit-identical to EvaluateRcGridPoint's. Same throws.
std::array<RcGridPointResult, 2> EvaluateRcGridPointPair(const RcGridContext& context, const RcOptions& a,
                                                         const RcOptions& b, int samples_per_period,
                                                         const Eigen::VectorXd& r);

}  // namespace spm::design
