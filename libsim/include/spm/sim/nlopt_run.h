#pragma once
// The one way the project runs NLopt: nlopt::opt::optimize with NLopt's exceptions turned into a
// SolverReport that carries NLopt's own code and name (nlopt_result_to_string).
#include <nlopt.hpp>
#include <vector>

#include "spm/sim/solver_report.h"

namespace spm::sim {

/// SolverStatus of an nlopt_result: SUCCESS, STOPVAL_REACHED, FTOL_REACHED, XTOL_REACHED ->
/// kConverged; MAXEVAL_REACHED, MAXTIME_REACHED -> kMaxIterations; ROUNDOFF_LIMITED ->
/// kNumericalFailure; INVALID_ARGS -> kInvalidInput; FAILURE, OUT_OF_MEMORY, FORCED_STOP -> kFailed.
SolverStatus NloptStatus(nlopt::result code);

/// Runs opt.optimize(x, f_min) (x: the start on entry, NLopt's answer on return, sized as
/// opt.get_dimension(); f_min: the objective there). NLopt's exceptions (roundoff_limited,
/// forced_stop, std::invalid_argument, std::bad_alloc, std::runtime_error: an objective that
/// throws stops NLopt with the matching code) become the code they stand for
/// (ROUNDOFF_LIMITED, FORCED_STOP, INVALID_ARGS, OUT_OF_MEMORY, FAILURE), with the exception's
/// what() as message. Returns status NloptStatus(code), native_code the nlopt_result,
/// native_name nlopt_result_to_string(code); iterations 0 (the caller counts its evaluations)
/// and no residuals. Throws nothing of NLopt's.
SolverReport RunNlopt(nlopt::opt& opt, std::vector<double>& x, double& f_min);

}  // namespace spm::sim
