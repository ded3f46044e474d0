// `spm-lqr experiment` and `spm-lqr design` (run_lqr.h): `run` as stages, with spm-ident between.
#include <optional>

#include "given_model.h"
#include "lqr_config.h"
#include "lqr_controllers.h"
#include "lqr_json.h"
#include "lqr_sections.h"
#include "run_lqr.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/swept_sine_outputs.h"

namespace spm::lqr_stage {

void RunLqrExperiment(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  const LqrConfig c = BindLqrConfig(config);
  Require(!c.ident.given.Given(), config.Where("ident.model_file"), c.ident.given.model_file,
          "empty for spm-lqr experiment (a given G_1 is spm-lqr design's input)");
  Require(c.ident.frf_file.empty(), config.Where("ident.frf_file"), c.ident.frf_file,
          "empty for spm-lqr experiment (it measures the FRF; spm-lqr design takes it)");
  Require(c.ident.num_blocks >= 2, config.Where("ident.num_blocks"), c.ident.num_blocks,
          ">= 2 for spm-lqr experiment (frf.csv carries the coherence of the blocks)");
  pipeline::Progress progress("spm-lqr", "experiment", 2, options.quiet);
  Json results = pipeline::StartResults(kExperimentStageName, config.Resolved());
  pipeline::OutputDir out(options.out_dir);

  const plants::SurrogateCalibration cal =
      plants::CalibrateSurrogate(c.surrogate, c.recipe, c.calibration, c.actuator.u_max_v);
  const sim::StateSpace truth = plants::BuildStageSurrogate(cal.params);
  progress.Update(1);

  const ident::FrfEstimate estimate = ExperimentOnTruth(truth, c.ident);
  out.AddCsv("frf.csv", pipeline::FrfCsvTable(estimate.frf));
  out.AddFile("truth_model.json", pipeline::ModelToJson(truth).dump(2) + "\n");
  results["truth_model"] = pipeline::ModelToJson(truth);
  results["experiment"] = pipeline::ExperimentSummaryJson(estimate, truth, c.ident.num_blocks);
  results["surrogate"] = SurrogateCalibrationJson(cal, c);
  out.Commit(results);
  progress.Update(2);
  progress.Finish();
}

void RunLqrDesign(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  const LqrConfig c = BindLqrConfig(config, /*with_truth=*/true);
  Require(c.ident.given.Given(), config.Where("ident.model_file"), "\"\"",
          "a model file for spm-lqr design (the spm-ident results.json, key model_g1)");
  const std::string model_where = config.Where("ident.model_file");
  const GivenG1 g1 = ReadGivenG1(config, c.ident, c.surrogate.sample_time_s, c.surrogate.delay_samples,
                                         c.observer.riccati.pbh_tol, c.observer.riccati.boundary_tol);
  const std::optional<ident::FrfData> given_frf =
      c.ident.frf_file.empty() ? std::nullopt : std::optional(ReadGivenFrf(config, c.ident, c.surrogate.sample_time_s));
  std::optional<GivenTruth> given_truth;
  if (c.truth.file.Given()) {
    given_truth = ReadGivenTruth(config, c.truth, c.surrogate.sample_time_s, c.surrogate.delay_samples);
  }

  pipeline::Progress progress("spm-lqr", "design", 7, options.quiet);
  Json results = pipeline::StartResults("spm-lqr design", config.Resolved());
  pipeline::OutputDir out(options.out_dir);
  progress.Update(1);

  // Without a truth the experiment columns run on G_1 itself (behind the actuator limits).
  const Identified id = FromGivenModel(g1, given_frf);
  const sim::StateSpace& truth = given_truth ? given_truth->truth : id.g1;
  const design::TrackingPlant experiment = given_truth ? given_truth->plant : design::TrackingPlant(id.g1);
  if (given_truth) results["truth"] = GivenTruthJson(*given_truth, c.truth, config);
  const bool calibrated = given_truth && given_truth->surrogate && given_truth->calibrated;
  const DesignOutcome design =
      DesignAndTrack(id, truth, experiment, c, config, model_where, calibrated, progress, results, out);
  WriteSurrogate(given_truth ? given_truth->surrogate : std::nullopt, design.linear, design.clqr, c, config, results);
  results["controllers"] =
      WriteLqrControllers(design.controller, design.clqr.segments, c, "spm-lqr design", options.config_path, out);
  out.Commit(results);
  progress.Update(7);
  progress.Finish();
}

}  // namespace spm::lqr_stage
