// `spm-rc experiment`: stage 1 of the afm_rc pipeline (studies/afm_rc/study.mk): the swept-sine
// experiment on the calibrated surrogate, whose frf.csv spm-ident identifies the design model
// from (Sec. 4.2, Fig. 6: the paper fits its 12th-order model to the measured FRF).
#include "rc_stage.h"
#include "spm/pipeline/fields.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/swept_sine_outputs.h"

namespace spm::rc_stage {

namespace {

/// The checks of an experiment run that the binding does not make (nothing is written on bad
/// input). Throws InputError naming the config key.
void CheckExperimentInputs(const StageInputs& in) {
  const auto& cfg = in.config;
  Require(in.given.file.model_file.empty(), cfg.Where("plant.model_file"), in.given.file.model_file,
          "empty for spm-rc experiment (it measures the surrogate of [plant]; a design model is spm-rc's input)");
  Require(in.truth_model.file.model_file.empty(), cfg.Where("truth.model_file"), in.truth_model.file.model_file,
          "empty for spm-rc experiment (it measures the surrogate of [plant])");
  Require(in.experiment.has_value(), cfg.Where("experiment"), "none",
          "an [experiment] table for spm-rc experiment (freq_min_hz, freq_max_hz, points; [experiment.sine], "
          "[experiment.estimate])");
  const double nyquist_hz = 0.5 / in.plant.sample_time_s;
  Require(in.experiment->grid.freq_max_hz < nyquist_hz, cfg.Where("experiment.freq_max_hz"),
          in.experiment->grid.freq_max_hz, "below the Nyquist 1 / (2 plant.sample_time_s)");
  Require(in.experiment->estimate.num_blocks >= 2, cfg.Where("experiment.estimate.num_blocks"),
          in.experiment->estimate.num_blocks, ">= 2 for spm-rc experiment (frf.csv carries the coherence of the blocks)");
}

}  // namespace

void RunExperiment(const pipeline::CommonOptions& options) {
  const StageInputs in = LoadInputs(options);
  CheckExperimentInputs(in);
  pipeline::Progress progress("spm-rc", "experiment", 1, options.quiet);
  pipeline::OutputDir out(options.out_dir);
  pipeline::Json results = pipeline::StartResults("spm-rc experiment", in.config.Resolved());

  // The linear surrogate G_p(z) (ZOH of G(s), the delay inside as its Pade all-pass): the small
  // sines of an analyzer measurement, without the hysteresis and creep of the truth runs.
  const sim::StateSpace truth = plants::RcPlantDiscrete(in.plant);
  const ExperimentInputs& e = *in.experiment;
  const ident::FrfEstimate estimate = ident::SweptSineExperiment(truth, e.grid, e.sine, e.estimate, options.Threads());
  out.AddCsv("frf.csv", pipeline::FrfCsvTable(estimate.frf));
  out.AddFile("truth_model.json", pipeline::ModelToJson(truth).dump(2) + "\n");
  results["truth_model"] = pipeline::ModelToJson(truth);
  results["experiment"] = pipeline::ExperimentSummaryJson(estimate, truth, e.estimate.num_blocks);
  results["plant"] = pipeline::OptionsToJson(in.plant);
  out.Commit(results);
  progress.Update(1);
  progress.Finish();
}

}  // namespace spm::rc_stage
