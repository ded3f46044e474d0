#pragma once
// The bound configuration of `spm-lqr run`: every section, with the stage's own defaults where
// they differ from a library's (each said where it is set), read and cross-checked on entry.
#include <string>

#include "lqr_specs.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/design/lq/braker_pao_recipe.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/ident/validate.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/plants/npxy100a_stage.h"

namespace spm::lqr_stage {

/// Every section of the stage's config, bound.
struct LqrConfig {
  plants::StageSurrogateParams surrogate;            ///< [surrogate]
  plants::SurrogateCalibrationOptions calibration;   ///< [surrogate.calibration]
  ActuatorSpec actuator;                             ///< [actuator]
  IdentSpec ident;                                   ///< [ident]
  ident::ModelComparisonOptions frf_error;           ///< [ident.frf_error]: band of the model-versus-truth FRF error
  design::PoleRecipeOptions recipe;                  ///< [place]
  design::ObserverOptions observer;                  ///< [observer], and its DARE options [observer.riccati]
  EstimatorCheckSpec estimator_check;                ///< [estimator_check]
  SweepSpec sweep;                                   ///< [sweep]
  design::InverseLqrOptions inverse_lqr;             ///< [inverse_lqr]
  ClqrSpec clqr;                                     ///< [clqr]
  OfflineFitSpec offline_fit;                        ///< [fitted_offline]
  TruthSpec truth;                                   ///< [truth]: bound for `spm-lqr design` only
  pipeline::LoopMarginsOptions margins;              ///< [margins]: grid and |S| limit of the loop margins
  /// The settling band of Table I (the library's 1 %, as the sweep and the slew calibration use
  /// it), passed on explicitly wherever the stage simulates or plots settling (not a config key).
  design::TrackingSimOptions tracking_sim;
};

/// Binds every section of `config` (Config::Bind: defaults, types, Validate()), then checks
/// CheckAllConsumed, that each fitted_offline.rows entry is a settling.table label
/// (SettlingLabel of linear/clqr, sim/experiment, move 1..#setpoints) and that
/// place.sample_time_s equals surrogate.sample_time_s (1e-12 relative). [truth] is bound only
/// when `with_truth` (`spm-lqr design`; elsewhere a [truth] key is unknown and the resolved
/// config of `run` and `experiment` has no such section). Stage defaults:
/// ident.frf_error.max_freq_hz = 5000 Hz, observer.riccati.check_pbh = false (see lqr_config.cpp).
/// Throws InputError naming the config key.
LqrConfig BindLqrConfig(pipeline::Config& config, bool with_truth = false);

/// The label of a Table I row (settling.table): controller_mode_move, e.g. "clqr_sim_1".
std::string SettlingLabel(const std::string& controller, const std::string& mode, size_t move);

}  // namespace spm::lqr_stage
