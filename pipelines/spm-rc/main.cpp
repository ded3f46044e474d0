// spm-rc: plug-in repetitive control with phase leads for the AFM piezotube (Aridogan, Shan &
// Leang 2009): analysis (Fig. 8, eqs. (9), (12), Table 1), tracking (Table 2, Figs. 10, 12), the
// trajectories for spm-image (Fig. 14) and the grid sweep; `calibrate`, `experiment` and `merge`
// subcommands.
#include "rc_stage.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-rc: plug-in repetitive control with phase leads (Aridogan, Shan & Leang 2009). Without a "
               "subcommand: analysis, tracking, trajectories and the grid sweep of the config",
               "spm-rc"};
  app.require_subcommand(0, 1);
  spm::pipeline::CommonOptions main_options;
  spm::pipeline::AddCommonOptions(app, main_options, /*out_required=*/false);
  std::string shard;
  app.add_option("--shard", shard, "run only slice i of n of the sweep (0 <= i < n, contiguous blocks of the grid); "
                                   "join the slices with `spm-rc merge`");
  spm::pipeline::CommonOptions calibrate_options;
  auto* calibrate = app.add_subcommand(
      "calibrate", "NLopt calibration of the surrogate [plant] against [calibration.targets]; writes "
                   "calibrated_plant.toml to paste into the study TOML");
  spm::pipeline::AddCommonOptions(*calibrate, calibrate_options);
  spm::pipeline::CommonOptions experiment_options;
  auto* experiment = app.add_subcommand(
      "experiment", "the swept-sine experiment ([experiment]) on the surrogate of [plant]; writes frf.csv (spm-ident's "
                    "CSV format, with coherence) and truth_model.json");
  spm::pipeline::AddCommonOptions(*experiment, experiment_options);
  spm::pipeline::CommonOptions merge_options;
  std::vector<std::string> shard_dirs;
  auto* merge = app.add_subcommand("merge", "join the results of `spm-rc --shard i/n` runs into the sweep of one run");
  merge->add_option("--out", merge_options.out_dir, "where the merged results go")->required();
  merge->add_flag("--quiet", merge_options.quiet, "no progress output");
  merge->add_option("shards", shard_dirs, "the shard output folders (any order)")->required();
  return spm::pipeline::RunStage("spm-rc", app, argc, argv, [&] {
    if (calibrate->parsed()) {
      spm::rc_stage::RunCalibrate(calibrate_options);
    } else if (experiment->parsed()) {
      spm::rc_stage::RunExperiment(experiment_options);
    } else if (merge->parsed()) {
      spm::rc_stage::RunMerge(merge_options, shard_dirs);
    } else {
      if (main_options.out_dir.empty()) throw spm::InputError("missing option", "--out", "none");
      spm::rc_stage::RunMain(main_options, shard);
    }
  });
}
