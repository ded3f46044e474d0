// spm-image: simulated STM images of HOPG from tracked trajectories, atom-spacing statistics
// (Zou & Devasia 2004, Sec. IV-C, eq. (31), Table I), the default or `spm-image stm`; simulated
// AFM images of a calibration grating from measured x tracking and their distortion
// (Aridogan, Shan & Leang 2009, Sec. 5.1, Fig. 14), `spm-image afm`.
#include "afm_command.h"
#include "image_command.h"
#include "zscan_command.h"
#include "spm/pipeline/stage.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-image: simulated constant-height STM images of HOPG from tracked trajectories, "
               "atom-spacing statistics (Zou & Devasia 2004, eq. (31), Table I) [default, or `stm`]; "
               "simulated AFM images from measured x tracking, RMS and SSIM distortion "
               "(Aridogan, Shan & Leang 2009, Fig. 14) [`afm`]",
               "spm-image"};
  app.require_subcommand(0, 1);
  // Without a subcommand the STM study runs as before; --out is then checked in the body, since
  // a required top-level option would also be demanded before a subcommand.
  spm::pipeline::CommonOptions default_options;
  spm::pipeline::AddCommonOptions(app, default_options, /*out_required=*/false);
  spm::pipeline::CommonOptions stm_options;
  auto* stm = app.add_subcommand("stm", "STM images of HOPG from trajectories.csv of spm-preview ([image] sections; the default)");
  spm::pipeline::AddCommonOptions(*stm, stm_options);
  spm::pipeline::CommonOptions afm_options;
  auto* afm = app.add_subcommand("afm", "AFM images of a calibration grating from spm-rc's tracking trajectories, RMS and SSIM ([afm_image] sections)");
  spm::pipeline::AddCommonOptions(*afm, afm_options);
  spm::pipeline::CommonOptions zscan_options;
  auto* zscan = app.add_subcommand("zscan", "z scan of a measured AFM height image by a feedback loop over line rates, "
                                            "error in % of the levelled peak-to-valley ([zscan], [scan], [comparison] sections)");
  spm::pipeline::AddCommonOptions(*zscan, zscan_options);
  return spm::pipeline::RunStage("spm-image", app, argc, argv, [&] {
    if (stm->parsed() || afm->parsed() || zscan->parsed()) {
      for (const CLI::Option* o : app.get_options()) {
        if (o->count() > 0) {
          throw spm::InputError("bad command line", "arguments",
                                o->get_name() + " before the subcommand (common options go after it)");
        }
      }
      if (stm->parsed()) spm::image_stage::RunImage(stm_options);
      if (afm->parsed()) spm::image_stage::RunAfmImage(afm_options);
      if (zscan->parsed()) spm::image_stage::RunZScan(zscan_options);
      return;
    }
    if (default_options.out_dir.empty()) throw spm::InputError("bad command line", "arguments", "--out is required");
    spm::image_stage::RunImage(default_options);
  });
}
