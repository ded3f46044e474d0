#include "spm/ident/identify.h"

#include <string>

#include "spm/sim/errors.h"

namespace spm::ident {

void IdentificationOptions::Validate() const {
  delay.Validate();
  era.Validate();
  if (refine) refinement.Validate();
}

IdentificationResult IdentifyModel(const FrfData& frf, double ts_s, const IdentificationOptions& options,
                                   const Eigen::VectorXd& rel_std) {
  options.Validate();
  IdentificationResult r;
  r.delay = HandleDelay(frf, ts_s, options.delay);
  r.era = EraFromFrf(r.delay.frf, ts_s, r.delay.delay_samples, options.era);
  r.g1 = r.era.g1;
  r.g2 = r.era.g2;
  if (options.refine) {
    r.refined = Refine(frf, r.era.g1, r.delay.delay_samples, options.refinement, rel_std);
    if (r.refined->status == RefineStatus::kFailed) {
      throw NumericalError("refinement failed (" + r.refined->solver.native_name + ")", "IdentifyModel: Refine",
                           "optimizer code " + std::to_string(r.refined->solver.native_code));
    }
    r.g1 = r.refined->g1;
    r.g2 = r.refined->g2;
  }
  return r;
}

}  // namespace spm::ident
