#pragma once
// The two methods of the AFM z scan (issue 15 part 7) that learn from the previous line, as
// line simulators of sim::ScanWithLineSimulator / feedforwards of
// sim::SimulateZScanWithFeedforward:
//  - feedback+rc: the plug-in repetitive controller of Aridogan, Shan & Leang (rc_loop.h) on
//    the PID feedback loop, period N = samples per line (trace + retrace);
//  - feedback+preview: u = u_ff + K [r; y], u_ff the discrete finite-preview optimal inverse
//    (Zou & Devasia, discrete_preview.h) of the previous line in the same direction, taken as
//    the prediction of the next line (periodic over one line period). The first line has no
//    previous line: u_ff = 0 on it (feedback alone).
#include <Eigen/Dense>

#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/afm_zscan.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// The preview inverse of method feedback+preview (section [zscan.preview]). Weights of eq. (6)
/// constant over frequency: Q = 1, R = rho (the inverse tends to G^-1 where |G|^2 >> rho and is
/// bounded by 1 / (2 sqrt(rho)) elsewhere).
struct ZScanPreviewOptions {
  /// Input-energy weight rho (plant input unit^2 per output unit^2); > 0.
  double rho = 1e-4;
  /// Preview m in samples of the model (>= the plant's input delay n_d); [0, 100000].
  int preview_samples = 50;

  void Validate() const {
    Require(rho > 0.0 && std::isfinite(rho), "ZScanPreviewOptions::rho", rho, "rho > 0");
    Require(preview_samples >= 0 && preview_samples <= 100000, "ZScanPreviewOptions::preview_samples",
            preview_samples, "0 <= preview_samples <= 100000");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("rho", rho, "", "input-energy weight rho of R = rho, Q = 1 (eq. (6)); > 0");
    v("preview_samples", preview_samples, "samples", "preview of the finite-preview inverse, >= input delay");
  }
};

/// What the inverse of feedback+preview is.
struct ZScanPreviewInverse {
  int delay_samples = 0;      ///< n_d of the plant
  int unstable_poles = 0;     ///< poles of G_1,opt outside the unit circle (anticausal part)
  double split_residual = 0.0;  ///< Sylvester residual of the stable/unstable split
};

/// The feedforward of method feedback+preview: u_ff of line l (N + 1 samples) is the periodic
/// finite-preview inverse u~ (DiscretePreviewEngine::Evaluate(preview_samples)) of the previous
/// line's reference ZScanLineReference(height, l - 1, N) (its first N samples, one line period),
/// sample N = sample 0; line 0 gets zeros. With y~ = G u~ periodic, a model equal to the plant and
/// lines that repeat exactly, the plant output equals y~ ~ r after the first line's transient.
/// `plant`: discrete SISO, stable. Throws InputError (options, plant, preview < n_d, a pole or
/// zero of the inverse on the unit circle) and NumericalError (Schur, Sylvester).
sim::ZScanFeedforward PreviewFromPreviousLine(const sim::StateSpace& plant, const ZScanPreviewOptions& options,
                                              const Eigen::MatrixXd& height, int samples_per_line,
                                              ZScanPreviewInverse* info = nullptr);

/// The scan of method feedback+rc: RcLoop (plant, PID G_c, RC with period N = samples_per_line)
/// sample by sample over the whole scan, one continuous run. Stability by ExactStability of the
/// RC loop on T = PidLoopStateSpace(plant, pid) (the N - m1 delay states never built), its
/// spectral radius by ExactStabilityFromPrediction (rc_predicted_radius.h: 3 counts); an
/// unstable loop is not simulated (stable false, statistics NaN). The scan starts at rest on the
/// first pixel: the loop is linear and at rest under a constant r_0 = height(0, 0) with y = r_0
/// (the RC's internal model has its pole at z = 1 and G_c integrates: zero steady-state error),
/// so it runs from zero state on r - r_0 and r_0 is added to y. Sample N of a line (read as
/// the end of its retrace) is y of a copy of the loop stepped once on r(N): exact as in
/// SimulateZScan. Throws InputError (options, rc.ValidateFor(N, T_s), plant, sample times) and
/// the errors of ScanWithLineSimulator.
sim::ZScanResult SimulateRcZScan(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc,
                                 const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing, int samples_per_line);

}  // namespace spm::design
