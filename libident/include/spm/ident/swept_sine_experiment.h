#pragma once
// The simulated swept-sine experiment (Braker & Pao, Sec. II-B) as one call: the excitation
// grid, sim::SweptSine on a truth model and the FRF estimate of the records. spm-ident's
// [experiment] and `spm-lqr experiment` / `spm-lqr run` both measure their FRF through it.
#include <Eigen/Dense>
#include <cmath>

#include "spm/ident/frf_estimate.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"
#include "spm/sim/swept_sine.h"

namespace spm::ident {

/// The excitation frequencies of a swept-sine experiment.
struct ExcitationGrid {
  double freq_min_hz = 10.0;     ///< lowest excitation frequency, Hz, > 0
  double freq_max_hz = 12000.0;  ///< highest excitation frequency, Hz, > freq_min_hz (below Nyquist of the truth)
  int points = 300;              ///< number of frequencies, >= 2
  bool even_grid = false;        ///< evenly spaced (true) or log-spaced (false) between the two

  template <class V>
  void VisitFields(V&& v) {
    v("freq_min_hz", freq_min_hz, "Hz", "lowest excitation frequency, > 0");
    v("freq_max_hz", freq_max_hz, "Hz", "highest excitation frequency, below Nyquist");
    v("points", points, "", "number of excitation frequencies, >= 2");
    v("even_grid", even_grid, "", "evenly spaced frequencies instead of log-spaced");
  }
  /// Throws InputError("Violated constraint: ...").
  void Validate() const {
    Require(freq_min_hz > 0.0 && std::isfinite(freq_min_hz), "ExcitationGrid::freq_min_hz", freq_min_hz,
            "freq_min_hz > 0");
    Require(freq_max_hz > freq_min_hz && std::isfinite(freq_max_hz), "ExcitationGrid::freq_max_hz", freq_max_hz,
            "freq_max_hz > freq_min_hz");
    Require(points >= 2, "ExcitationGrid::points", points, "points >= 2");
  }
};

/// The grid's frequencies, Hz, `points` long: f_k = f_min + k (f_max - f_min) / (points - 1)
/// (even_grid) or f_min (f_max / f_min)^(k / (points - 1)) (sim::LogSpace), k = 0..points-1.
/// Throws InputError from grid.Validate().
Eigen::VectorXd ExcitationFrequencies(const ExcitationGrid& grid);

/// The experiment on a discrete SISO `truth` (its input delay included): the records of
/// sim::SweptSine(truth, ExcitationFrequencies(grid), sine) estimated by EstimateFrf(records,
/// estimate). Deterministic (sine.seed). Returns the FRF with coherence (estimate.num_blocks >= 2)
/// and rel_std, one point per frequency, sorted. Throws InputError: grid, sine or estimate
/// options invalid, grid.freq_max_hz at or above Nyquist 1 / (2 truth.ts_s) (where
/// "ExcitationGrid::freq_max_hz"), a continuous or non-SISO truth (sim::SweptSine). `threads`:
/// the workers of sim::SweptSine (0 = all cores; the result does not depend on it).
FrfEstimate SweptSineExperiment(const sim::StateSpace& truth, const ExcitationGrid& grid,
                                const sim::SweptSineOptions& sine, const FrfEstimateOptions& estimate,
                                int threads = 1);

}  // namespace spm::ident
