#pragma once
// Internal: structured primal-dual interior-point solver of the constrained LQR (28) (the
// "riccati" formulation of SolveClqr). Not installed; see clqr.h for the problem.
#include <Eigen/Dense>
#include <algorithm>

#include "spm/sim/solver_report.h"

namespace spm::design::detail {

/// The slew pairs of (28e), the one description every formulation and the checks of SolveClqr
/// use: |u_bar(k) - u_bar(k-1)| <= du for k = first..N-1, with first = 1 (the paper) or 0
/// (ClqrOptions::slew_from_previous_input), where u_bar(-1) = u_bar_before is data.
struct SlewPairs {
  int first = 1;              ///< first k of a slew pair: 1, or 0 with a known u_bar(-1)
  double u_bar_before = 0.0;  ///< u_bar(-1) = u_prev - u_ss (V), used when first = 0
  /// Number of pairs for N inputs.
  int Count(int N) const { return std::max(0, N - first); }
  /// u_bar(k) - u_bar(k-1) for k >= first (u_bar(-1) = u_bar_before).
  double Slew(const Eigen::VectorXd& u_bar, int k) const { return u_bar(k) - (k > 0 ? u_bar(k - 1) : u_bar_before); }
};

/// The interior point's own codes (RiccatiIpmResult::status).
enum RiccatiIpmCode : int {
  kIpmConverged = 0,       ///< kkt_tol and compl_tol met
  kIpmIterationLimit = 1,  ///< max_iterations reached
  kIpmStepCollapsed = 2,   ///< step length below 1e-12 or not finite
  kIpmStalled = 3,         ///< complementarity on target, the dual residual no longer shrinking
};

/// Report of the interior point in the solver convention: code 0 -> kConverged ("converged"),
/// 1 -> kMaxIterations ("iteration_limit"), 2 -> kNumericalFailure ("step_collapsed"),
/// 3 -> kAcceptable ("stalled": the best iterate, accepted by SolveClqr when its checks pass).
sim::SolverReport RiccatiIpmReport(int code, int iterations);

/// Problem (28) in the error coordinates, as the interior point sees it:
///   min sum_{k<N} x_k^T Q x_k + r u_k^2 + x_N^T Q_p x_N,  x_{k+1} = A x_k + B u_k, x_0 = x0,
///   lo <= u_k <= hi (k = 0..N-1), |u_k - u_{k-1}| <= du (k = slew.first..N-1).
/// Sizes: A n x n, B n, Q and Q_p n x n, x0 n.
struct RiccatiIpmProblem {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::MatrixXd Q;
  double r = 1.0;        ///< input weight, > 0
  Eigen::MatrixXd Q_p;   ///< terminal weight
  Eigen::VectorXd x0;    ///< x_e(0)
  int N = 1;             ///< horizon, > 0
  double lo = -1.0;      ///< lower input bound (V), < 0
  double hi = 1.0;       ///< upper input bound (V), > 0
  double du = 1.0;       ///< slew limit (V per sample), > 0
  SlewPairs slew;        ///< which slew pairs are bounded; u_{-1} when slew.first = 0
};

/// Stopping rules of the interior point.
struct RiccatiIpmSettings {
  double kkt_tol = 1e-9;     ///< relative reduced-gradient residual target (SolveClqr: 0.1 kkt_tol)
  double compl_tol = 1e-10;  ///< max s_i lambda_i target relative to max(1, |J|) (SolveClqr: 0.01 feasibility_tol)
  int max_iterations = 200;  ///< iteration limit, >= 1
};

/// Result of SolveClqrRiccatiIpm.
struct RiccatiIpmResult {
  Eigen::VectorXd u;        ///< N inputs u_bar
  Eigen::MatrixXd x;        ///< (N + 1) x n states x_e(0..N) (rows), exact simulation of u
  int iterations = 0;
  /// RiccatiIpmCode: 0 converged (kkt_tol and compl_tol met), 1 iteration limit, 2 step length
  /// collapsed or not finite, 3 stalled: complementarity on target but the dual residual no
  /// longer shrinking (the rounding level of W = lambda / s). For 1-3, u, x, kkt and
  /// complementarity are those of the best iterate seen (smallest max(kkt / kkt_tol,
  /// complementarity / target)).
  int status = kIpmConverged;
  double kkt = 0.0;         ///< ||grad_u J + G^T lambda||_inf / max(1, ||grad_u J||_inf) (reduced gradient)
  double complementarity = 0.0;  ///< max_i s_i lambda_i
  double objective = 0.0;   ///< (28a)
  /// true: kkt and complementarity are those of least-squares multipliers on the active set
  /// (the interior point's own multipliers had not reached kkt_tol when u had converged).
  bool polished = false;
  /// true: the Newton matrix was factored in the real modal realization of A (block diagonal,
  /// O(n^2) per stage); false: in the given one (O(n^3) per stage).
  bool modal = false;
  double modal_condition = 1.0;      ///< cond_2 of the modal basis (1 when not modal)
  double flops_per_iteration = 0.0;  ///< counted from the operation sizes (see FlopsPerIteration)
  double time_ms = 0.0;
};

/// Mehrotra predictor-corrector interior-point method for the RiccatiIpmProblem, with the
/// dynamics kept exactly (the iterates are simulations of u) and each Newton system solved as
/// an LQ problem by a backward Riccati recursion on the state [x_k; u_{k-1}] (the slew barrier
/// couples consecutive inputs): O(N n^3) per iteration instead of a sparse LDL^T of the full KKT
/// matrix. With slew.first = 0, u_{-1} = slew.u_bar_before is data, so the k = 0 pair bounds u_0
/// alone and is one more pair of slacks.
/// Preconditions (checked by SolveClqr, asserted nowhere else): lo < 0 < hi, du > 0, r > 0,
/// Q, Q_p >= 0, and with slew.first = 0 lo - du < u_{-1} < hi + du (an interior: the start is
/// then the ramp from the middle of u_0's admissible interval towards 0 in steps of du / 2,
/// else u = 0).
/// Stops when the relative reduced-gradient residual <= kkt_tol and max s_i lambda_i <=
/// compl_tol max(1, |J|); a non-finite or vanishing step ends with status 2, three iterations
/// without a better iterate once complementarity is on target with status 3 (best iterate).
/// The slacks are iterated (primal residual G u + s - h in the step), and the slew coupling is
/// eliminated in a cancellation-free form (see FactorNewtonMatrix); once complementarity is on
/// target and the interior point's multipliers lag, least-squares multipliers on the active set
/// certify u (polished = true). The residuals, the objective and the iterates are those of the
/// problem as given; only the Riccati factors of the Newton matrix (which does not depend on the
/// state coordinates) are computed in the real modal realization x = T z, T^-1 A T block
/// diagonal, when cond_2(T) <= 1e6 (then O(N n^2) per iteration; else O(N n^3)); every per-stage
/// buffer is allocated once per solve. Throws nothing.
RiccatiIpmResult SolveClqrRiccatiIpm(const RiccatiIpmProblem& problem, const RiccatiIpmSettings& settings);

}  // namespace spm::design::detail
