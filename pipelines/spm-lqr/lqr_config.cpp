#include "lqr_config.h"

#include <fmt/format.h>

#include <cmath>

namespace spm::lqr_stage {

std::string SettlingLabel(const std::string& controller, const std::string& mode, size_t move) {
  return fmt::format("{}_{}_{}", controller, mode, move);
}

LqrConfig BindLqrConfig(pipeline::Config& config, bool with_truth) {
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  LqrConfig c;
  // The observer DARE is not preceded by the library's PBH pre-check (for the stable G_1 of an
  // identification it tests no mode and changes no number): a given model's unobservable mode on
  // or outside the unit circle reaches the DARE, which reports "no stabilizing solution" (exit 1);
  // those strictly inside are rejected on entry by ReadGivenG1 (exit 2). See given_model.h.
  c.observer.riccati.check_pbh = false;
  config.Bind("surrogate", c.surrogate);
  config.Bind("surrogate.calibration", c.calibration);
  config.Bind("actuator", c.actuator);
  config.Bind("ident", c.ident);
  config.Bind("ident.frf_error", c.frf_error);
  config.Bind("place", c.recipe);
  config.Bind("observer", c.observer);
  config.Bind("estimator_check", c.estimator_check);
  config.Bind("sweep", c.sweep);
  config.Bind("inverse_lqr", c.inverse_lqr);
  config.Bind("clqr", c.clqr);
  config.Bind("fitted_offline", c.offline_fit);
  if (with_truth) config.Bind("truth", c.truth);
  config.Bind("margins", c.margins);
  config.CheckAllConsumed();
  for (const auto& label : c.offline_fit.rows) {
    bool known = false;
    for (const char* controller : {"linear", "clqr"}) {
      for (const char* mode : {"sim", "experiment"}) {
        for (size_t j = 1; j <= c.clqr.setpoints_um.size(); ++j) {
          known = known || label == SettlingLabel(controller, mode, j);
        }
      }
    }
    Require(known, config.Where("fitted_offline.rows"), label, "a settling.table label (controller_mode_move)");
  }
  Require(std::abs(c.recipe.sample_time_s - c.surrogate.sample_time_s) <= 1e-12 * c.surrogate.sample_time_s,
          config.Where("place.sample_time_s"), c.recipe.sample_time_s, "equal to surrogate.sample_time_s");
  // The margins' grid ends at the design's Nyquist (G_1 is at surrogate.sample_time_s); checked on entry.
  const double nyquist_hz = 0.5 / c.surrogate.sample_time_s;
  Require(c.margins.min_hz < nyquist_hz, config.Where("margins.min_hz"), c.margins.min_hz,
          fmt::format("below the Nyquist {:g} Hz of surrogate.sample_time_s", nyquist_hz));
  return c;
}

}  // namespace spm::lqr_stage
