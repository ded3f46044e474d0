#pragma once
// Algebraic Riccati equations (discrete DARE, continuous CARE) for LQR and LQE design
// (Braker & Pao: the LQR of Sec. III-B / IV-A, the terminal weight Q_p of (28a), the observer of
// Sec. III-B on the dual of G_1).
//
// Why hand-written: Eigen 3.4 has RealQZ but neither a DARE/CARE solver nor a reordering of the
// generalized Schur form; Ipopt and NLopt are optimizers without Riccati solvers. Two paths:
//  - kSchur (default): ordered generalized Schur method on the extended symplectic pencil
//    (Van Dooren 1981, Arnold & Laub 1984): the (2n+m) pencil is compressed to 2n by an orthogonal
//    complement of [B; 0; R] (no inverse of R or A is formed, so singular A — the delay chain of
//    G_2 — is fine), Eigen::RealQZ gives the real generalized Schur form, its 2x2 blocks are
//    split into complex 1x1 blocks by unitary 2x2 rotations and the stable eigenvalues are moved
//    to the top by swaps of adjacent 1x1 blocks (Van Dooren's direct swap, the complex case of
//    Kagstrom's method). P = U2 U1^-1 from the first n columns [U1; U2] of Z.
//  - kDoubling: structure-preserving doubling algorithm (SDA-1, Chu, Fan, Lin & Wang 2004) as an
//    independent second path (needs R > 0, G = B R^-1 B^T).
// Sign convention: u = -K x, closed loop A - B K.
#include <Eigen/Dense>
#include <string>

#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// Outcome of a Riccati solve.
enum class RiccatiStatus {
  kSuccess = 0,
  kNoStabilizingSolution,  ///< pencil eigenvalue on the unit circle / imaginary axis, or U1 singular
  kNotConverged,           ///< doubling iteration hit its limit
  kQzFailed,               ///< Eigen::RealQZ did not converge
};

/// "success", "no_stabilizing_solution", "not_converged", "qz_failed".
const char* ToString(RiccatiStatus status);

enum class RiccatiMethod { kSchur, kDoubling };

/// Numerical options of the Riccati solvers.
struct RiccatiOptions {
  /// PBH rank tolerance: [A - lambda I, B] is rank deficient when its smallest singular value is
  /// <= pbh_tol * max(1, ||[A B]||_F). Range (0, 1e-3].
  double pbh_tol = 1e-10;
  /// A mode counts as "not strictly stable" in the PBH tests when |lambda| >= 1 - stability_margin
  /// (discrete) or Re lambda >= -stability_margin (continuous). Range [0, 1e-3].
  double stability_margin = 1e-12;
  /// Doubling: stop when ||H_{k+1} - H_k||_F <= sda_tol ||H_{k+1}||_F. Range (0, 1e-6].
  double sda_tol = 1e-15;
  /// Doubling: maximum iterations (quadratic convergence, ~log2(log(eps)/log(rho))). Range [1, 1000].
  int sda_max_iterations = 100;
  /// A pencil eigenvalue lambda lies on the stability boundary (no stabilizing solution) when
  /// ||lambda| - 1| <= boundary_tol (DARE) or |Re lambda| <= boundary_tol max(1, |lambda|) (CARE).
  /// Range [0, 1e-4].
  double boundary_tol = 1e-11;
  /// Check stabilizability of (A, B) and detectability of (Q, A) on entry (InputError). 
  bool check_pbh = true;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("pbh_tol", pbh_tol, "", "relative rank tolerance of the PBH stabilizability/detectability tests");
    v("stability_margin", stability_margin, "", "|lambda| >= 1 - margin counts as not strictly stable in PBH tests");
    v("sda_tol", sda_tol, "", "relative convergence tolerance of the doubling algorithm");
    v("sda_max_iterations", sda_max_iterations, "", "iteration limit of the doubling algorithm");
    v("boundary_tol", boundary_tol, "", "distance to the unit circle / imaginary axis below which a pencil eigenvalue is on the boundary");
    v("check_pbh", check_pbh, "", "check stabilizability and detectability on entry");
  }
};

