// spm-preview: optimal inverse, root locus, preview bounds and preview sweeps (Zou & Devasia).
#include "spm/pipeline/stage.h"
#include "preview_commands.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-preview: preview-based optimal inversion (Zou & Devasia 2004)", "spm-preview"};
  app.require_subcommand(1);
  spm::pipeline::CommonOptions model_options;
  auto* model = app.add_subcommand("model", "realize SISO models given as ZPK in [model.<axis>]: poles, zeros, DC gain, Bode data");
  spm::pipeline::AddCommonOptions(*model, model_options);
  spm::pipeline::CommonOptions analyze_options;
  auto* analyze = app.add_subcommand("analyze", "optimal inverse, root locus, preview bounds and sweeps, Fig. 7 inputs and trajectories.csv for [model.x], [model.y]");
  spm::pipeline::AddCommonOptions(*analyze, analyze_options);
  return spm::pipeline::RunStage("spm-preview", app, argc, argv, [&] {
    if (model->parsed()) spm::preview_stage::RunModel(model_options);
    if (analyze->parsed()) spm::preview_stage::RunAnalyze(analyze_options);
  });
}
