#pragma once
// Input delay of a sampled system: removal from an FRF, or estimation from the phase slope.
#include <array>
#include <string>

#include "spm/sim/enum_names.h"
#include "spm/ident/frf.h"

namespace spm::ident {

/// G(e^{jw ts}) e^{+j w ts n_d} at each point: removes n_d samples of pure delay (Braker & Pao,
/// Sec. II-B: "this amount of delay is first removed from the experimental frequency response").
/// Preconditions: ts_s > 0 finite, delay_samples >= 0. Throws InputError otherwise.
FrfData RemoveDelay(const FrfData& data, double ts_s, int delay_samples);

/// The inverse: multiplies by e^{-j w ts n_d}. Same preconditions.
FrfData AddDelay(const FrfData& data, double ts_s, int delay_samples);

/// Where the delay comes from (DelayOptions::mode).
enum class DelayMode { kKnown, kEstimate };
/// The TOML spelling of each DelayMode (results.json and messages use the same).
constexpr std::array<EnumName<DelayMode>, 2> EnumNames(DelayMode) {
  return {{{DelayMode::kKnown, "known"}, {DelayMode::kEstimate, "estimate"}}};
}

/// How the delay is obtained.
struct DelayOptions {
  DelayMode mode = DelayMode::kKnown;  ///< "known": remove delay_samples; "estimate": from phase slope
  int delay_samples = 9;            ///< known delay in samples (>= 0); Braker & Pao: n_d = 9 at 25 kHz
  double estimate_min_freq_hz = 0.0;  ///< estimate: phase-slope band lower edge, Hz; 0 = half the band's upper edge
  double estimate_max_freq_hz = 0.0;  ///< estimate: band upper edge, Hz; 0 = the highest frequency of the data
  int model_delay_samples = 1;      ///< estimate: samples of phase slope left to the model (a strictly proper
                                    ///< discrete model carries one), subtracted before rounding, >= 0

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("mode", mode, "", "\"known\" (remove delay_samples) or \"estimate\" (phase slope)");
    v("delay_samples", delay_samples, "samples", "known input delay n_d, >= 0");
    v("estimate_min_freq_hz", estimate_min_freq_hz, "Hz", "phase-slope band lower edge; 0 = half the upper edge");
    v("estimate_max_freq_hz", estimate_max_freq_hz, "Hz", "phase-slope band upper edge; 0 = highest data frequency");
    v("model_delay_samples", model_delay_samples, "samples",
      "phase slope left to the model (1 for a strictly proper model), subtracted before rounding");
  }
};

/// Least-squares fit of the unwrapped phase (unwrapped along the whole grid) on the band [lo, hi]:
/// phase(w) = phi0 - w ts tau, tau in samples (unrounded).
struct PhaseSlopeFit {
  double slope_samples = 0.0;   ///< tau, total linear-phase delay in samples
  double intercept_rad = 0.0;   ///< phi0
  double rms_residual_rad = 0.0;
  int points = 0;
};

/// Fits the phase slope (see PhaseSlopeFit) on [min_freq_hz, max_freq_hz]; max_freq_hz = 0: the
/// highest data frequency; min_freq_hz = 0: half of the upper edge. Needs >= 2 points in the band.
/// Throws InputError (ts_s, band, too few points).
PhaseSlopeFit FitPhaseSlope(const FrfData& data, double ts_s, double min_freq_hz = 0.0, double max_freq_hz = 0.0);

/// What HandleDelay did.
struct DelayResult {
  FrfData frf;                  ///< the FRF with the delay removed
  int delay_samples = 0;        ///< n_d removed
  bool estimated = false;       ///< true: n_d = round(slope - model_delay_samples), clamped at >= 0
  PhaseSlopeFit fit;            ///< filled when estimated
};

/// Removes the known delay (mode "known") or estimates and removes it (mode "estimate").
/// Throws InputError for invalid options or data.
DelayResult HandleDelay(const FrfData& data, double ts_s, const DelayOptions& options);

}  // namespace spm::ident
