#pragma once
// `spm-preview analyze` on a discrete model file (issue 15, part 2): the optimal inverse of
// G = G_1 z^-n_d, its split about the unit circle, the root locus over rho in the z-plane, the
// preview analysis in samples and the E_i/E_o sweep with tp_samples (libdesign's discrete path).
#include <functional>

#include "analyze_common.h"
#include "axis_models.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/controller_export.h"
#include "spm/pipeline/output.h"
#include "spm/sim/resample.h"

namespace spm::preview_stage {

/// Where an axis writes: the config (for error locations), the output folder, results.json,
/// the progress step and the controllers of the run (the discrete path exports its inverse).
struct AnalyzeContext {
  const pipeline::Config& config;
  pipeline::OutputDir& out;
  pipeline::Json& results;
  const std::function<void()>& step;
  pipeline::ControllerSet& controllers;
};

/// The checks and the conversion of a discrete axis made before any axis runs: G_1 has no pole at
/// z = 0 (its para-conjugate G^T(1/z) needs A invertible: DiscreteParaConjugate), and a model
/// whose ts differs from the reference's h = 1 / (scan_rate_hz samples_per_period) (relative 1e-9)
/// is converted to h by sim::ResampleZoh (ZOH inverse by the matrix logarithm, ZOH at h; the delay
/// n_d ts rounded to whole samples of h, the rest dropped), reported as
/// model.source["resample"] (sample times, FRF error of the conversion, delay handling).
/// Throws InputError naming model.<axis>.model_file: a pole at z = 0, or one that cannot be
/// converted (a real pole at z < 0: no real logarithm); NumericalError (matrix logarithm).
void PutOnReferenceGrid(AxisModel& model, const design::RasterTrajectory& raster,
                        const sim::ResampleOptions& resample, const pipeline::Config& config);

/// [export] tp_samples >= n_d of a discrete axis (after PutOnReferenceGrid), checked before any
/// axis runs (tp_samples = -1, the rule, includes n_d). Throws InputError naming export.tp_samples.
void RequireExportPreviewCoversDelay(const AxisModel& model, const PreviewExportSpec& spec,
                                     const pipeline::Config& config);

/// The discrete path of one axis (model.g discrete, ts_s in ms): eq. (28) weights in z
/// (DiscreteZouDevasiaWeights), G_opt (DesignDiscreteOptimalInverse), the split about the unit
/// circle, the root locus over [root_locus] rho in z, the preview analysis and the sweep over
/// [preview].tp_ms rounded to whole samples (rows tp_ms = m h, tp_samples = m, e_i, e_o), the cases
/// and inputs_<axis>.csv. Fills results.<section>.<axis>; five progress steps. Throws InputError
/// naming model.<axis>.model_file (assumptions of the inverse).
AxisSignals AnalyzeDiscreteAxis(const AxisModel& model, const design::RasterTrajectory& raster,
                                const AnalyzeOptions& o, const AnalyzeContext& ctx);

}  // namespace spm::preview_stage
