#pragma once
// Parameter sweeps of the plug-in RC loop (Aridogan, Shan & Leang, Figs. 9-10 and Table 1):
// many closed-loop simulations of the same plant, PID and reference with different
// (k_rc, m1, m2, Q cutoff), each by the sample-by-sample RcLoop (circular buffer, O(n^2) work
// per sample for the plant, O(1) for PID and RC, independent of N), in parallel over points.
#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "spm/design/pid.h"
#include "spm/design/repetitive.h"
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

}  // namespace spm::design
