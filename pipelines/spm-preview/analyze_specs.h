#pragma once
// Config entries of `spm-preview analyze` that are not a library's options.
#include <limits>
#include <string>
#include <vector>

#include "spm/sim/errors.h"

namespace spm::preview_stage {

/// [preview] cases_ms: the preview times of Fig. 7 whose inputs/outputs are written in full
/// (inputs_<axis>.csv, trajectories.csv as preview_<T_p>ms), besides the library's PreviewOptions.
struct PreviewCasesSpec {
  std::vector<double> cases_ms = {4.0, 0.26, 0.24};  ///< T_p of the Fig. 7 cases (ms); each >= 0

  template <class V>
  void VisitFields(V&& v) {
    v("cases_ms", cases_ms, "ms", "preview times written in full (Fig. 7, trajectories.csv); each >= 0");
  }
  void Validate() const {
    for (double t : cases_ms) Require(t >= 0.0, "PreviewCasesSpec::cases_ms", t, "each T_p >= 0");
  }
};

/// [split]: the frequency grid of the check G_s + G_u = G_opt (eq. (17)).
struct SplitCheckSpec {
  double w_min_rad_per_ms = 1e-3;  ///< lowest angular frequency, rad/ms, > 0
  double w_max_rad_per_ms = 1e4;   ///< highest angular frequency, rad/ms, > w_min
  int points = 400;                ///< log-spaced points, >= 2

  template <class V>
  void VisitFields(V&& v) {
    v("w_min_rad_per_ms", w_min_rad_per_ms, "rad/ms", "lowest frequency of the split check; > 0");
    v("w_max_rad_per_ms", w_max_rad_per_ms, "rad/ms", "highest frequency of the split check; > w_min");
    v("points", points, "", "log-spaced points of the split check; >= 2");
  }
  void Validate() const {
    Require(w_min_rad_per_ms > 0.0, "SplitCheckSpec::w_min_rad_per_ms", w_min_rad_per_ms, "w_min_rad_per_ms > 0");
    Require(w_max_rad_per_ms > w_min_rad_per_ms, "SplitCheckSpec::w_max_rad_per_ms", w_max_rad_per_ms,
            "w_max_rad_per_ms > w_min_rad_per_ms");
    Require(points >= 2, "SplitCheckSpec::points", points, "points >= 2");
  }
};

/// [weight_claims]: where Fig. 3's claims about the weights of eq. (28) are evaluated: |q| > ratio
/// |r| up to low_freq_hz and |r| > ratio |q| from high_freq_hz on (Sec. IV-A). Paper values: no
/// defaults (the study TOML sets them with their source); without the section no claims table.
struct WeightClaimsSpec {
  double low_freq_hz = std::numeric_limits<double>::quiet_NaN();   ///< claim |q| > ratio |r| up to here, Hz, > 0
  double high_freq_hz = std::numeric_limits<double>::quiet_NaN();  ///< claim |r| > ratio |q| from here, Hz, > low
  double ratio = std::numeric_limits<double>::quiet_NaN();         ///< the factor of the claims, > 1

  template <class V>
  void VisitFields(V&& v) {
    v("low_freq_hz", low_freq_hz, "Hz", "|q| > ratio |r| claimed up to this frequency; required, > 0");
    v("high_freq_hz", high_freq_hz, "Hz", "|r| > ratio |q| claimed from this frequency; required, > low_freq_hz");
    v("ratio", ratio, "", "factor of the claims (Sec. IV-A: 10); required, > 1");
  }
  void Validate() const {
    Require(low_freq_hz > 0.0, "WeightClaimsSpec::low_freq_hz", low_freq_hz, "> 0 (required, no default)");
    Require(high_freq_hz > low_freq_hz, "WeightClaimsSpec::high_freq_hz", high_freq_hz,
            "> low_freq_hz (required, no default)");
    Require(ratio > 1.0, "WeightClaimsSpec::ratio", ratio, "> 1 (required, no default)");
  }
};

/// [export]: the finite-preview inverse each discrete axis exports (kind preview_inverse,
/// docs/CONTROLLERS.md; issue 15, part 6). Read only when an axis is discrete or the section is
/// given (a continuous-only run exports nothing).
struct PreviewExportSpec {
  /// Preview of the exported inverse in samples of the model, >= n_d of each axis (checked by
  /// the stage); -1 = the rule of thumb of the axis rounded up, ceil(tp_rule_samples) (preview.
  /// rule_factor / ln|z_dom| + n_d: the dominant anticausal mode decayed by e^-rule_factor).
  int tp_samples = -1;

  template <class V>
  void VisitFields(V&& v) {
    v("tp_samples", tp_samples, "samples",
      "preview of the exported inverse; -1 = ceil(tp_rule_samples) of each axis, else >= its delay");
  }
  void Validate() const {
    Require(tp_samples >= -1, "PreviewExportSpec::tp_samples", tp_samples, "tp_samples >= -1 (-1 = the rule)");
  }
};

}  // namespace spm::preview_stage
