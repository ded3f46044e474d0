#pragma once
// A model handed to a stage as a file (pipeline::ModelFileSpec, issue 15 part 1): reading it with
// errors that name the config key, converting it to the stage's sample time (sim::ResampleZoh)
// with errors that name it too, and the results' record of that conversion. spm-lqr's
// ident/truth, spm-rc's plant/truth and spm-preview's model.<axis> read their files here.
#include <string>

#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/resample.h"
#include "spm/sim/state_space.h"

namespace spm::pipeline {

/// A model read from the file of a config key, and the names its errors use.
struct GivenModel {
  sim::StateSpace model;
  std::string key_where;  ///< config.Where(file_key), e.g. "--set ident.model_file"
  std::string source;     ///< the resolved path, and ": <model_key>" for a results.json
  std::string path;       ///< the resolved path
  /// "<key_where> (<source>: <field>)": the where of an error in one field of the model.
  std::string Where(const std::string& field) const { return key_where + " (" + source + ": " + field + ")"; }
};

/// Reads spec.model_file (Config::ResolvePath against the config file's folder), key
/// spec.model_key ("" = the file is the model object) with ReadModelFile, and checks that the
/// model is SISO. Preconditions: spec.model_file non-empty. Throws InputError: the reader's
/// (missing, malformed file, no such key, invalid model) with where "<key_where> (<reader's
/// where>)"; "SISO model" with where GivenModel::Where("b, c") and the value "N inputs, M outputs".
GivenModel ReadSisoModelFile(const Config& config, const std::string& file_key, const ModelFileSpec& spec);

/// sim::ResampleZoh of the given model to target_ts_s (s, > 0). Its InputErrors (a real pole at
/// z <= 0, invalid options) are re-thrown as "<what> (converting to <target_key>)" with where
/// "<key_where> (<the library's where>)", value unchanged; NumericalError passes unchanged.
sim::ResampleResult ResampleGivenModel(const GivenModel& given, double target_ts_s, const std::string& target_key,
                                       const sim::ResampleOptions& options);

/// The results' record of a conversion: converted, method, log_residual, frf_error_max_rel,
/// frf_error_rms_rel, frf_error_max_at_hz, frf_error_grid, delay_s, delay_samples,
/// residual_delay_s and delay_rule (rounded to the nearest whole sample of `target_key`).
Json ConversionToJson(const sim::ResampleResult& conversion, const std::string& target_key);

}  // namespace spm::pipeline
