#pragma once
// Internal: structured primal-dual interior-point solver of the constrained LQR (28) (the
// "riccati" formulation of SolveClqr). Not installed; see clqr.h for the problem.
#include <Eigen/Dense>

namespace spm::design::detail {

/// Result of SolveClqrRiccatiIpm.
struct RiccatiIpmResult {
  Eigen::VectorXd u;        ///< N inputs u_bar
  Eigen::MatrixXd x;        ///< (N + 1) x n states x_e(0..N) (rows), exact simulation of u
  int iterations = 0;
  int status = 0;           ///< 0 converged, 1 iteration limit, 2 step length collapsed
  double kkt = 0.0;         ///< ||grad_u J + G^T lambda||_inf / max(1, ||grad_u J||_inf) (reduced gradient)
  double complementarity = 0.0;  ///< max_i s_i lambda_i
  double objective = 0.0;   ///< (28a)
  double time_ms = 0.0;
};

/// Mehrotra predictor-corrector interior-point method for
///   min sum_{k<N} x_k^T Q x_k + r u_k^2 + x_N^T Q_p x_N,  x_{k+1} = A x_k + B u_k, x_0 = x0,
///   lo <= u_k <= hi (k = 0..N-1), |u_k - u_{k-1}| <= du (k = 1..N-1),
/// with the dynamics kept exactly (the iterates are simulations of u) and each Newton system
/// solved as an LQ problem by a backward Riccati recursion on the state [x_k; u_{k-1}] (the slew
/// barrier couples consecutive inputs): O(N n^3) per iteration instead of a sparse LDL^T of the
/// full KKT matrix. Preconditions (checked by SolveClqr): lo < 0 < hi, du > 0, r > 0, Q, Q_p >= 0.
/// Stops when the relative reduced-gradient residual <= kkt_tol and max s_i lambda_i <=
/// compl_tol max(1, |J|); a non-finite or vanishing step ends with status 2 at the last iterate.
RiccatiIpmResult SolveClqrRiccatiIpm(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::MatrixXd& Q,
                                     double r, const Eigen::MatrixXd& Q_p, const Eigen::VectorXd& x0, int N,
                                     double lo, double hi, double du, double kkt_tol, double compl_tol,
                                     int max_iterations);

}  // namespace spm::design::detail
