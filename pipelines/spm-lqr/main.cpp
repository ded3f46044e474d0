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
  return spm::pipeline::RunStage("spm-lqr", app, argc, argv, [&] {
    if (run->parsed()) spm::lqr_stage::RunLqr(run_options);
  });
}
