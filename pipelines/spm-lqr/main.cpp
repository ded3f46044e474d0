// spm-lqr: identified AFM X-Y stage, pole placement with delay, observer, inverse LQR and
// constrained-LQR setpoint tracking (Braker & Pao). See run_lqr.h and studies/afm_clqr/.
#include "run_lqr.h"
#include "spm/pipeline/stage.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-lqr: pole placement, observer, inverse LQR and constrained-LQR setpoint tracking (Braker & Pao)",
               "spm-lqr"};
  app.require_subcommand(1);
  spm::pipeline::CommonOptions run_options;
  auto* run = app.add_subcommand(
      "run", "the whole pipeline: surrogate calibration, swept-sine experiment + ERA, pole placement, observer, "
             "linear feedback, step sweep, inverse LQR, constrained LQR, Table I");
  spm::pipeline::AddCommonOptions(*run, run_options);
  spm::pipeline::CommonOptions experiment_options;
  auto* experiment = app.add_subcommand(
      "experiment", "stage 1 of run: surrogate calibration and the swept-sine experiment on it; writes frf.csv "
                    "(for spm-ident) and truth_model.json");
  spm::pipeline::AddCommonOptions(*experiment, experiment_options);
  spm::pipeline::CommonOptions design_options;
  auto* design = app.add_subcommand(
      "design", "stage 3 of run: pole placement, observer, linear feedback, step sweep, inverse LQR, constrained LQR, "
                "Table I on ident.model_file (spm-ident's results), the experiment columns on truth.model_file");
  spm::pipeline::AddCommonOptions(*design, design_options);
  return spm::pipeline::RunStage("spm-lqr", app, argc, argv, [&] {
    if (run->parsed()) spm::lqr_stage::RunLqr(run_options);
    if (experiment->parsed()) spm::lqr_stage::RunLqrExperiment(experiment_options);
    if (design->parsed()) spm::lqr_stage::RunLqrDesign(design_options);
  });
}
