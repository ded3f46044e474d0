#pragma once
// Subcommands of spm-preview.
#include "spm/pipeline/stage.h"

namespace spm::preview_stage {

/// `spm-preview model`: for each [model.<axis>] ZPK table, the minimal realization, its poles,
/// transmission zeros, DC gain and Bode data (bode_<axis>.csv) over [bode].
void RunModel(const pipeline::CommonOptions& options);

}  // namespace spm::preview_stage
