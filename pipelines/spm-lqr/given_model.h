#pragma once
// G_1 given by a model file (`ident.model_file`) in place of the simulated identification: the
// reading with the checks of eq. (3)'s assumptions, and the errors of later design steps that
// name `ident.model_file` (the stage's input that broke them).
//
// Which failure of a given model is reported where (README "Troubleshooting"):
//  - on entry, exit 2: unreadable or malformed file, wrong sample time, not SISO, D != 0, a delay
//    other than 0 or surrogate.delay_samples, an unobservable mode strictly inside the unit
//    circle (PBH test; the observer DARE would still have a stabilizing solution, eq. (13) would
//    just not see that mode);
//  - at the III-B placement, exit 2: (Phi_aug, Gamma_aug) of G_3 not controllable (PBH test of
//    design::PlacePoles);
//  - at the observer, exit 1: an unobservable mode on or outside the unit circle (within
//    RiccatiOptions::boundary_tol of it or beyond), for which the DARE of the dual problem has no
//    stabilizing solution; the DARE reports it with its own status (no_stabilizing_solution).
//    A pole at z = 1 is rejected before, by the steady-state computation (exit 2).
#include <optional>
#include <string>
#include <utility>

#include "lqr_specs.h"
#include "spm/ident/frf.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::lqr_stage {

/// The "stage" of the results.json that `spm-lqr experiment` writes.
inline constexpr const char* kExperimentStageName = "spm-lqr experiment";

/// Reads G_1 from `spec.model_file` (resolved by Config::ResolvePath against the config file's
/// folder), key `spec.model_key` ("" = the file is the model object), and checks it on entry:
/// discrete with ts_s = sample_time_s (1e-12 relative), SISO, D = 0 (G_1 = {A, B, C, 0},
/// eq. (3)), input_delay_samples 0 or delay_samples, and every mode with |z| < 1 - boundary_tol
/// observable through C (sim::UnobservableModes with pbh_tol). Returns G_1 with
/// input_delay_samples = delay_samples (n_d of the surrogate, whatever the file said).
/// Preconditions: spec.model_file non-empty. Throws InputError with where
/// "<config key ident.model_file> (<file and field>)" and the offending value.
sim::StateSpace ReadGivenG1(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s,
                            int delay_samples, double pbh_tol, double boundary_tol);

/// Reads the measured FRF of `spec.frf_file` (Config::ResolvePath) with ident::ReadFrfCsv and
/// spec.frf, and checks that at least 2 of its points lie in (0, 0.5 / sample_time_s] (the
/// margins use those). Preconditions: spec.frf_file non-empty. Throws InputError with where
/// "<config key ident.frf_file> (<the reader's where, or the path>)" (missing or malformed file,
/// fewer than 2 points below Nyquist).
ident::FrfData ReadGivenFrf(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s);

/// The truth of `spm-lqr design` (truth.model_file) and what came with it.
struct GivenTruth {
  sim::StateSpace truth;                    ///< discrete SISO at the design's sample time, its own delay
  std::optional<pipeline::Json> surrogate;  ///< results surrogate of a `spm-lqr experiment` run, else none
  bool calibrated = false;                  ///< that run calibrated the surrogate (its surrogate.calibration.enabled)
};

/// Reads the truth from `spec.model_file` (Config::ResolvePath), key `spec.model_key` ("" = the
/// file is the model object), and checks it: discrete with ts_s = sample_time_s (1e-12
/// relative), SISO, at least one state. When the file is the results.json of `spm-lqr
/// experiment` (its "stage"), its surrogate object (SurrogateCalibrationJson) and whether that
/// run calibrated are returned too. Preconditions: spec.model_file non-empty. Throws InputError
/// with where "<config key truth.model_file> (<file and field>)" and the offending value
/// (missing or malformed file, no such key, a malformed model, a surrogate object that is not
/// one of an experiment run: table, targets, calibration.solver).
GivenTruth ReadGivenTruth(const pipeline::Config& config, const TruthSpec& spec, double sample_time_s);

/// Runs the design step `step` (a callable) on G_1 and returns its result. When G_1 is a given
/// model (`model_where` = the config's place of ident.model_file; "" for an identified G_1), an
/// InputError or NumericalError of the step is re-thrown with where "<model_where> (<label>:
/// <the library's where>)", what and value unchanged (same exit code), so that the one-line
/// message names the model file and still says which function or key failed.
template <class Step>
decltype(auto) BlamingGivenModel(const std::string& model_where, const std::string& label, Step&& step) {
  if (model_where.empty()) return std::forward<Step>(step)();
  try {
    return std::forward<Step>(step)();
  } catch (const InputError& e) {
    throw e.WithWhere(model_where + " (" + label + ": " + e.Where() + ")");
  } catch (const NumericalError& e) {
    throw NumericalError(e.What(), model_where + " (" + label + ": " + e.Where() + ")", e.Value());
  }
}

}  // namespace spm::lqr_stage
