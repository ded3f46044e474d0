#pragma once
// Config entries of `spm-preview analyze` that are not a library's options.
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

}  // namespace spm::preview_stage
