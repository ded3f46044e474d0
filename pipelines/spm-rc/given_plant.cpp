// spm-rc on a given plant: the design model from plant.model_file (converted to the RC sample
// time), the truth plant from truth.model_file, and the models of every section (MakeRcModels).
#include <fmt/format.h>

#include "rc_results.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/model_file.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/resample.h"

namespace spm::rc_stage {

using pipeline::Json;

namespace {

/// A SISO model from the model file of `file_key` (pipeline::ReadSisoModelFile: every error names
/// the key, the file and the model's field); plant.output_sign multiplies its output (C, D).
pipeline::GivenModel ReadSignedModel(const StageInputs& in, const std::string& file_key,
                                     const pipeline::ModelFileSpec& spec) {
  pipeline::GivenModel g = pipeline::ReadSisoModelFile(in.config, file_key, spec);
  g.model.C *= static_cast<double>(in.given.output_sign);
  g.model.D *= static_cast<double>(in.given.output_sign);
  return g;
}

/// The given design model at T_s: ResampleZoh (errors naming plant.model_file), delay appended.
void LoadGivenDesignModel(const StageInputs& in, RcModels& m) {
  const pipeline::GivenModel g = ReadSignedModel(in, "plant.model_file", in.given.file);
  m.conversion = pipeline::ResampleGivenModel(g, in.plant.sample_time_s, "plant.sample_time_s", in.given.resample);
  m.given = true;
  m.given_states = m.conversion.model.NumStates();
  m.gp = sim::AppendDelayStates(m.conversion.model);
}

/// The truth plant of truth.model_file, continuous (CVODE); a discrete one without delay through
/// D2cZoh. Throws InputError naming truth.model_file.
sim::StateSpace LoadTruthModel(const StageInputs& in) {
  const sim::StateSpace g = ReadSignedModel(in, "truth.model_file", in.truth_model.file).model;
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
  if (in.given.file.model_file.empty()) {
    m.gp = plants::RcPlantDiscrete(in.plant);
  } else {
    LoadGivenDesignModel(in, m);
    m.has_truth = in.truth_model.surrogate;  // else the truth rows run on the design model (or truth.model_file)
  }
  if (m.has_truth) m.gc = plants::RcPlantContinuous(in.plant);
  if (!in.truth_model.file.model_file.empty()) {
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
  Json pl = Json::object();
  pl["model_file"] = in.given.file.model_file;
  pl["model_key"] = in.given.file.model_key;
  pl["output_sign"] = in.given.output_sign;
  pl["order"] = m.given_states;
  pl["states_with_delay"] = m.gp.NumStates();
  pl["dc_gain_v_per_v"] = sim::DcGain(m.gp)(0, 0);
  pl["sensor_um_per_v"] = in.plant.sensor_um_per_v;
  pl["sample_time_s"] = in.plant.sample_time_s;
  pl["conversion"] = pipeline::ConversionToJson(m.conversion, "plant.sample_time_s");
  if (!in.truth_model.file.model_file.empty()) {
    pl["truth"] = in.truth_model.file.model_file;
  } else if (m.has_truth) {  // truth.surrogate
    pl["truth"] = "the surrogate G(s) of [plant] (truth.surrogate)";
    pl["truth_continuous_poles_rad_per_s"] = pipeline::ComplexListToJson(sim::Poles(m.gc));
  } else {
    pl["truth"] = "none: the truth runs use the linear design model (no truth.model_file)";
  }
  return pl;
}

}  // namespace spm::rc_stage
