#pragma once
// Subcommands of spm-preview.
#include <string>
#include <utility>
#include <vector>

#include "axis_models.h"
#include "spm/pipeline/model_spec.h"
#include "spm/pipeline/stage.h"

namespace spm::preview_stage {

/// `spm-preview model`: for each [model.<axis>] (ZPK or model file, BindAxisModels), the minimal realization, its poles,
/// transmission zeros, DC gain and Bode data (bode_<axis>.csv) over [bode].
void RunModel(const pipeline::CommonOptions& options);

}  // namespace spm::preview_stage

namespace spm::preview_stage {

/// `spm-preview analyze`: per axis of [model.<axis>] the optimal inverse (eq. (6)) at [weights],
/// its stable/unstable split (eqs. (17)-(18)), the root locus over rho (Lemma 4, Fig. 4), the
/// preview analysis (L_min, Remark 12, dominant pole, Lemma 7 bound), the E_i/E_o sweep over
/// [preview].tp_ms (eq. (30), Fig. 6) checked against the frequency-domain path, the inputs and
/// outputs of the Fig. 7 cases and trajectories.csv for spm-image (Table I).
void RunAnalyze(const pipeline::CommonOptions& options);

}  // namespace spm::preview_stage
