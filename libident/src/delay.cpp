#include "spm/ident/delay.h"

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::ident {

namespace {
void CheckTs(double ts_s, const char* where) {
  Require(std::isfinite(ts_s) && ts_s > 0.0, where, ts_s, "ts_s > 0 and finite");
}

FrfData ShiftDelay(const FrfData& data, double ts_s, int delay_samples, double sign) {
  CheckTs(ts_s, "ts_s");
  Require(delay_samples >= 0, "delay_samples", delay_samples, "delay_samples >= 0");
  Validate(data);
  FrfData out = data;
  for (Eigen::Index k = 0; k < data.freq_hz.size(); ++k) {
    const double w = 2.0 * std::numbers::pi * data.freq_hz(k);
    out.response(k) *= std::polar(1.0, sign * w * ts_s * delay_samples);
  }
  return out;
}
}  // namespace

FrfData RemoveDelay(const FrfData& data, double ts_s, int delay_samples) {
  return ShiftDelay(data, ts_s, delay_samples, +1.0);
}

FrfData AddDelay(const FrfData& data, double ts_s, int delay_samples) {
  return ShiftDelay(data, ts_s, delay_samples, -1.0);
}

void DelayOptions::Validate() const {
  Require(delay_samples >= 0, "DelayOptions::delay_samples", delay_samples, "delay_samples >= 0");
  Require(std::isfinite(estimate_min_freq_hz) && estimate_min_freq_hz >= 0.0, "DelayOptions::estimate_min_freq_hz",
          estimate_min_freq_hz, "estimate_min_freq_hz >= 0");
  Require(std::isfinite(estimate_max_freq_hz) && (estimate_max_freq_hz == 0.0 || estimate_max_freq_hz > estimate_min_freq_hz),
          "DelayOptions::estimate_max_freq_hz", estimate_max_freq_hz,
          "estimate_max_freq_hz = 0 or > estimate_min_freq_hz");
  Require(model_delay_samples >= 0, "DelayOptions::model_delay_samples", model_delay_samples,
          "model_delay_samples >= 0");
}

PhaseSlopeFit FitPhaseSlope(const FrfData& data, double ts_s, double min_freq_hz, double max_freq_hz) {
  CheckTs(ts_s, "ts_s");
  Require(std::isfinite(min_freq_hz) && min_freq_hz >= 0.0, "min_freq_hz", min_freq_hz, "min_freq_hz >= 0");
  Require(std::isfinite(max_freq_hz) && max_freq_hz >= 0.0, "max_freq_hz", max_freq_hz, "max_freq_hz >= 0");
  Validate(data);
  // Unwrap along the whole grid (the phase of a lightly damped plant moves by < pi between
  // adjacent points only when the grid is fine; the band is then taken from the unwrapped curve).
  const Eigen::VectorXd phase = spm::sim::UnwrappedPhaseDeg(data.response) * (std::numbers::pi / 180.0);
  const double f_hi = max_freq_hz > 0.0 ? max_freq_hz : data.freq_hz(data.freq_hz.size() - 1);
  const double f_lo = min_freq_hz > 0.0 ? min_freq_hz : 0.5 * f_hi;
  // Least squares for phase = phi0 - (w ts) tau: columns [1, -w ts].
  double s1 = 0, sx = 0, sxx = 0, sy = 0, sxy = 0;
  int m = 0;
  for (Eigen::Index k = 0; k < data.freq_hz.size(); ++k) {
    if (data.freq_hz(k) < f_lo || data.freq_hz(k) > f_hi || data.freq_hz(k) <= 0.0) continue;
    const double x = -2.0 * std::numbers::pi * data.freq_hz(k) * ts_s;
    s1 += 1; sx += x; sxx += x * x; sy += phase(k); sxy += x * phase(k);
    ++m;
  }
  if (m < 2) {
    throw InputError("fewer than 2 FRF points in the phase-slope band",
                     fmt::format("{} band [{}, {}] Hz", data.source, f_lo, f_hi), ErrorValue(m));
  }
  const double det = s1 * sxx - sx * sx;
  PhaseSlopeFit fit;
  fit.points = m;
  fit.slope_samples = (s1 * sxy - sx * sy) / det;
  fit.intercept_rad = (sxx * sy - sx * sxy) / det;
  double ss = 0;
  for (Eigen::Index k = 0; k < data.freq_hz.size(); ++k) {
    if (data.freq_hz(k) < f_lo || data.freq_hz(k) > f_hi || data.freq_hz(k) <= 0.0) continue;
    const double x = -2.0 * std::numbers::pi * data.freq_hz(k) * ts_s;
    const double r = phase(k) - fit.intercept_rad - x * fit.slope_samples;
    ss += r * r;
  }
  fit.rms_residual_rad = std::sqrt(ss / m);
  return fit;
}

DelayResult HandleDelay(const FrfData& data, double ts_s, const DelayOptions& options) {
  options.Validate();
  DelayResult out;
  if (options.mode == DelayMode::kKnown) {
    out.delay_samples = options.delay_samples;
  } else {
    out.fit = FitPhaseSlope(data, ts_s, options.estimate_min_freq_hz, options.estimate_max_freq_hz);
    out.estimated = true;
    out.delay_samples = std::max(
        0, static_cast<int>(std::lround(out.fit.slope_samples - options.model_delay_samples)));
  }
  out.frf = RemoveDelay(data, ts_s, out.delay_samples);
  return out;
}

}  // namespace spm::ident
