#pragma once
// G_1 given by a model file (`ident.model_file`) in place of the simulated identification: the
// reading with the checks of eq. (3)'s assumptions, and the errors of later design steps that
// name `ident.model_file` (the stage's input that broke them).
//
// Which failure of a given model is reported where (README "Troubleshooting"):
//  - on entry, exit 2: unreadable or malformed file, not SISO, a model that cannot be converted to
//    surrogate.sample_time_s (a real pole at z <= 0), D != 0, a delay (after the conversion's
//    rounding) other than 0 or surrogate.delay_samples, an unobservable mode strictly inside the unit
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
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/ident/frf.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/sim/errors.h"
#include "spm/sim/resample.h"
#include "spm/sim/state_space.h"

namespace spm::lqr_stage {

/// The "stage" of the results.json that `spm-lqr experiment` writes.
inline constexpr const char* kExperimentStageName = "spm-lqr experiment";

/// G_1 of a model file and how it came to the design's sample time.
struct GivenG1 {
  sim::StateSpace g1;              ///< discrete at the design's sample time, input_delay_samples = n_d, D = 0
  sim::ResampleResult conversion;  ///< sim::ResampleZoh of the file's model (converted = false: same sample time)
};

/// Reads G_1 from `spec.given` (pipeline::ReadSisoModelFile: SISO, errors naming
/// ident.model_file), checks at least one state, converts it to sample_time_s with
/// sim::ResampleZoh and spec.resample (a discrete model at another sample time: the ZOH inverse
/// by the matrix logarithm, then c2d; a continuous one: c2d; its delay rounded to whole
/// samples; errors "... (converting to surrogate.sample_time_s)"), and checks the converted
/// model: D = 0 (G_1 = {A, B, C, 0}, eq. (3)), input_delay_samples 0 or delay_samples, and every
/// mode with |z| < 1 - boundary_tol observable through C (sim::UnobservableModes with pbh_tol).
/// Returns G_1 with input_delay_samples = delay_samples (n_d of the surrogate, whatever the file
/// said) and the conversion. Preconditions: spec.given.model_file non-empty. Throws InputError
/// with where "<config key ident.model_file> (<file and field>)" and the offending value;
/// NumericalError of the matrix logarithm (sim::D2cZoh).
GivenG1 ReadGivenG1(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s, int delay_samples,
                    double pbh_tol, double boundary_tol);

/// Reads the measured FRF of `spec.frf_file` (Config::ResolvePath) with ident::ReadFrfCsv and
/// spec.frf, and checks that at least 2 of its points lie in (0, 0.5 / sample_time_s] (the
/// margins use those). Preconditions: spec.frf_file non-empty. Throws InputError with where
/// "<config key ident.frf_file> (<the reader's where, or the path>)" (missing or malformed file,
/// fewer than 2 points below Nyquist).
ident::FrfData ReadGivenFrf(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s);

/// The truth of `spm-lqr design` (truth.model_file) and what came with it.
struct GivenTruth {
  /// Discrete SISO at the design's sample time with its own delay: the file's model, or the ZOH
  /// sampling (sim::C2dZoh) of a continuous one with the design's n_d (model-versus-truth FRF,
  /// poles, estimator check).
  sim::StateSpace truth;
  /// What the experiment columns run on: `truth` (discrete), or the continuous model through CVODE
  /// ([truth.cvode]) behind n_d whole samples of input delay.
  design::TrackingPlant plant;
  bool continuous = false;                  ///< the file's model is continuous
  std::optional<pipeline::Json> surrogate;  ///< results surrogate of a `spm-lqr experiment` run, else none
  bool calibrated = false;                  ///< that run calibrated the surrogate (its surrogate.calibration.enabled)
};

/// Reads the truth from `spec.file` (pipeline::ReadSisoModelFile: SISO, errors naming
/// truth.model_file) and checks it: at least one state; discrete with ts_s = sample_time_s (1e-12
/// relative), or continuous (time in s) with D = 0 (the loop samples y before it applies u), then
/// run with delay_samples (the design's n_d) of input delay. When the file is the results.json of
/// `spm-lqr experiment` (its "stage"), its surrogate object (SurrogateCalibrationJson) and whether
/// that run calibrated are returned too. Preconditions: spec.file.model_file non-empty. Throws
/// InputError with where "<config key truth.model_file> (<file and field>)" and the offending
/// value (missing or malformed file, no such key, a malformed model, a surrogate object that is
/// not one of an experiment run: table, targets, calibration.solver).
GivenTruth ReadGivenTruth(const pipeline::Config& config, const TruthSpec& spec, double sample_time_s,
                          int delay_samples);

/// results truth of `spm-lqr design`: model_file, model_key, kind (discrete / continuous),
/// simulation (how the experiment columns ran), delay_samples and, for a continuous truth, the
/// CVODE options.
pipeline::Json GivenTruthJson(const GivenTruth& truth, const TruthSpec& spec, const pipeline::Config& config);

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
