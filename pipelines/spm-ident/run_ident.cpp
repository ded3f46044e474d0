#include "run_ident.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "ident_results.h"
#include "ident_specs.h"
#include "spm/ident/frf_csv.h"
#include "spm/ident/frf_estimate.h"
#include "spm/ident/frf_mat.h"
#include "spm/ident/identify.h"
#include "spm/ident/swept_sine_experiment.h"
#include "spm/ident/validate.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/swept_sine.h"

namespace spm::ident_stage {

namespace {

/// Reads the FRF file named in [frf] (.csv or .mat by extension).
ident::FrfData ReadFrfFile(const pipeline::Config& config, const FrfSourceSpec& spec) {
  if (spec.file.empty()) {
    throw InputError("no FRF file given and [experiment] not enabled", config.Where("frf.file"), "\"\"");
  }
  const std::string path = config.ResolvePath(spec.file).string();
  const ident::FrfReadOptions read = spec.ReadOptions();
  read.Validate();
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".csv") return ident::ReadFrfCsv(path, read);
  if (ext == ".mat") {
    ident::MatFields fields;
    fields.struct_path = spec.mat_path;
    fields.freq_field = spec.freq_field;
    fields.frf_field = spec.frf_field;
    fields.coherence_field = spec.coherence_field;
    fields.Validate();
    return ident::ReadFrfMat(path, fields, read);
  }
  throw InputError("unknown FRF file type (expected .csv or .mat)", config.Where("frf.file"), path);
}

/// The simulated experiment: the truth ZPK (continuous, rad/s) discretized by ZOH at ts_s with its
/// input delay, excited by swept sines, FRF estimated from the records.
struct Experiment {
  sim::StateSpace truth;
  ident::FrfEstimate estimate;
};

Experiment RunExperiment(const ExperimentSpec& spec, const pipeline::ZpkSpec& truth_spec,
                         const sim::SweptSineOptions& sine, const ident::FrfEstimateOptions& est,
                         double ts_s) {
  Experiment e;
  e.truth = sim::C2dZoh(sim::ZpkToStateSpace(truth_spec.ToZpk()), ts_s);
  e.truth.input_delay_samples = spec.delay_samples;
  const double nyquist_hz = 0.5 / ts_s;
  Require(spec.freq_max_hz < nyquist_hz, "ExperimentSpec::freq_max_hz", spec.freq_max_hz,
          "freq_max_hz < Nyquist = 1 / (2 ts_s)");
  const ident::ExcitationGrid grid{spec.freq_min_hz, spec.freq_max_hz, spec.points, spec.even_grid};
  e.estimate = ident::SweptSineExperiment(e.truth, grid, sine, est);
  return e;
}

}  // namespace

void RunIdent(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  FrfSourceSpec frf_spec;
  config.Bind("frf", frf_spec);
  ExperimentSpec experiment_spec;
  pipeline::ZpkSpec truth_spec;
  sim::SweptSineOptions sine;
  ident::FrfEstimateOptions estimate_options;
  config.Bind("experiment", experiment_spec);
  if (experiment_spec.enabled) {
    config.Bind("experiment.truth", truth_spec);
    config.Bind("experiment.sine", sine);
    config.Bind("experiment.estimate", estimate_options);
  }
  ident::DelayOptions delay_options;
  ident::EraOptions era_options;
  config.Bind("ident", delay_options);
  config.Bind("ident", era_options);
  RefineSwitch refine_switch;
  ident::RefineOptions refine_options;
  config.Bind("refine", refine_switch);
  config.Bind("refine", refine_options);
  FitSpec fit_spec;
  config.Bind("fit", fit_spec);
  config.CheckAllConsumed();

  const double ts_s = frf_spec.ts_s;
  pipeline::Progress progress("spm-ident", "identification", 3, options.quiet);
  std::optional<Experiment> experiment;
  ident::FrfData data;
  Eigen::VectorXd rel_std;
  if (experiment_spec.enabled) {
    experiment = RunExperiment(experiment_spec, truth_spec, sine, estimate_options, ts_s);
    data = experiment->estimate.frf;
    rel_std = experiment->estimate.rel_std;
  } else {
    data = ReadFrfFile(config, frf_spec);
  }
  progress.Update(1);

  ident::IdentificationOptions steps{delay_options, era_options, refine_switch.enabled, refine_options};
  const ident::IdentificationResult identified = ident::IdentifyModel(data, ts_s, steps, rel_std);
  progress.Update(2);

  ident::FitOptions fit_options;
  fit_options.min_freq_hz = fit_spec.band_hz[0];
  fit_options.max_freq_hz = fit_spec.band_hz[1];
  fit_options.weight_by_coherence = fit_spec.weight_by_coherence;
  IdentOutcome outcome{data, identified.delay, identified.era, identified.refined, identified.g1, identified.g2,
                       ident::ValidateModel(identified.g2, data, fit_options),
                       ident::ValidateModel(identified.era.g2, data, fit_options), fit_spec,
                       experiment ? std::optional<sim::StateSpace>(experiment->truth) : std::nullopt};
  pipeline::OutputDir out(options.out_dir);
  auto results = pipeline::StartResults("spm-ident", config.Resolved());
  WriteIdentResults(outcome, results, out);
  out.Commit(results);
  progress.Update(3);
  progress.Finish();
}

}  // namespace spm::ident_stage
