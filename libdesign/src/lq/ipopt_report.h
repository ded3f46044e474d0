#pragma once
// Internal: the SolverReport of an Ipopt run (the CLQR's sparse and dense formulations, the
// inverse LQR's (37)-(38)), one table of Ipopt's codes for both. Not installed.
#include <coin/IpIpoptApplication.hpp>

#include "spm/sim/solver_report.h"

namespace spm::design::detail {

/// Ipopt's own name of an ApplicationReturnStatus ("Solve_Succeeded", ...; "Ipopt_Error" for
/// codes without one).
const char* IpoptName(int code);

/// SolverStatus of an ApplicationReturnStatus: Solve_Succeeded -> kConverged,
/// Solved_To_Acceptable_Level -> kAcceptable, Maximum_Iterations_Exceeded and
/// Maximum_CpuTime_Exceeded -> kMaxIterations, Infeasible_Problem_Detected -> kInfeasible,
/// Search_Direction_Becomes_Too_Small, Diverging_Iterates, Restoration_Failed,
/// Error_In_Step_Computation, Invalid_Number_Detected -> kNumericalFailure,
/// Not_Enough_Degrees_Of_Freedom, Invalid_Problem_Definition, Invalid_Option -> kInvalidInput,
/// the others (User_Requested_Stop, Feasible_Point_Found of square problems, internal errors)
/// -> kFailed.
sim::SolverStatus IpoptStatus(int code);

/// Report of an Ipopt run that returned `code` after `iterations`: status IpoptStatus(code),
/// native_code, native_name IpoptName(code); no residuals (the callers add their own checks).
sim::SolverReport IpoptReport(int code, int iterations);

/// Iteration count of app's last solve (0 when Ipopt has no statistics, e.g. it failed to start).
int IpoptIterations(Ipopt::IpoptApplication& app);

}  // namespace spm::design::detail
