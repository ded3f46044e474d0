// spm-ident: FRF estimation (or import) and ERA identification with refinement (Braker & Pao,
// Section II-B). See run_ident.h for the flow and studies/afm_z_frf/ for a study.
#include "run_ident.h"
#include "spm/pipeline/stage.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-ident: models from swept-sine FRF data via ERA and refinement", "spm-ident"};
  spm::pipeline::CommonOptions options;
  spm::pipeline::AddCommonOptions(app, options);
  return spm::pipeline::RunStage("spm-ident", app, argc, argv, [&] { spm::ident_stage::RunIdent(options); });
}
