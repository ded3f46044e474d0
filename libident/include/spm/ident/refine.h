#pragma once
// Nonlinear least-squares refinement of a discrete model on measured FRF points, in a modal
// parametrization, started from ERA.
#include <array>
#include <Eigen/Dense>
#include <string>

#include "spm/sim/enum_names.h"
#include "spm/ident/frf.h"
#include "spm/ident/modal.h"
#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::ident {

/// Per-point weight of the refinement (RefineOptions::weighting).
enum class RefineWeighting { kCoherence, kNoise, kNone };
/// The TOML spelling of each RefineWeighting (results.json and messages use the same).
constexpr std::array<EnumName<RefineWeighting>, 3> EnumNames(RefineWeighting) {
  return {{{RefineWeighting::kCoherence, "coherence"}, {RefineWeighting::kNoise, "noise"}, {RefineWeighting::kNone, "none"}}};
}

/// Residual of the refinement (RefineOptions::error).
enum class RefineError { kRelative, kAbsolute };
/// The TOML spelling of each RefineError (results.json and messages use the same).
constexpr std::array<EnumName<RefineError>, 2> EnumNames(RefineError) {
  return {{{RefineError::kRelative, "relative"}, {RefineError::kAbsolute, "absolute"}}};
}

/// Options of Refine.
struct RefineOptions {
  int order = 0;                        ///< states of G_1 after refinement; 0 = the start model's order.
                                        ///< A larger start model is first reduced by BalancedTruncation.
  double min_freq_hz = 0.0;             ///< fit band lower edge, Hz, >= 0
  double max_freq_hz = 0.0;             ///< fit band upper edge, Hz; 0 = all data
  RefineWeighting weighting = RefineWeighting::kCoherence;  ///< per-point weight w_k: "coherence" (sqrt of coherence; none when the
                                        ///< data have no coherence), "noise" (1 / max(rel_std, noise_floor)), "none"
  double noise_floor = 1e-3;            ///< lower bound of rel_std for "noise" weighting, > 0
  RefineError error = RefineError::kRelative;  ///< residual (G_model - G_data) / |G_data| ("relative") or not ("absolute")
  bool fit_feedthrough = false;         ///< fit D too (else kept at the start model's D)
  int max_evaluations = 2000;           ///< optimizer function-evaluation limit (LM maxfev), >= 1
  double tolerance = 1e-10;             ///< LM ftol and xtol (relative reduction / step), > 0

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("order", order, "", "states of G_1 after refinement; 0 = start model's order");
    v("min_freq_hz", min_freq_hz, "Hz", "fit band lower edge");
    v("max_freq_hz", max_freq_hz, "Hz", "fit band upper edge; 0 = all data");
    v("weighting", weighting, "", "\"coherence\", \"noise\" or \"none\"");
    v("noise_floor", noise_floor, "", "lower bound of rel_std for noise weighting");
    v("error", error, "", "\"relative\" or \"absolute\" residual");
    v("fit_feedthrough", fit_feedthrough, "", "fit D as well");
    v("max_evaluations", max_evaluations, "", "optimizer function-evaluation limit");
    v("tolerance", tolerance, "", "optimizer relative tolerance (ftol, xtol)");
  }
};

/// Outcome of the optimizer.
enum class RefineStatus { kConverged, kMaxEvaluations, kFailed };

/// Result of Refine.
struct RefineResult {
  spm::sim::StateSpace g1;          ///< refined G_1 (modal real block form), input_delay_samples = 0
  spm::sim::StateSpace g2;          ///< G_1 with the delay states appended (Braker & Pao eqs. (2)-(6))
  ModalModel modal;                 ///< the refined parameters
  ModalModel start;                 ///< the parameters the optimizer started from
  RefineStatus status = RefineStatus::kFailed;
  /// The optimizer's report: native_code the Eigen::LevenbergMarquardtSpace::Status, native_name
  /// its name ("RelativeReductionTooSmall", ...), iterations the LM iterations, primal_residual
  /// final_cost; status kConverged, kMaxIterations (TooManyFunctionEvaluation) or kFailed /
  /// kNumericalFailure (improper input, user stop / non-finite parameters or model), as status.
  sim::SolverReport solver;
  int evaluations = 0;              ///< function evaluations
  double initial_cost = 0.0;        ///< sum of squared weighted residuals at the start
  double final_cost = 0.0;          ///< same at the end
  int points = 0;                   ///< FRF points in the fit band
  std::string start_reduction;      ///< "none", "balanced truncation n -> r" or "leading states (unstable start)"
  std::string weighting_used;       ///< weighting actually applied
  bool Ok() const { return status == RefineStatus::kConverged; }
};

/// Refines a discrete SISO start model (typically EraResult::g1) on the measured FRF `data`
/// (delay NOT removed): minimizes sum_k |w_k (G_1(e^{j w_k ts}) e^{-j w_k ts n_d} - G_k) / s_k|^2
/// over the points in the band, s_k = |G_k| ("relative") or 1, with G_1 in the modal form of
/// ModalModel, parameters per pair (omega_n / omega_n0, zeta, Re R, Im R), per real pole (p, r)
/// (for a stable start pole: zeta = 1 / (1 + e^(-2 phi)) in (0, 1), p = (1 - 1e-12) tanh(theta);
/// omega_n / omega_n0 is not bounded, so a pair could still turn unstable by a sign change),
/// and d when fit_feedthrough. Solver: Eigen's unsupported LevenbergMarquardt (MINPACK lmder)
/// with the analytic Jacobian. `rel_std` (FrfEstimate::rel_std) is needed for "noise" weighting.
/// Preconditions: start discrete SISO with distinct poles, delay_samples >= 0.
/// Throws InputError for invalid options/data, fewer points than parameters, missing rel_std.
/// Non-convergence is reported in status, not thrown.
RefineResult Refine(const FrfData& data, const spm::sim::StateSpace& start, int delay_samples,
                    const RefineOptions& options, const Eigen::VectorXd& rel_std = {});

}  // namespace spm::ident
