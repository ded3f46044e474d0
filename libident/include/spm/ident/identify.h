#pragma once
// The identification chain of Braker & Pao Sec. II-B as one call: input delay removed (known or
// estimated from the phase slope), ERA on the delay-free FRF, optional nonlinear least-squares
// refinement on the measured FRF. spm-ident and spm-lqr both identify through IdentifyModel.
#include <Eigen/Dense>
#include <optional>

#include "spm/ident/delay.h"
#include "spm/ident/era.h"
#include "spm/ident/frf.h"
#include "spm/ident/refine.h"
#include "spm/sim/state_space.h"

namespace spm::ident {

/// Options of IdentifyModel: those of each step. The stages bind the parts to their own config
/// sections (spm-ident: [ident] and [refine]; spm-lqr: [ident]), so there is no field list here.
struct IdentificationOptions {
  DelayOptions delay;     ///< delay removal (HandleDelay)
  EraOptions era;         ///< ERA on the delay-free FRF (EraFromFrf)
  bool refine = true;     ///< refine ERA's G_1 on the measured FRF (Refine)
  RefineOptions refinement;  ///< options of Refine (used when refine)

  /// Throws InputError("Violated constraint: ...") from the parts' Validate().
  void Validate() const;
};

/// What each step of IdentifyModel returned, and the model it hands on.
struct IdentificationResult {
  DelayResult delay;                   ///< delay removal (n_d, estimated or known)
  EraResult era;                       ///< ERA on delay.frf
  std::optional<RefineResult> refined; ///< set when options.refine
  sim::StateSpace g1;                  ///< refined G_1 when refined, else ERA's (input_delay_samples = 0)
  sim::StateSpace g2;                  ///< G_1 with its n_d delay states appended (of the same step)
};

/// HandleDelay(frf, ts_s, options.delay) -> EraFromFrf(delay-free FRF, ts_s, n_d, options.era)
/// -> (options.refine) Refine(frf, ERA's G_1, n_d, options.refinement, rel_std) on the measured
/// FRF with the delay in place. `rel_std` (FrfEstimate::rel_std, same length as frf) is needed for
/// "noise" weighting only; may be empty otherwise. g1/g2 of the result: the refined model when
/// refined, else ERA's. Sizes: g1 has era.order states (or refinement.order), g2 n_d more.
/// Throws InputError from the steps (options, data, ts_s), NumericalError("refinement failed
/// (<optimizer message>)", ..., "optimizer code N") when Refine reports RefineStatus::kFailed
/// (non-convergence within max_evaluations is not an error: refined->status says it).
IdentificationResult IdentifyModel(const FrfData& frf, double ts_s, const IdentificationOptions& options,
                                   const Eigen::VectorXd& rel_std = {});

}  // namespace spm::ident
