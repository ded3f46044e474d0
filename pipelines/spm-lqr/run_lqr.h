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

}  // namespace spm::lqr_stage
