// spm-image: simulated STM images of HOPG from tracked trajectories, atom-spacing statistics
// (Zou & Devasia 2004, Sec. IV-C, eq. (31), Table I).
#include "image_command.h"
#include "spm/pipeline/stage.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-image: simulated constant-height STM images of HOPG from tracked trajectories, "
               "atom-spacing statistics (Zou & Devasia 2004, eq. (31), Table I)",
               "spm-image"};
  spm::pipeline::CommonOptions options;
  spm::pipeline::AddCommonOptions(app, options);
  return spm::pipeline::RunStage("spm-image", app, argc, argv,
                                 [&] { spm::image_stage::RunImage(options); });
}
