// spm-rc on a given plant: the design model from plant.model_file (converted to the RC sample
// time), the truth plant from truth.model_file, and the models of every section (MakeRcModels).
#include <fmt/format.h>

#include "rc_results.h"
#include "spm/pipeline/json_io.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/resample.h"

namespace spm::rc_stage {

using pipeline::Json;

namespace {

/// A SISO model from a model file of the config: `file_key` names the key (e.g.
/// "plant.model_file"); every error names it, the file and the model's field.
/// plant.output_sign multiplies its output (C, D).
sim::StateSpace ReadSisoModel(const pipeline::Config& cfg, const std::string& file_key, const std::string& file,
                              const std::string& model_key, int output_sign) {
  const std::string path = cfg.ResolvePath(file).string();
  const std::string key_where = cfg.Where(file_key);
  sim::StateSpace g;
  try {
    g = pipeline::ReadModelFile(path, model_key);
  } catch (const InputError& e) {
    throw e.WithWhere(key_where + " (" + e.Where() + ")");
  }
  const std::string model = path + (model_key.empty() ? "" : ": " + model_key);
  Require(g.NumInputs() == 1 && g.NumOutputs() == 1, key_where + " (" + model + ": b, c)",
          fmt::format("{} inputs, {} outputs", g.NumInputs(), g.NumOutputs()), "SISO model");
  g.C *= static_cast<double>(output_sign);
  g.D *= static_cast<double>(output_sign);
  return g;
}

/// The given design model at T_s: ResampleZoh (errors naming plant.model_file), delay appended.
void LoadGivenDesignModel(const StageInputs& in, RcModels& m) {
  const sim::StateSpace g = ReadSisoModel(in.config, "plant.model_file", in.given.model_file, in.given.model_key,
                                          in.given.output_sign);
  try {
    m.conversion = sim::ResampleZoh(g, in.plant.sample_time_s, in.given.resample);
  } catch (const InputError& e) {
    throw InputError(e.What() + " (converting to plant.sample_time_s)",
                     in.config.Where("plant.model_file") + " (" + e.Where() + ")", e.Value());
  }
  m.given = true;
  m.given_states = m.conversion.model.NumStates();
  m.gp = sim::AppendDelayStates(m.conversion.model);
}

/// The truth plant of truth.model_file, continuous (CVODE); a discrete one without delay through
/// D2cZoh. Throws InputError naming truth.model_file.
sim::StateSpace LoadTruthModel(const StageInputs& in) {
  const sim::StateSpace g = ReadSisoModel(in.config, "truth.model_file", in.truth_model.model_file,
                                          in.truth_model.model_key, in.given.output_sign);
  const std::string where = in.config.Where("truth.model_file");
  if (!g.IsDiscrete()) return g;
  Require(g.input_delay_samples == 0, where, g.input_delay_samples,
          "a continuous truth model, or a discrete one without input delay (converted by d2c)");
  try {
    return sim::D2cZoh(g, in.given.resample);
  } catch (const InputError& e) {
    throw e.WithWhere(where + " (" + e.Where() + ")");
  }
}

}  // namespace

RcModels MakeRcModels(StageInputs& in) {
  RcModels m;
  if (in.given.model_file.empty()) {
    m.gp = plants::RcPlantDiscrete(in.plant);
  } else {
    LoadGivenDesignModel(in, m);
    m.has_truth = in.truth_model.surrogate;  // else the truth rows run on the design model (or truth.model_file)
  }
  if (m.has_truth) m.gc = plants::RcPlantContinuous(in.plant);
  if (!in.truth_model.model_file.empty()) {
    m.gc = LoadTruthModel(in);
    m.has_truth = true;
  }
  if (in.pid_design.design == design::PidDesignMethod::kPhaseMargin) {
    m.pid_given = in.pid;
    m.pid_design = DesignRcPid(in, m.gp);
    in.pid = m.pid_design->pid;
  }
  m.T = design::PidLoopStateSpace(m.gp, in.pid);
  try {
    m.assumption2 = design::RequireAssumption2(m.T, "pid");
  } catch (const InputError& e) {
    throw e.WithWhere(in.config.Where("pid"));
  }
  return m;
}

Json GivenPlantResults(const StageInputs& in, const RcModels& m) {
  const sim::ResampleResult& c = m.conversion;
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
  conv["delay_rule"] = "rounded to the nearest whole sample of plant.sample_time_s; the residual is dropped";
  Json pl = Json::object();
  pl["model_file"] = in.given.model_file;
  pl["model_key"] = in.given.model_key;
  pl["output_sign"] = in.given.output_sign;
  pl["order"] = m.given_states;
  pl["states_with_delay"] = m.gp.NumStates();
  pl["dc_gain_v_per_v"] = sim::DcGain(m.gp)(0, 0);
  pl["sensor_um_per_v"] = in.plant.sensor_um_per_v;
  pl["sample_time_s"] = in.plant.sample_time_s;
  pl["conversion"] = conv;
  if (!in.truth_model.model_file.empty()) {
    pl["truth"] = in.truth_model.model_file;
  } else if (m.has_truth) {  // truth.surrogate
    pl["truth"] = "the surrogate G(s) of [plant] (truth.surrogate)";
    pl["truth_continuous_poles_rad_per_s"] = pipeline::ComplexListToJson(sim::Poles(m.gc));
  } else {
    pl["truth"] = "none: the truth runs use the linear design model (no truth.model_file)";
  }
  return pl;
}

}  // namespace spm::rc_stage
