#pragma once
// The spm-ident flow: [frf] file or [experiment] (simulated swept sines on a truth model) ->
// delay removal [ident] -> ERA [ident] -> refinement [refine] -> validation [fit] -> results.
#include "spm/pipeline/stage.h"

namespace spm::ident_stage {

/// Runs the stage; throws InputError (exit 2) for bad input, NumericalError (exit 1) when the
/// refinement fails outright.
void RunIdent(const pipeline::CommonOptions& options);

}  // namespace spm::ident_stage