/// Solution of an algebraic Riccati equation.
struct RiccatiResult {
  Eigen::MatrixXd P;  ///< stabilizing solution P = P^T >= 0, n x n (empty on failure)
  Eigen::MatrixXd K;  ///< optimal gain (u = -K x), m x n
  sim::ComplexVector closed_loop_poles;  ///< eig(A - B K), sorted by (real, imag)
  double residual = 0.0;  ///< relative Riccati residual (DareResidual / CareResidual)
  RiccatiStatus status = RiccatiStatus::kSuccess;
  int iterations = 0;     ///< doubling iterations (0 for the Schur method)
  std::string method_used;  ///< "schur" or "doubling" (SolveDare falls back to doubling when the
                            ///< Schur path fails its graph/residual checks and R > 0)
  std::string message;    ///< reason when status != kSuccess (or the fallback note)
  bool Ok() const { return status == RiccatiStatus::kSuccess; }
  /// The solve in the project's solver-report convention: kSuccess -> kConverged,
  /// kNoStabilizingSolution -> kInfeasible, kNotConverged -> kMaxIterations, kQzFailed ->
  /// kNumericalFailure; native_code the RiccatiStatus value, native_name ToString(status)
  /// ("success", ...), iterations (doubling), primal_residual = residual, message.
  sim::SolverReport Report() const;
};

/// Relative DARE residual
///   ||A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q||_F
///   / (||A^T P A||_F + ||P||_F + ||A^T P B (R + B^T P B)^-1 B^T P A||_F + ||Q||_F).
/// Sizes A n x n, B n x m, Q, P n x n, R m x m. No checks beyond sizes (assert).
double DareResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                    const Eigen::MatrixXd& R, const Eigen::MatrixXd& P);

/// Relative CARE residual ||A^T P + P A - P B R^-1 B^T P + Q||_F / (2||A^T P||_F + ||P B R^-1 B^T P||_F + ||Q||_F).
double CareResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                    const Eigen::MatrixXd& R, const Eigen::MatrixXd& P);

/// PBH test: (A, B) stabilizable, i.e. rank [A - lambda I, B] = n for every eigenvalue with
/// |lambda| >= 1 - margin (discrete) or Re lambda >= -margin (continuous); rank tolerance as in
/// RiccatiOptions::pbh_tol. Returns false and the offending eigenvalue in *bad (if not null).
bool IsStabilizable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool discrete,
                    const RiccatiOptions& options = {}, sim::Complex* bad = nullptr);

/// PBH test: (C, A) detectable, i.e. rank [A - lambda I; C] = n for the same eigenvalues
/// (C may be a weight Q >= 0: null(Q) = null(Q^1/2)).
bool IsDetectable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, bool discrete,
                  const RiccatiOptions& options = {}, sim::Complex* bad = nullptr);

/// Discrete algebraic Riccati equation
///   A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q = 0,  K = (R + B^T P B)^-1 B^T P A,
/// stabilizing solution (eig(A - B K) inside the unit circle).
/// Sizes: A n x n, B n x m, Q n x n symmetric >= 0, R m x m symmetric > 0 (kSchur also accepts
/// R >= 0 with R + B^T P B > 0; kDoubling needs R > 0).
/// Throws InputError: sizes, non-finite entries, Q or R not symmetric (1e-10 relative) or not
/// semidefinite / definite (eigenvalue < -1e-12 ||.||), (A, B) not stabilizable or (Q, A) not
/// detectable (PBH, when options.check_pbh). Returns status kNoStabilizingSolution when the
/// symplectic pencil has eigenvalues on the unit circle (the stage maps it to NumericalError).
/// kSchur falls back to kDoubling (method_used, message) when U1 is singular or the residual
/// exceeds 1e-10 and R > 0.
RiccatiResult SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const RiccatiOptions& options = {},
                        RiccatiMethod method = RiccatiMethod::kSchur);

/// Continuous algebraic Riccati equation A^T P + P A - P B R^-1 B^T P + Q = 0, K = R^-1 B^T P,
/// by the ordered generalized Schur method on the extended Hamiltonian pencil (stable = Re < 0).
/// Sizes and throws as SolveDare (R > 0 required).
RiccatiResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const RiccatiOptions& options = {});

/// LQR gain of a discrete model: SolveDare(sys.A, sys.B, Q, R). The input delay of sys must be
/// 0 (append it as states first: sim::AppendDelayStates). Throws InputError (continuous model,
/// delay > 0, and the throws of SolveDare).
RiccatiResult Dlqr(const sim::StateSpace& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                   const RiccatiOptions& options = {});

}  // namespace spm::design
