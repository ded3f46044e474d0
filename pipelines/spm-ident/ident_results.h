#pragma once
// results.json keys and CSV figures of spm-ident (issue "libident and spm-ident").
#include <optional>

#include "ident_specs.h"
#include "spm/ident/delay.h"
#include "spm/ident/era.h"
#include "spm/ident/refine.h"
#include "spm/ident/validate.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"

namespace spm::ident_stage {

/// Everything the stage computed, for writing.
struct IdentOutcome {
  const ident::FrfData& data;
  const ident::DelayResult& delay;
  const ident::EraResult& era;
  const std::optional<ident::RefineResult>& refined;
  const sim::StateSpace& g1;                 ///< the written model (refined, else ERA)
  const sim::StateSpace& g2;
  ident::ModelReport report;                 ///< of the written model
  ident::ModelReport report_era;             ///< of the ERA-only model
  const FitSpec& fit;
  std::optional<sim::StateSpace> truth;      ///< the simulated experiment's plant
};

/// Adds ident, model_g1, model_g2, fit, fit_era, modes, zeros, refine, (truth_modes) to `results`
/// and queues bode_overlay.csv and hankel_singular_values.csv in `out`. The singular values
/// written (results.json ident.hankel_singular_values and the CSV) are the computed ones: all of
/// them with the full SVD, the leading order + 1 (or max_order + 1) with the partial one
/// (ident.svd; ident.hankel_svd says which, its Lanczos steps and residual).
void WriteIdentResults(const IdentOutcome& o, pipeline::Json& results, pipeline::OutputDir& out);

}  // namespace spm::ident_stage
