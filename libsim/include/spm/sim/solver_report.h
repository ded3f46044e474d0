#pragma once
// One convention for what an iterative or direct solver reports (Ipopt, NLopt, the CLQR interior
// point, the DARE/CARE solvers, the Levenberg-Marquardt refinement): a status of the project's
// own, SolverStatus, kept apart from the solver's own code and name (as OSQP's OSQPInfo keeps its
// status apart from its error codes, and Ceres' Solver::Summary its termination type apart from
// its message), the iterations and the residuals. A result struct holds one SolverReport
// (`solver`) beside its own outcome (e.g. ClqrStatus) and says Ok().
#include <limits>
#include <string>

namespace spm::sim {

/// Outcome of a solver run, common to every solver of the project.
enum class SolverStatus {
  kConverged = 0,     ///< the solver's tolerances were met
  kAcceptable,        ///< stopped at a looser level the caller accepts (Ipopt Solved_To_Acceptable_Level,
                      ///< the CLQR interior point's stall at the rounding level)
  kMaxIterations,     ///< iteration, evaluation or time limit reached (the point returned is the last / best)
  kInfeasible,        ///< the problem has no (feasible / stabilizing) solution
  kNumericalFailure,  ///< step collapsed, round-off limited, non-finite values, factorization failed
  kInvalidInput,      ///< the solver rejected the problem or an option
  kFailed,            ///< any other failure (forced stop, out of memory, user stop)
  kNotRun,            ///< the solver was not run
};

/// "converged", "acceptable", "max_iterations", "infeasible", "numerical_failure",
/// "invalid_input", "failed", "not_run".
const char* ToString(SolverStatus status);

/// What one solver run reports.
struct SolverReport {
  SolverStatus status = SolverStatus::kNotRun;
  int native_code = 0;      ///< the solver's own code (Ipopt ApplicationReturnStatus, nlopt_result, ...)
  std::string native_name;  ///< the solver's own name of that code (e.g. "Solve_Succeeded", "STOPVAL_REACHED")
  int iterations = 0;       ///< iterations (NLopt: objective evaluations)
  /// Primal residual (constraint violation, equation residual) in the solver's own measure; NaN
  /// when the solver has none.
  double primal_residual = std::numeric_limits<double>::quiet_NaN();
  /// Dual residual (KKT stationarity, gradient); NaN when the solver has none.
  double dual_residual = std::numeric_limits<double>::quiet_NaN();
  std::string message;      ///< reason or detail (empty when nothing to say)
  /// kConverged or kAcceptable.
  bool Ok() const { return status == SolverStatus::kConverged || status == SolverStatus::kAcceptable; }
};

}  // namespace spm::sim
