#pragma once
// Stable/unstable split of a hyperbolic model (Zou & Devasia eqs. (17)-(18)) by an ordered real
// Schur form and a block diagonalization through a Sylvester equation.
//
// Eigen has a real Schur decomposition (Eigen::RealSchur) but neither a reordering routine
// (LAPACK dtrsen/dtrexc) nor a Sylvester solver (LAPACK dtrsyl), so both are written here:
//  - ReorderRealSchur: adjacent 1x1/2x2 diagonal blocks are swapped by an orthogonal
//    transformation (a Givens rotation for two 1x1 blocks; otherwise the direct swapping method of
//    Bai & Demmel: solve the small Sylvester equation T11 X - X T22 = -T12, QR of [X; I]), bubble
//    sorted until every selected block precedes every other one.
//  - SolveSylvesterQuasiTriangular: Bartels-Stewart back substitution over the 1x1/2x2 blocks of
//    two upper quasi-triangular matrices (each block equation a Kronecker system of size <= 4).
#include <vector>

#include <Eigen/Dense>

#include "spm/sim/state_space.h"

namespace spm::design {

/// Ordered real Schur form A = U T U^T.
struct OrderedSchur {
  Eigen::MatrixXd T;          ///< upper quasi-triangular, n x n
  Eigen::MatrixXd U;          ///< orthogonal, n x n
  int num_selected = 0;       ///< leading dimension of the selected (here: stable) block T11
  double reorder_residual = 0.0;  ///< ||U T U^T - A||_F / max(1, ||A||_F)
};

/// Real Schur form of A (Eigen::RealSchur) reordered so that all eigenvalues with real part
/// < 0 come first (T11: stable, T22: unstable). Sizes: A n x n.
/// Preconditions: A finite and hyperbolic: |Re(lambda)| > axis_tol * max(1, |lambda|) for every
/// eigenvalue. Throws InputError (eigenvalue on the imaginary axis, naming it) and
/// NumericalError (Schur iteration did not converge, or a block swap failed its residual check).
OrderedSchur StableFirstSchur(const Eigen::MatrixXd& A, double axis_tol = 1e-9);

/// Real Schur form of A reordered so that all eigenvalues inside the unit circle (|lambda| < 1)
/// come first (T11: stable in discrete time, T22: |lambda| > 1). Sizes: A n x n.
/// Preconditions: A finite, | |lambda| - 1 | > circle_tol for every eigenvalue.
/// Throws InputError (eigenvalue on the unit circle, naming it) and NumericalError as StableFirstSchur.
OrderedSchur InsideUnitCircleFirstSchur(const Eigen::MatrixXd& A, double circle_tol = 1e-9);

/// Solves A X - X B = C for X (m x n) with A (m x m) and B (n x n) upper quasi-triangular
/// (real Schur forms: 2x2 blocks marked by a nonzero subdiagonal entry) by Bartels-Stewart back
/// substitution. Unique when A and B have no common eigenvalue.
/// Throws NumericalError when a block system is singular (common eigenvalues).
Eigen::MatrixXd SolveSylvesterQuasiTriangular(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                              const Eigen::MatrixXd& C);

/// Solves A X - X B = C for general square A, B: real Schur forms of both (Eigen::RealSchur),
/// then SolveSylvesterQuasiTriangular on the transformed right-hand side.
/// Throws NumericalError (Schur not converged, common eigenvalues).
Eigen::MatrixXd SolveSylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& C);

/// G = G_s + G_u (eq. (17)) with minimal realizations (18).
struct StableUnstableSplit {
  sim::StateSpace stable;    ///< (A_s, B_s, C_s, D_s): poles in the open left half plane; D_s = D
  sim::StateSpace unstable;  ///< (A_u, B_u, C_u, D_u): poles in the open right half plane; D_u = 0
  double sylvester_residual = 0.0;  ///< ||T11 X - X T22 + T12||_F / max(1, ||T12||_F)
  double reorder_residual = 0.0;    ///< of the ordered Schur form (see OrderedSchur)
};

/// Splits a continuous hyperbolic model: A = U T U^T ordered (stable first), then the
/// transformation [I X; 0 I] with T11 X - X T22 = -T12 block diagonalizes T, giving
/// A_s = T11, B_s = B1 - X B2, C_s = C1, D_s = D and A_u = T22, B_u = B2, C_u = C1 X + C2,
/// D_u = 0 (all of D in the stable part), where [B1; B2] = U^T B and [C1 C2] = C U.
/// The Schur coordinates keep A_s, A_u quasi-triangular (eigenvalues on their diagonal blocks).
/// Throws InputError (discrete model, a pole on the imaginary axis) and NumericalError.
StableUnstableSplit SplitStableUnstable(const sim::StateSpace& sys, double axis_tol = 1e-9);

/// The discrete counterpart of SplitStableUnstable: G(z) = G_s(z) + G_u(z) with the poles of G_s
/// inside and those of G_u outside the unit circle (InsideUnitCircleFirstSchur, then the same
/// Sylvester block diagonalization; D_s = D, D_u = 0; both at the model's ts_s). G_u is realized
/// anticausally by the caller (x_k = A_u^-1 (x_{k+1} - B_u u_k)).
/// Throws InputError (continuous model, input delay != 0, a pole on the unit circle) and NumericalError.
StableUnstableSplit SplitInsideOutsideUnitCircle(const sim::StateSpace& sys, double circle_tol = 1e-9);

/// max_w ||G_s(jw) + G_u(jw) - G(jw)||_2 / max(1e-300, max_w ||G(jw)||_2) over `omega`
/// (FrequencyResponse of each), the check of eq. (17). omega in rad per the model's time unit.
double SplitResidual(const sim::StateSpace& sys, const StableUnstableSplit& split,
                     const Eigen::VectorXd& omega);

}  // namespace spm::design
