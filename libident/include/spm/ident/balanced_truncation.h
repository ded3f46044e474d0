#pragma once
// Balanced truncation of a stable discrete-time model (square-root method).
#include <Eigen/Dense>

#include "spm/sim/state_space.h"

namespace spm::ident {

/// Solution X of the discrete Lyapunov equation X = A X A^T + Q for rho(A) < 1, by the Smith
/// doubling iteration X_{k+1} = X_k + A_k X_k A_k^T, A_{k+1} = A_k^2 (converges quadratically in
/// the number of doublings; stops when ||A_k|| < 1e-18 or after 80 doublings).
/// Throws spm::InputError when A is not square / sizes differ, spm::NumericalError when
/// rho(A) >= 1 (no finite solution).
Eigen::MatrixXd DiscreteLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

/// Result of BalancedTruncation.
struct BalancedTruncationResult {
  spm::sim::StateSpace reduced;             ///< order states, same ts_s, D and input delay
  Eigen::VectorXd hankel_singular_values;   ///< of the full model, descending
  double error_bound = 0.0;                 ///< 2 sum_{i > order} sigma_i >= ||G - G_r||_inf
};

/// Balanced truncation of a stable discrete model: gramians P = A P A^T + B B^T,
/// Q = A^T Q A + C^T C (DiscreteLyapunov), square roots P = Lc Lc^T, Q = Lo Lo^T (symmetric
/// eigendecomposition, clamped at 0), Lo^T Lc = U S V^T, T = Lc V1 S1^-1/2, T^-1 = S1^-1/2 U1^T Lo^T,
/// reduced {T^-1 A T, T^-1 B, C T, D}. Preconditions: discrete, 1 <= order <= numerical rank.
/// Throws InputError (continuous model, order out of range), NumericalError (unstable model).
BalancedTruncationResult BalancedTruncation(const spm::sim::StateSpace& sys, int order);

}  // namespace spm::ident
