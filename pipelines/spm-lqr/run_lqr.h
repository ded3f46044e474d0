#pragma once
// `spm-lqr run` (Braker & Pao, studies/afm_clqr): the truth surrogate (calibrated with NLopt), a
// simulated swept-sine experiment and ERA -> G_1, G_2 (or G_1 from `ident.model_file`, checked on
// entry: given_model.h); integral augmentation and the III-B pole recipe placed robustly; the
// observer (dual LQR) and the delay-structured estimator check; linear feedback on the setpoint
// sequence on the identified model ("sim") and on the truth behind saturation and slew limit
// ("experiment"); the first-step sweep; inverse LQR; constrained LQR per move with the tracking
// law (34)-(35); the Table I mirror. Nothing is written on error.
#include "spm/pipeline/stage.h"

namespace spm::lqr_stage {

void RunLqr(const pipeline::CommonOptions& options);

/// `spm-lqr experiment` (the first stage of `run` split into stages): the surrogate calibration
/// and the simulated swept-sine experiment on the truth (ExperimentOnTruth, the [ident] keys of
/// the experiment). Writes frf.csv (spm-ident's FRF CSV: freq_hz, re, im, coherence, "%.17g"),
/// truth_model.json (the truth as a model object: discrete, ts_s, input_delay_samples) and
/// results truth_model, experiment (grid and coherence figures), surrogate (the calibration's
/// part, SurrogateCalibrationJson), which `spm-lqr design` carries on via truth.model_file.
void RunLqrExperiment(const pipeline::CommonOptions& options);

/// `spm-lqr design`: steps 2-7 of `run` (DesignAndTrack) on the G_1 of `ident.model_file`
/// (required here: the spm-ident results.json, key model_g1), the experiment columns on the truth
/// of `truth.model_file` (ReadGivenTruth; without one on G_1 itself behind the actuator), and
/// the surrogate table when the truth is an experiment run's. With the same config, the G_1 that
/// spm-ident identifies from the experiment's frf.csv, and that run's results.json as the
/// truth, every design number equals `run`'s (tests/pipelines/test_spm_lqr_stages.cpp).
/// Throws InputError (no ident.model_file; a model file missing, malformed or not fitting).
void RunLqrDesign(const pipeline::CommonOptions& options);

}  // namespace spm::lqr_stage
