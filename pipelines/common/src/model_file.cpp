#include "spm/pipeline/model_file.h"

#include <fmt/format.h>

#include "spm/sim/errors.h"

namespace spm::pipeline {

GivenModel ReadSisoModelFile(const Config& config, const std::string& file_key, const ModelFileSpec& spec) {
  GivenModel g;
  g.key_where = config.Where(file_key);
  g.path = config.ResolvePath(spec.model_file).string();
  g.source = g.path + (spec.model_key.empty() ? "" : ": " + spec.model_key);
  try {
    g.model = ReadModelFile(g.path, spec.model_key);
  } catch (const InputError& e) {
    throw e.WithWhere(g.key_where + " (" + e.Where() + ")");
  }
  Require(g.model.NumInputs() == 1 && g.model.NumOutputs() == 1, g.Where("b, c"),
          fmt::format("{} inputs, {} outputs", g.model.NumInputs(), g.model.NumOutputs()), "SISO model");
  return g;
}

sim::ResampleResult ResampleGivenModel(const GivenModel& given, double target_ts_s, const std::string& target_key,
                                       const sim::ResampleOptions& options) {
  try {
    return sim::ResampleZoh(given.model, target_ts_s, options);
  } catch (const InputError& e) {
    throw InputError(e.What() + " (converting to " + target_key + ")", given.key_where + " (" + e.Where() + ")",
                     e.Value());
  }
}

Json ConversionToJson(const sim::ResampleResult& c, const std::string& target_key) {
  Json conv = Json::object();
  conv["converted"] = c.converted;
  conv["method"] = c.converted ? "d2c by the matrix logarithm (ZOH inverse), c2d by ZOH" : "none (same sample time)";
  conv["log_residual"] = c.log_residual;
  conv["frf_error_max_rel"] = c.frf_error_max_rel;
  conv["frf_error_rms_rel"] = c.frf_error_rms_rel;
  conv["frf_error_max_at_hz"] = c.frf_error_max_at_hz;
  conv["frf_error_grid"] = fmt::format("{} uniform points f_k = k f_max / {}, f_max = {} Hz (the lower Nyquist)",
                                       c.grid_points, c.grid_points, c.grid_max_hz);
  conv["delay_s"] = c.delay.delay_s;
  conv["delay_samples"] = c.delay.delay_samples;
  conv["residual_delay_s"] = c.delay.residual_delay_s;
  conv["delay_rule"] = "rounded to the nearest whole sample of " + target_key + "; the residual is dropped";
  return conv;
}

}  // namespace spm::pipeline
