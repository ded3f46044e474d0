#pragma once
// The sections of `spm-lqr run` (run_lqr.h), one builder each: it calls the libraries, adds its
// part of results.json and queues its CSV figures. RunLqr calls them in order; `spm-lqr
// experiment` the first two (calibration, ExperimentOnTruth), `spm-lqr design` the rest
// (DesignAndTrack, WriteSurrogate).
#include <optional>
#include <string>

#include "given_model.h"
#include "lqr_config.h"
#include "spm/design/lq/clqr_moves.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/ident/frf.h"
#include "spm/ident/frf_estimate.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/plants/npxy100a_stage.h"
#include "spm/sim/actuators.h"
#include "spm/sim/resample.h"

namespace spm::lqr_stage {

using pipeline::Json;

/// G_1 and G_2 of the design: identified (swept sines on the truth, FRF estimate, then
/// ident::IdentifyModel) or given (ident.model_file; then era_order 0 and frf is what
/// ident.frf_file holds, or empty).
struct Identified {
  ident::FrfData frf;  ///< the measured FRF G_1 was identified from (empty for a given model without ident.frf_file)
  sim::StateSpace g1;  ///< with input_delay_samples = n_d, D = 0
  sim::StateSpace g2;  ///< delay states appended
  int era_order = 0;
  std::string refine_status = "not_run";
  sim::ResampleResult conversion;  ///< given G_1: how it came to the design's sample time (results ident.conversion)
};

/// The simulated swept-sine experiment on `truth` (ident::SweptSineExperiment on the log grid of
/// spec, amplitude, settling (at least 20 periods), periods, noise and seed of spec, FRF estimate
/// with spec.num_blocks): the measured FRF with coherence. Throws InputError (freq_max_hz at or
/// above Nyquist, options).
ident::FrfEstimate ExperimentOnTruth(const sim::StateSpace& truth, const IdentSpec& spec);

/// The simulated experiment on `truth` (ExperimentOnTruth: swept sines on the log grid of spec, FRF estimate with
/// spec.num_blocks) and ident::IdentifyModel with the known delay truth.input_delay_samples, ERA
/// of order spec.order on a spec.hankel_size square Hankel matrix, Refine (defaults) when
/// spec.refine. G_1 = {A, B, C, 0} (eq. (21)) with n_d, G_2 = AppendDelayStates(G_1).
/// Throws InputError (freq_max_hz at or above Nyquist, options), NumericalError (refinement failed).
Identified IdentifyOnTruth(const sim::StateSpace& truth, const IdentSpec& spec);

/// The given G_1 (ReadGivenG1, with n_d set) in place of the identification: G_2 appended, its
/// conversion kept, frf the measured FRF it was identified from (ReadGivenFrf of ident.frf_file) or empty.
Identified FromGivenModel(const GivenG1& given, const std::optional<ident::FrfData>& frf = std::nullopt);

/// results model_g1, model_g2, ident (source, orders, poles and zeros, the model-versus-truth FRF
/// error ident.max_rel_frf_error over c.frf_error on a 400-point log grid of [ident]'s band; for
/// a given G_1 its file and ident.conversion, pipeline::ConversionToJson);
/// bode_ident_vs_truth.csv, frf_measured.csv (identified only). `model_where`: "" = identified.
void WriteIdentification(const Identified& id, const sim::StateSpace& truth, const LqrConfig& c,
                         const pipeline::Config& config, const std::string& model_where, Json& results,
                         pipeline::OutputDir& out);

/// Integral augmentation G_3 of G_2 (8)-(12), the III-B recipe on G_1 placed robustly on
/// (Phi_aug, Gamma_aug); results place, pole_zero_g3*.csv. Returns the placement (K_aug).
/// Throws what the library throws, re-thrown naming ident.model_file for a given model.
design::PolePlacementResult PlaceRecipe(const Identified& id, const design::PoleRecipeOptions& recipe,
                                        const std::string& model_where, Json& results, pipeline::OutputDir& out);

/// The observer (dual LQR, Sec. III-B) and the estimator check (13) vs (19)-(20) on a random-input
/// record of the truth (Sec. III-A); results observer. Throws as PlaceRecipe.
design::ObserverDesign DesignObserverSection(const sim::StateSpace& g1, const sim::StateSpace& truth,
                                             const LqrConfig& c, const std::string& model_where, Json& results);

/// Linear feedback on the setpoint sequence, sim (G_1) and experiment (truth behind the actuator),
/// the first-step sweep of Fig. 5 and the slew limit the calibration finds for this controller.
struct LinearFeedback {
  design::ClosedLoopRun sim, experiment;
  design::StepSweepResult sweep;
  double slew_calibrated_v_per_sample = 0.0;
};

/// LinearFeedback of `controller`; step_response_linear.csv, slew_sweep.csv, results slew_threshold_um.
LinearFeedback RunLinearFeedback(const design::TrackingPlant& truth, const sim::Actuator& actuator,
                                 const design::TrackingController& controller, const LqrConfig& c, Json& results,
                                 pipeline::OutputDir& out);

/// results margins: the margins (pipeline::LoopMarginsRow) of the loop broken at the plant input,
/// L = K(z) G_1(z) z^-n_d with K the law's feedback from y (design::MeasurementFeedbackOf), row
/// `linear`, on G_1 over the [margins] grid and, when id.frf is not empty, on its points below
/// Nyquist (measured, measured_disagrees; measured_source = id.frf.source). Throws InputError (margins.min_hz not below Nyquist,
/// fewer than 2 measured points below it).
Json MarginsSection(const design::TrackingController& controller, const Identified& id, const LqrConfig& c,
                    const pipeline::Config& config);

/// Inverse LQR (37)-(39) of K_lqr placed on G_1 by the LQR recipe (Fig. 7): results inverse_lqr,
/// pole_zero_lqr*.csv. Throws as PlaceRecipe.
design::InverseLqrResult InverseLqrSection(const sim::StateSpace& g1, const LqrConfig& c,
                                           const std::string& model_where, Json& results, pipeline::OutputDir& out);

/// The constrained-LQR moves (design::SolveClqrMoves with (Q, R) of the inverse LQR) and their
/// tracking (34)-(35) switching after N, sim and experiment; results clqr, step_response_clqr.csv.
/// Throws NumericalError "infeasible QP: ..." (where clqr.setpoints_um[i]) when a setpoint's
/// u_ss is at or beyond the saturation, "constrained LQR failed" for another failed move.
struct ClqrTracking {
  design::ClosedLoopRun sim, experiment;
  std::vector<design::SetpointSegment> segments;  ///< the tracked moves (for the controller export)
};
ClqrTracking RunClqrTracking(const design::TrackingPlant& truth, const sim::Actuator& actuator,
                             const design::TrackingController& controller, const design::InverseLqrResult& inv,
                             const LqrConfig& c, const pipeline::Config& config, Json& results,
                             pipeline::OutputDir& out);

/// Table I mirror (settling.table), each row with its kind: fitted (linear_sim_1 when
/// `calibrated`: the surrogate calibration tuned real_pole_hz to it; or [fitted_offline]), else
/// derived.
Json SettlingJson(const LinearFeedback& linear, const ClqrTracking& clqr, const LqrConfig& c, bool calibrated);

/// The calibration's part of results surrogate (`spm-lqr experiment`, and `run` before the design
/// adds its part): params, calibration (NLopt outcome, free values, the slew limit on the truth
/// design, solver report), hinf_loop, and the calibration's rows of table and targets.
Json SurrogateCalibrationJson(const plants::SurrogateCalibration& cal, const LqrConfig& c);

/// written_parameters (the slew limit written in [actuator] against the one this design
/// calibrates on the truth) and, given the calibration's part (SurrogateCalibrationJson, or the
/// surrogate object an experiment run wrote), results surrogate: that part with the design's
/// rows appended to table and targets (breakdown threshold, experiment settling, breakdown,
/// constrained-LQR settling against [paper.table1]) and the design's slew limits in calibration.
void WriteSurrogate(const std::optional<Json>& calibration, const LinearFeedback& linear, const ClqrTracking& clqr,
                    const LqrConfig& c, const pipeline::Config& config, Json& results);

/// What the design part of `run` and `design` (DesignAndTrack) designed and simulated.
struct DesignOutcome {
  design::PolePlacementResult place;     ///< III-B placement on G_3 (K_aug)
  design::ObserverDesign observer;       ///< L_1 of the dual LQR
  design::TrackingController controller; ///< G_1, L_1 and K split
  LinearFeedback linear;
  design::InverseLqrResult inverse_lqr;
  ClqrTracking clqr;
};

/// Steps 2-7 of run_lqr.h on G_1 (`id`) with `truth` as the experiment's plant: identification
/// results, placement, observer, linear feedback and sweep, inverse LQR, constrained LQR and
/// tracking, settling.table (SettlingJson with `calibrated`), written into `results` and `out` in
/// that order; progress steps 2-6. `truth` (discrete, its own delay) is compared with G_1 and
/// drives the estimator check; the experiment columns (linear feedback, sweep, slew calibration,
/// constrained-LQR tracking) run on `experiment` (`truth` itself, or a continuous truth through
/// CVODE whose ZOH sampling `truth` is). Throws what the sections throw.
DesignOutcome DesignAndTrack(const Identified& id, const sim::StateSpace& truth, const design::TrackingPlant& experiment,
                             const LqrConfig& c,
                             const pipeline::Config& config, const std::string& model_where, bool calibrated,
                             pipeline::Progress& progress, Json& results, pipeline::OutputDir& out);

}  // namespace spm::lqr_stage
