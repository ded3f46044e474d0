#pragma once
// Leading singular triplets of a Hankel matrix by Golub-Kahan-Lanczos bidiagonalization with full
// reorthogonalization, the Hankel products by FFT (issue 17, target 2: ERA of a 1000 x 1000
// Hankel matrix in <= 0.2 s).
#include <Eigen/Dense>
#include <string>

namespace spm::ident {

/// Outcome of PartialHankelSvd.
enum class PartialSvdStatus { kConverged, kNotConverged };

/// The leading `count` singular triplets H v_i = sigma_i u_i, H^T u_i = sigma_i v_i.
struct PartialSvdResult {
  Eigen::VectorXd sigma;      ///< sigma_1 >= ... >= sigma_count (computed ones only)
  Eigen::MatrixXd U;          ///< rows x count, orthonormal columns
  Eigen::MatrixXd V;          ///< cols x count, orthonormal columns
  /// max_i sqrt(|H v_i - sigma_i u_i|^2 + |H^T u_i - sigma_i v_i|^2) / sigma_1, computed
  /// explicitly (new Hankel products) after the Lanczos estimate said converged: each sigma_i is
  /// within this (times sigma_1) of a singular value of H (Weyl's bound on the augmented matrix).
  double max_residual_rel = 0.0;
  int lanczos_steps = 0;      ///< bidiagonalization steps taken (Krylov dimension)
  PartialSvdStatus status = PartialSvdStatus::kConverged;
  std::string message;        ///< why not converged (empty when converged)
  bool Ok() const { return status == PartialSvdStatus::kConverged; }
};

/// Y = H X for the r x c Hankel matrix H_ij = g(i + j) (g of length >= r + c - 1, only the first
/// r + c - 1 used) by FFT (FFTW r2c/c2r of a power-of-two length >= r + c - 1: the linear
/// correlation of g with each column of X). X: c x k, Y: r x k. With transpose = true,
/// Y = H^T X (X: r x k, Y: c x k; H^T is the c x r Hankel matrix of the same g).
/// Round-off: |Y - H X| ~ eps log2(L) sqrt(L) |g| |X| (L the FFT length).
/// Throws InputError: r, c < 1, g shorter than r + c - 1, X with the wrong row count.
Eigen::MatrixXd HankelTimes(const Eigen::VectorXd& g, int rows, int cols, const Eigen::MatrixXd& X,
                            bool transpose = false);

/// The `count` largest singular values and vectors of the rows x cols Hankel matrix
/// H_ij = g(i + j), by Golub-Kahan-Lanczos bidiagonalization (H V_k = U_k B_k,
/// H^T U_k = V_k B_k^T + beta_k v_{k+1} e_k^T, B_k upper bidiagonal) with full
/// reorthogonalization (classical Gram-Schmidt twice) from a seeded random start vector, the
/// products with H and H^T by FFT (HankelTimes). The Ritz triplets come from the SVD of B_k
/// (Eigen::BDCSVD, B_k = P S Q^T: u = U_k P, v = V_k Q); the estimate of triplet i's residual is
/// beta_k |P(k, i)|. The Krylov dimension k grows until the estimates of the `count` leading
/// triplets are <= tol_rel sigma_1 (checked at k = count + 8, then every max(8, k/2) steps), then
/// the residuals are recomputed explicitly; a breakdown (alpha or beta at round-off, the Krylov
/// space invariant) continues from a random vector orthogonal to the basis. Never forms H^T H (the
/// small singular values keep their absolute accuracy eps sigma_1).
/// Why by hand: Debian's Eigen-based partial solvers (Spectra's PartialSVDSolver) take the
/// eigenvalues of H^T H, which the issue rules out; no packaged library gives a Lanczos
/// bidiagonalization of a structured (FFT-applied) operator.
/// Sizes: g >= rows + cols - 1, 1 <= count <= min(rows, cols); max_steps >= count (capped at
/// min(rows, cols)). Status kNotConverged (with the best triplets found and the message) when
/// max_steps are spent or the explicit residual exceeds tol_rel; the caller falls back to a full SVD.
/// Throws InputError: sizes, tol_rel outside (0, 1), non-finite g.
PartialSvdResult PartialHankelSvd(const Eigen::VectorXd& g, int rows, int cols, int count, double tol_rel,
                                  int max_steps);

}  // namespace spm::ident
