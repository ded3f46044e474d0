#include "spm/sim/solver_report.h"

namespace spm::sim {

const char* ToString(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged: return "converged";
    case SolverStatus::kAcceptable: return "acceptable";
    case SolverStatus::kMaxIterations: return "max_iterations";
    case SolverStatus::kInfeasible: return "infeasible";
    case SolverStatus::kNumericalFailure: return "numerical_failure";
    case SolverStatus::kInvalidInput: return "invalid_input";
    case SolverStatus::kFailed: return "failed";
    case SolverStatus::kNotRun: return "not_run";
  }
  return "unknown";
}

}  // namespace spm::sim
