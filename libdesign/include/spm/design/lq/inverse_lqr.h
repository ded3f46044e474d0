#pragma once
// Inverse LQR of Braker & Pao Sec. IV-A, eqs. (37)-(39): given a stabilizing K_lqr, find
// Q = Q^T >= 0, R > 0 (and P = P^T >= 0) with
//   (A - B K)^T P (A - B K) - P + K^T R K + Q = 0                                   (37)
//   B^T P A - (R + B^T P B) K = 0                                                    (38)
//   A^T P_1 A - P_1 <= Q for some P_1 > 0                                            (39)
// (the OCR of (37) reads "K^T R L"; the Lyapunov form of the DARE has K^T R K).
// (Q, R, P) -> alpha (Q, R, P) leaves (37)-(38) invariant, so R is fixed to options.r.
// (39) certifies detectability of the unstable modes of A through Q: for a Schur-stable A it
// always holds (P_1 from A^T P_1 A - P_1 = -I); otherwise it is replaced by the PBH test of
// (Q, A) on the result (reported in lmi39_certified).
// Two formulations:
//  - Ipopt (C++ TNLP): variables vech(L) (Q = L L^T, so Q >= 0 by construction) and vech(P),
//    (37)-(38) as equality constraints, objective trace_weight * tr(Q) (selects one Q of the
//    solution set); exact Jacobian and Hessian.
//  - NLopt: minimise ||K(Q, R) - K_lqr||^2 / ||K_lqr||^2 over vech(L), with K(Q, R) from the DARE
//    (SolveDare) and the exact gradient (adjoint Stein equation); its minimiser gives the
//    closest achievable gain when K_lqr is not reachable.
#include <array>
#include <Eigen/Dense>
#include <string>

#include "spm/sim/enum_names.h"
#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// Starting point of the NLopt path (InverseLqrOptions::nlopt_start).
enum class NloptStart { kIdentity, kIpopt };
/// The TOML spelling of each NloptStart (results.json and messages use the same).
constexpr std::array<EnumName<NloptStart>, 2> EnumNames(NloptStart) {
  return {{{NloptStart::kIdentity, "identity"}, {NloptStart::kIpopt, "ipopt"}}};
}

/// Options of the inverse LQR (section "inverse_lqr" of a study).
struct InverseLqrOptions {
  double r = 1.0;                 ///< fixed R (scale of (Q, R, P)); > 0
  double reach_tol = 1e-6;        ///< K_lqr is reachable when ||K(Q,R) - K_lqr|| / ||K_lqr|| <= reach_tol; (0, 1)
  double trace_weight = 1e-6;     ///< Ipopt objective weight of tr(Q) (relative to tr(K^T R K)); >= 0
  double ipopt_tol = 1e-12;       ///< Ipopt tol; (0, 1e-4]
  int ipopt_max_iterations = 500; ///< Ipopt max_iter; >= 1
  int nlopt_max_evaluations = 4000;  ///< NLopt evaluation limit; >= 1
  double nlopt_ftol_rel = 1e-15;  ///< NLopt relative objective tolerance; >= 0
  double nlopt_xtol_rel = 1e-12;  ///< NLopt relative parameter tolerance; >= 0
  /// NLopt start: "identity" (L = s I) or "ipopt" (the Ipopt result when it converged).
  NloptStart nlopt_start = NloptStart::kIdentity;
  int print_level = 0;            ///< Ipopt print_level; [0, 12]

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("r", r, "", "fixed R of the inverse LQR (the problem is scale invariant); > 0");
    v("reach_tol", reach_tol, "", "relative gain residual below which K_lqr counts as reachable by LQR");
    v("trace_weight", trace_weight, "", "weight of tr(Q) in the Ipopt objective (selects one Q of the solution set)");
    v("ipopt_tol", ipopt_tol, "", "Ipopt convergence tolerance");
    v("ipopt_max_iterations", ipopt_max_iterations, "", "Ipopt iteration limit");
    v("nlopt_max_evaluations", nlopt_max_evaluations, "", "NLopt evaluation limit");
    v("nlopt_ftol_rel", nlopt_ftol_rel, "", "NLopt relative objective tolerance");
    v("nlopt_xtol_rel", nlopt_xtol_rel, "", "NLopt relative parameter tolerance");
    v("nlopt_start", nlopt_start, "", "NLopt starting point: identity or ipopt");
    v("print_level", print_level, "", "Ipopt print level (0 = silent)");
  }
};

/// One formulation's answer.
struct InverseLqrPath {
  bool ran = false;
  Eigen::MatrixXd Q, R;            ///< found weights (Q = L L^T >= 0, R = options.r)
  Eigen::MatrixXd K;               ///< K(Q, R): the DARE gain of the found weights (SolveDare)
  double k_residual_rel = 0.0;     ///< ||K(Q,R) - K_lqr||_F / ||K_lqr||_F
  double riccati_residual = 0.0;   ///< max |(37)|, |(38)| at the solver's (Q, P), relative to ||K^T R K||
  sim::ComplexVector poles;        ///< eig(A - B K(Q, R)), sorted
  /// The solver's report: Ipopt's ApplicationReturnStatus and name, iterations, primal_residual =
  /// riccati_residual; NLopt's nlopt_result and name (sim::RunNlopt), iterations = objective
  /// evaluations. status kNotRun when the path did not run.
  sim::SolverReport solver;
};

enum class InverseLqrStatus {
  kReachable = 0,   ///< a path found (Q, R) with k_residual_rel <= reach_tol
  kNotReachable,    ///< no (Q, R) reproduces K_lqr: closest achievable gain reported
};
const char* ToString(InverseLqrStatus status);

struct InverseLqrResult {
  InverseLqrStatus status = InverseLqrStatus::kReachable;
  std::string message;
  InverseLqrPath ipopt, nlopt;
  std::string best_path;            ///< "ipopt" or "nlopt": the smaller k_residual_rel
  Eigen::MatrixXd Q, R, K;          ///< of the best path (K = closest achievable gain if not reachable)
  double k_residual_rel = 0.0;      ///< of the best path
  sim::ComplexVector requested_poles;  ///< eig(A - B K_lqr), sorted
  sim::ComplexVector poles;            ///< eig(A - B K) of the best path
  bool lmi39_certified = false;     ///< (39) holds (A Schur stable, or (Q, A) detectable by PBH)
  /// K_lqr reached (status kReachable); the paths' own outcomes are in ipopt.solver, nlopt.solver.
  bool Ok() const { return status == InverseLqrStatus::kReachable; }
};

/// Inverse LQR (37)-(39) for a discrete (A, B) (n x n, n x 1) and a 1 x n gain K_lqr.
/// Both formulations run; the result names the better one. When A - B K_lqr is not Schur
/// stable, K_lqr cannot be an LQR gain: status kNotReachable (Ipopt path skipped).
/// Throws InputError (options, sizes, non-finite values, (A, B) not stabilizable).
InverseLqrResult InverseLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& K_lqr,
                            const InverseLqrOptions& options = {});

/// Solves the Stein equation X = F X F^T + G (n x n) by the Kronecker form (n^2 unknowns,
/// intended for n <= ~30). Throws NumericalError when F has eigenvalues with lambda_i lambda_j = 1.
Eigen::MatrixXd SolveStein(const Eigen::MatrixXd& F, const Eigen::MatrixXd& G);

}  // namespace spm::design
