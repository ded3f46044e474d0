#include "spm/sim/step_metrics.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace spm::sim {

namespace {

// Time at which the normalized response crosses `level` between samples k-1 and k (r[k-1] on
// one side, r[k] on the other), interpolated or the sample time of k.
double CrossingTime(const Eigen::VectorXd& t, const Eigen::VectorXd& r, Eigen::Index k, double level,
                    bool interpolate) {
  if (!interpolate || k == 0) return t(k);
  const double r0 = r(k - 1), r1 = r(k);
  if (r1 == r0) return t(k);
  const double a = (level - r0) / (r1 - r0);
  return t(k - 1) + std::clamp(a, 0.0, 1.0) * (t(k) - t(k - 1));
}

}  // namespace

StepMetricsResult StepMetrics(const Eigen::VectorXd& t, const Eigen::VectorXd& y,
                              const StepLevels& levels, const StepMetricsOptions& options) {
  options.Validate();
  const Eigen::Index n = y.size();
  Require(t.size() == n, "StepMetrics t size", t.size(), fmt::format("size == y size ({})", n));
  Require(n >= 2, "StepMetrics y size", n, "at least 2 samples");
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!std::isfinite(t(k)) || !std::isfinite(y(k))) {
      throw InputError("non-finite sample", fmt::format("StepMetrics sample {}", k),
                       ErrorValue(std::isfinite(t(k)) ? y(k) : t(k)));
    }
    if (k > 0 && !(t(k) > t(k - 1))) {
      throw InputError("Violated constraint: t strictly increasing",
                       fmt::format("StepMetrics t[{}]", k), ErrorValue(t(k)));
    }
  }
  Require(options.final_window_samples <= n, "StepMetricsOptions::final_window_samples",
          options.final_window_samples, "final_window_samples <= samples");

  StepMetricsResult out;
  out.initial_value = levels.initial_value.value_or(y(0));
  out.final_value = levels.final_value.value_or(y.tail(options.final_window_samples).mean());
  Require(std::isfinite(out.initial_value), "StepMetrics initial_value", out.initial_value, "finite");
  Require(std::isfinite(out.final_value), "StepMetrics final_value", out.final_value, "finite");
  const double step = out.final_value - out.initial_value;
  Require(step != 0.0, "StepMetrics final_value - initial_value", step,
          "nonzero step size (the band is relative to it)");
  const Eigen::VectorXd r = (y.array() - out.initial_value) / step;

  // Settling: last sample outside the band.
  Eigen::Index last_out = -1;
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    if (std::abs(r(k) - 1.0) > options.band) { last_out = k; break; }
  }
  if (last_out < 0) {
    out.settling_time = 0.0;
  } else if (last_out < n - 1) {
    const Eigen::Index k = last_out + 1;  // first sample inside for good
    const double edge = r(last_out) > 1.0 ? 1.0 + options.band : 1.0 - options.band;
    out.settling_time = CrossingTime(t, r, k, edge, options.interpolate) - t(0);
  }

  // Rise time: first crossings of the two levels.
  std::optional<double> t_low, t_high;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!t_low && r(k) >= options.rise_low) t_low = CrossingTime(t, r, k, options.rise_low, options.interpolate);
    if (!t_high && r(k) >= options.rise_high) {
      t_high = CrossingTime(t, r, k, options.rise_high, options.interpolate);
      break;
    }
  }
  if (t_low && t_high) out.rise_time = *t_high - *t_low;

  // Peak in the step direction.
  Eigen::Index k_peak = 0;
  r.maxCoeff(&k_peak);
  out.peak_value = y(k_peak);
  out.peak_time = t(k_peak) - t(0);
  out.overshoot_pct = std::max(0.0, 100.0 * (r(k_peak) - 1.0));
  return out;
}

}  // namespace spm::sim
