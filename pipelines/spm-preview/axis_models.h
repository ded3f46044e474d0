#pragma once
// The SISO plant of each axis of spm-preview, given either as ZPK in [model.<axis>] (gain, zeros,
// poles: the study's units, s in rad/ms) or as a model file (model_file, model_key: a model object
// of the conventions, ts_s in seconds), for any axis name ([model.x], [model.y], [model.z], ...).
#include <optional>
#include <string>
#include <vector>

#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::preview_stage {

/// [model.<axis>] model_file / model_key: the plant from a model JSON file (issue 15, part 1), the
/// one spec of pipelines/common (spm/pipeline/model_spec.h).
using ModelFileSpec = pipeline::ModelFileSpec;

/// One axis's plant in the stage's time unit (ms): continuous (s in rad/ms) or discrete (ts_s
/// holds the sample time in ms, input_delay_samples the delay n_d of G = G_1 z^-n_d).
struct AxisModel {
  std::string axis;
  sim::StateSpace g;
  /// For a model file: results.model_source.<axis> (file, key, ts_s, time scaling); empty for ZPK.
  std::optional<pipeline::Json> source;
};

/// Binds every [model.<axis>] table (in the TOML's key order): a ZPK table (pipeline::ZpkSpec,
/// realized by sim::ZpkToStateSpace, unchanged) or a model-file table (ModelFileSpec). A model
/// file is read by pipeline::ReadModelFile and converted to ms: continuous A and B divided by 1000
/// (t_s = t_ms / 1000, so dx/dt_ms = (A x + B u) / 1000; C, D unchanged; poles in rad/ms =
/// poles in rad/s / 1000), discrete ts_s times 1000 (the sample time in ms; delay kept).
/// Throws InputError naming the key (model.<axis>.model_file, and the file and field): a table
/// with both ZPK keys and a model file, a missing or malformed file, a key naming no model, a
/// model that is not SISO or has no state, or an unstable plant (the bounded inverse of Lemma 6
/// and the preview analysis need a stable G: a pole with Re >= 0, resp. |z| >= 1).
std::vector<AxisModel> BindAxisModels(pipeline::Config& config);

}  // namespace spm::preview_stage
