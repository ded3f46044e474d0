#pragma once
// Step-response figures: settling time, rise time, overshoot, peak.
#include <Eigen/Dense>
#include <optional>

#include "spm/sim/errors.h"

namespace spm::sim {

/// Options of StepMetrics.
struct StepMetricsOptions {
  /// Half-width of the settling band as a fraction of the step size |y_final - y_initial|
  /// (0.01 = the 1 % band of Braker & Pao Table I); in (0, 1).
  double band = 0.01;
  /// Lower level of the rise time as a fraction of the step (10 %); in [0, rise_high).
  double rise_low = 0.1;
  /// Upper level of the rise time as a fraction of the step (90 %); in (rise_low, 1].
  double rise_high = 0.9;
  /// Crossing times between samples by linear interpolation (true) or the sample time of the
  /// first sample past the level (false, settling in whole samples as in a discrete record).
  bool interpolate = true;
  /// Trailing samples averaged for the measured final value (when none is given); >= 1.
  int final_window_samples = 1;

  void Validate() const {
    Require(band > 0.0 && band < 1.0, "StepMetricsOptions::band", band, "0 < band < 1");
    Require(rise_low >= 0.0 && rise_low < rise_high, "StepMetricsOptions::rise_low", rise_low,
            "0 <= rise_low < rise_high");
    Require(rise_high <= 1.0, "StepMetricsOptions::rise_high", rise_high, "rise_high <= 1");
    Require(final_window_samples >= 1, "StepMetricsOptions::final_window_samples",
            final_window_samples, "final_window_samples >= 1");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("band", band, "", "settling band half-width, fraction of the step size, (0, 1)");
    v("rise_low", rise_low, "", "lower rise-time level, fraction of the step, [0, rise_high)");
    v("rise_high", rise_high, "", "upper rise-time level, fraction of the step, (rise_low, 1]");
    v("interpolate", interpolate, "", "interpolate crossings between samples (else whole samples)");
    v("final_window_samples", final_window_samples, "",
      "trailing samples averaged for the measured final value, >= 1");
  }
};

/// Initial and final levels of a step; a level not given is taken from the record.
struct StepLevels {
  std::optional<double> initial_value;  ///< default: y(0)
  std::optional<double> final_value;    ///< default: mean of the last final_window_samples of y
};

/// Step-response figures. Times are relative to t(0) (the step is applied at t(0)), in the
/// unit of t.
struct StepMetricsResult {
  double initial_value = 0.0;             ///< y_0 used
  double final_value = 0.0;               ///< y_f used
  std::optional<double> settling_time;    ///< nullopt: still outside the band at the last sample
  std::optional<double> rise_time;        ///< nullopt: the upper level is never reached
  double overshoot_pct = 0.0;             ///< 100 max(0, max_k r_k - 1), r = (y - y_0)/(y_f - y_0)
  double peak_value = 0.0;                ///< y at the extreme in the step direction
  double peak_time = 0.0;                 ///< time of that extreme (first occurrence)
};

/// Step metrics of a sampled response y(t) from y_0 to y_f (levels default to the record's).
/// With the normalized response r(t) = (y(t) - y_0) / (y_f - y_0) (so that negative steps are
/// handled as positive ones):
///  - settling time: the last time the response leaves the band |r - 1| <= band, i.e. the band is
///    band * |y_f - y_0| wide on either side of y_f (relative to the step size, not to y_f);
///    0 when every sample is inside the band, nullopt when the last sample is outside;
///  - rise time: first time r reaches rise_high minus first time r reaches rise_low (10-90 %);
///  - overshoot: 100 (max r - 1) in percent, 0 when r never exceeds 1; peak at max r.
/// Crossings are linearly interpolated between samples (options.interpolate).
/// Sizes: t and y of equal length N >= 2, t strictly increasing, finite.
/// Throws InputError for mismatched or too short records, non-finite values, t not increasing,
/// y_f == y_0 (zero step: the band is undefined) and invalid options.
StepMetricsResult StepMetrics(const Eigen::VectorXd& t, const Eigen::VectorXd& y,
                              const StepLevels& levels = {}, const StepMetricsOptions& options = {});

}  // namespace spm::sim
