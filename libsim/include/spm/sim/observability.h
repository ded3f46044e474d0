#pragma once
// Observability of a state-space pair (A, C) mode by mode: the Popov-Belevitch-Hautus (PBH)
// eigenvector test. A state-space method: no observability matrix [C; C A; ...; C A^(n-1)] is
// formed (its rank decision degrades with the spread of |lambda|^k and fails beyond a dozen
// lightly damped modes).
#include <Eigen/Dense>
#include <vector>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// A mode of A that C does not see (or, from UncontrollableModes, that B does not reach).
struct UnobservableMode {
  Complex lambda;          ///< eigenvalue of A (of a conjugate pair the one with Im >= 0)
  double sigma_min = 0.0;  ///< smallest singular value of [A - lambda I; C]
};

/// Unobservable modes of (A, C) by the PBH test: lambda (an eigenvalue of A, Eigen::EigenSolver)
/// is unobservable when [A - lambda I; C] is rank deficient, i.e. its smallest singular value
/// (complex Jacobi SVD) is <= rel_tol max(1, ||[A; C]||_F) (the tolerance convention of
/// design::RiccatiOptions::pbh_tol). A repeated eigenvalue with more (non-defective) eigenvectors
/// than outputs is found too; a defective one (a Jordan block of size k) is computed only to
/// ~eps^(1/k), far above rel_tol, and its unobservability can then be missed. Sizes: A n x n, C p x n (n = 0: no modes).
/// Returns the unobservable modes, one per computed eigenvalue (a conjugate pair once), sorted by
/// decreasing |lambda|.
/// Throws InputError: sizes, non-finite entries, rel_tol outside (0, 1e-3].
std::vector<UnobservableMode> UnobservableModes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                                double rel_tol = 1e-10);

/// Uncontrollable modes of (A, B): the dual test, UnobservableModes(A^T, B^T, rel_tol)
/// ([A^T - lambda I; B^T] is the transpose of [A - lambda I, B]: the same singular values).
/// Sizes: A n x n, B n x m. Same returns and throws.
std::vector<UnobservableMode> UncontrollableModes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                  double rel_tol = 1e-10);

}  // namespace spm::sim
