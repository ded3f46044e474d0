#pragma once
// Single-input pole placement by orthogonal deflation (Braker & Pao Sec. III-B: K_aug for the
// 22-state G_3); the pole recipe of Sec. III-B is in braker_pao_recipe.h.
//
// Method (a dense variant of the Miminis-Paige / Petkov-Christov-Konstantinov recursive
// algorithm; not Ackermann's formula, no characteristic polynomial is formed): with an orthogonal
// H such that H b = beta e_1, rows 2..n of (H A H - lambda I) do not depend on the gain, so the
// closed-loop eigenvector x for a requested lambda is the null vector of those rows (computed by a
// Householder QR). An orthogonal Z with Z e_1 = x (for a complex pair: Z's first two columns span
// [Re x, Im x]) deflates lambda: Z^T (H A H - beta e_1 f) Z = [lambda *; 0 A_2 - b_2 f_2], the
// component f x follows from row 1, and the recursion continues on (A_2, b_2). Every step is an
// orthogonal similarity, so the gain is exact for a nearby (A, b) (backward stable in the sense of
// Miminis & Paige). (A, b) is first balanced by a diagonal similarity (Parlett-Reinsch, radix 2),
// and eig(A - B K) is evaluated in the balanced coordinates. The achieved eigenvalues then differ from the requested ones by about
// eps ||A - b K|| times the eigenvalue condition numbers, which the result reports.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "spm/sim/state_space.h"

namespace spm::design {

/// Result of a pole placement.
struct PolePlacementResult {
  Eigen::MatrixXd K;                  ///< 1 x n gain, u = -K x, eig(A - B K) = requested
  sim::ComplexVector requested;       ///< requested eigenvalues, sorted by (real, imag)
  sim::ComplexVector achieved;        ///< eig(A - B K) (Eigen::EigenSolver), sorted, matched to requested
  double max_relative_error = 0.0;    ///< max_i |achieved_i - requested_i| / max(1, |requested_i|)
  double eigenvector_condition = 0.0; ///< 2-norm condition number of the closed-loop eigenvector matrix (unit columns, balanced coordinates)
  double gain_norm = 0.0;             ///< ||K||_2
};

/// Places the eigenvalues of A - B K at `poles` (n values, complex ones in conjugate pairs to
/// 1e-9 relative; repeated values allowed). Sizes: A n x n, B n x 1 (single input; the gain is
/// unique). Returns K with the achieved eigenvalues and the conditioning.
/// Throws InputError: sizes, non-finite values, B not a single column, wrong count or unpaired
/// complex poles, (A, B) not controllable (PBH: smallest singular value of [A - lambda I, B] <=
/// 1e-11 max(1, ||[A B]||_F) at an eigenvalue of A).
PolePlacementResult PlacePoles(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const sim::ComplexVector& poles);

}  // namespace spm::design
