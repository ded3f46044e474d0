#include "spm/sim/nlopt_run.h"

#include <new>
#include <stdexcept>

namespace spm::sim {

namespace {

SolverReport NloptReport(nlopt::result code, const char* message) {
  SolverReport r;
  r.status = NloptStatus(code);
  r.native_code = static_cast<int>(code);
  r.native_name = nlopt_result_to_string(static_cast<nlopt_result>(code));  // NLopt's own names
  r.message = message;
  return r;
}

}  // namespace

SolverStatus NloptStatus(nlopt::result code) {
  switch (code) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED: return SolverStatus::kConverged;
    case nlopt::MAXEVAL_REACHED:
    case nlopt::MAXTIME_REACHED: return SolverStatus::kMaxIterations;
    case nlopt::ROUNDOFF_LIMITED: return SolverStatus::kNumericalFailure;
    case nlopt::INVALID_ARGS: return SolverStatus::kInvalidInput;
    default: return SolverStatus::kFailed;  // FAILURE, OUT_OF_MEMORY, FORCED_STOP
  }
}

SolverReport RunNlopt(nlopt::opt& opt, std::vector<double>& x, double& f_min) {
  // Most derived first: roundoff_limited and forced_stop are runtime_errors.
  try {
    return NloptReport(opt.optimize(x, f_min), "");
  } catch (const nlopt::roundoff_limited& e) {
    return NloptReport(nlopt::ROUNDOFF_LIMITED, e.what());
  } catch (const nlopt::forced_stop& e) {
    return NloptReport(nlopt::FORCED_STOP, e.what());
  } catch (const std::invalid_argument& e) {
    return NloptReport(nlopt::INVALID_ARGS, e.what());
  } catch (const std::bad_alloc& e) {
    return NloptReport(nlopt::OUT_OF_MEMORY, e.what());
  } catch (const std::runtime_error& e) {
    return NloptReport(nlopt::FAILURE, e.what());
  }
}

}  // namespace spm::sim
