#include "ipopt_report.h"

#include <coin/IpSolveStatistics.hpp>

namespace spm::design::detail {

const char* IpoptName(int code) {
  switch (code) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "Ipopt_Error";
  }
}

sim::SolverStatus IpoptStatus(int code) {
  using sim::SolverStatus;
  switch (code) {
    case Ipopt::Solve_Succeeded: return SolverStatus::kConverged;
    case Ipopt::Solved_To_Acceptable_Level: return SolverStatus::kAcceptable;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded: return SolverStatus::kMaxIterations;
    case Ipopt::Infeasible_Problem_Detected: return SolverStatus::kInfeasible;
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Diverging_Iterates:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected: return SolverStatus::kNumericalFailure;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Invalid_Option: return SolverStatus::kInvalidInput;
    default: return SolverStatus::kFailed;
  }
}

sim::SolverReport IpoptReport(int code, int iterations) {
  sim::SolverReport r;
  r.status = IpoptStatus(code);
  r.native_code = code;
  r.native_name = IpoptName(code);
  r.iterations = iterations;
  return r;
}

int IpoptIterations(Ipopt::IpoptApplication& app) {
  return Ipopt::IsValid(app.Statistics()) ? app.Statistics()->IterationCount() : 0;
}

}  // namespace spm::design::detail
