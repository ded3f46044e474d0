#include "spm/sim/cvode_simulator.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <fmt/format.h>

namespace spm::sim {

namespace {

std::string FlagName(long flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name ? name : fmt::format("flag {}", flag);
  std::free(name);
  return out;
}

// Owns the SUNDIALS objects of one run.
struct CvodeResources {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  SUNMatrix J = nullptr;
  SUNLinearSolver ls = nullptr;
  void* mem = nullptr;
  ~CvodeResources() {
    if (mem) CVodeFree(&mem);
    if (ls) SUNLinSolFree(ls);
    if (J) SUNMatDestroy(J);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

// Keeps CVODE's last error message for the result instead of printing it to stderr.
void StoreErrorMessage(int, const char* module, const char* function, char* msg, void* eh_data) {
  *static_cast<std::string*>(eh_data) = fmt::format("{} {}: {}", module ? module : "",
                                                    function ? function : "", msg ? msg : "");
}

void CheckSetup(int flag, const char* call) {
  if (flag < 0) {
    throw NumericalError("SUNDIALS set-up call failed", fmt::format("ContinuousSimulator {}", call),
                         FlagName(flag));
  }
}

// Data seen by the right-hand side.
struct RhsData {
  const StateSpace* plant = nullptr;
  const std::vector<std::unique_ptr<Actuator>>* actuators = nullptr;
  const std::vector<int>* offsets = nullptr;  // z offset of each channel within the state
  Eigen::VectorXd u;                          // command held over the current interval
  Eigen::VectorXd v;                          // work: actuator outputs
};

int Rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<RhsData*>(user_data);
  const StateSpace& plant = *data->plant;
  const int n = plant.NumStates();
  const int m = plant.NumInputs();
  const sunrealtype* ys = N_VGetArrayPointer(y);
  sunrealtype* yd = N_VGetArrayPointer(ydot);
  if (data->actuators->empty()) {
    data->v = data->u;
  } else {
    for (int j = 0; j < m; ++j) {
      const Actuator& a = *(*data->actuators)[j];
      const double* z = ys + n + (*data->offsets)[j];
      data->v(j) = a.Output(t, data->u(j), z);
      a.Derivatives(t, data->u(j), 0.0, z, yd + n + (*data->offsets)[j]);
    }
  }
  Eigen::Map<const Eigen::VectorXd> x(ys, n);
  Eigen::Map<Eigen::VectorXd> xd(yd, n);
  xd.noalias() = plant.A * x + plant.B * data->v;
  const int total = static_cast<int>(N_VGetLength(y));
  for (int i = 0; i < total; ++i) {
    if (!std::isfinite(yd[i])) return -1;  // unrecoverable: CV_RHSFUNC_FAIL
  }
  return 0;
}

}  // namespace

ContinuousSimulator::ContinuousSimulator(const StateSpace& plant, const Actuator* actuator,
                                         const ContinuousSimulatorOptions& options)
    : plant_(plant), options_(options) {
  Validate(plant_, "ContinuousSimulator plant");
  Require(!plant_.IsDiscrete(), "ContinuousSimulator plant.ts_s", plant_.ts_s,
          "ts_s == 0 (continuous plant)");
  options_.Validate();
  if (actuator) {
    for (int j = 0; j < plant_.NumInputs(); ++j) actuators_.push_back(actuator->Clone());
  }
}

int ContinuousSimulator::NumActuatorStates() const {
  int total = 0;
  for (const auto& a : actuators_) total += a->NumStates();
  return total;
}

ContinuousSimulationResult ContinuousSimulator::Simulate(const Eigen::MatrixXd& u, double ts_s,
                                                         const Eigen::VectorXd& x0) {
  const int m = plant_.NumInputs();
  Require(u.cols() == m, "ContinuousSimulator::Simulate u columns", u.cols(),
          fmt::format("columns == inputs ({})", m));
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    if (!std::isfinite(u.data()[i])) {
      throw InputError("non-finite input sample", "ContinuousSimulator::Simulate u",
                       ErrorValue(u.data()[i]));
    }
  }
  return Run(u.rows(), ts_s, x0, [&u](Eigen::Index k, const Eigen::VectorXd&, Eigen::VectorXd& u_k) {
    u_k = u.row(k).transpose();
  });
}

ContinuousSimulationResult ContinuousSimulator::SimulateFeedback(const FeedbackLaw& law, Eigen::Index num_samples,
                                                                 double ts_s, const Eigen::VectorXd& x0) {
  Require(plant_.D.cwiseAbs().maxCoeff() == 0.0 || plant_.D.size() == 0, "ContinuousSimulator::SimulateFeedback plant.D",
          plant_.D.cwiseAbs().maxCoeff(), "D == 0 (strictly proper plant: the measurement precedes the input)");
  Require(num_samples >= 0, "ContinuousSimulator::SimulateFeedback num_samples", num_samples, "num_samples >= 0");
  Require(static_cast<bool>(law), "ContinuousSimulator::SimulateFeedback law", "empty", "a feedback law");
  return Run(num_samples, ts_s, x0, [&law, this](Eigen::Index k, const Eigen::VectorXd& y, Eigen::VectorXd& u_k) {
    law(k, y, u_k);
    for (Eigen::Index j = 0; j < u_k.size(); ++j) {
      if (!std::isfinite(u_k(j))) {
        throw InputError("non-finite input sample from the feedback law", "ContinuousSimulator::SimulateFeedback u",
                         ErrorValue(u_k(j)));
      }
    }
    Require(u_k.size() == plant_.NumInputs(), "ContinuousSimulator::SimulateFeedback u size", u_k.size(),
            "size == inputs");
  });
}

ContinuousSimulationResult ContinuousSimulator::Run(Eigen::Index num_samples, double ts_s, const Eigen::VectorXd& x0,
                                                    const FeedbackLaw& input) {
  const int n = plant_.NumStates(), m = plant_.NumInputs(), p = plant_.NumOutputs();
  Require(std::isfinite(ts_s) && ts_s > 0.0, "ContinuousSimulator::Simulate ts_s", ts_s,
          "ts_s > 0 and finite");
  Require(x0.size() == 0 || x0.size() == n, "ContinuousSimulator::Simulate x0 size", x0.size(),
          fmt::format("size 0 or states ({})", n));
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    Require(std::isfinite(x0(i)), fmt::format("ContinuousSimulator::Simulate x0[{}]", i), x0(i), "finite");
  }

  std::vector<int> offsets;
  int nz = 0;
  for (const auto& a : actuators_) {
    offsets.push_back(nz);
    nz += a->NumStates();
  }
  const int total = n + nz;

  ContinuousSimulationResult result;
  result.solver_flag_name = "CV_SUCCESS";
  result.t_s.resize(num_samples);
  result.y.resize(num_samples, p);
  result.x.resize(num_samples, n);
  result.v.resize(num_samples, m);
  result.z.resize(num_samples, nz);

  // State [x; z] in a plain vector (also when CVODE is not needed: total == 0).
  Eigen::VectorXd state = Eigen::VectorXd::Zero(total);
  if (x0.size() == n) state.head(n) = x0;
  const double rest = options_.rest_input_v;
  for (size_t j = 0; j < actuators_.size(); ++j) {
    actuators_[j]->Reset(rest);
    actuators_[j]->InitialStates(rest, state.data() + n + offsets[j]);
  }

  CvodeResources cv;
  RhsData data;
  data.plant = &plant_;
  data.actuators = &actuators_;
  data.offsets = &offsets;
  data.u = Eigen::VectorXd::Constant(m, rest);
  data.v = Eigen::VectorXd::Zero(m);
  if (total > 0 && num_samples > 1) {
    CheckSetup(SUNContext_Create(nullptr, &cv.ctx), "SUNContext_Create");
    cv.y = N_VNew_Serial(total, cv.ctx);
    if (!cv.y) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator N_VNew_Serial", "null");
    cv.mem = CVodeCreate(CV_BDF, cv.ctx);
    if (!cv.mem) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator CVodeCreate", "null");
    std::copy(state.data(), state.data() + total, N_VGetArrayPointer(cv.y));
    CheckSetup(CVodeSetErrHandlerFn(cv.mem, StoreErrorMessage, &result.solver_message),
               "CVodeSetErrHandlerFn");
    CheckSetup(CVodeInit(cv.mem, Rhs, 0.0, cv.y), "CVodeInit");
    CheckSetup(CVodeSStolerances(cv.mem, options_.rel_tol, options_.abs_tol), "CVodeSStolerances");
    CheckSetup(CVodeSetUserData(cv.mem, &data), "CVodeSetUserData");
    CheckSetup(CVodeSetMaxNumSteps(cv.mem, options_.max_steps_per_sample), "CVodeSetMaxNumSteps");
    CheckSetup(CVodeSetMaxOrd(cv.mem, options_.max_order), "CVodeSetMaxOrd");
    cv.J = SUNDenseMatrix(total, total, cv.ctx);
    if (!cv.J) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator SUNDenseMatrix", "null");
    cv.ls = SUNLinSol_Dense(cv.y, cv.J, cv.ctx);
    if (!cv.ls) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator SUNLinSol_Dense", "null");
    CheckSetup(CVodeSetLinearSolver(cv.mem, cv.ls, cv.J), "CVodeSetLinearSolver");
  }

  Eigen::VectorXd u_prev = Eigen::VectorXd::Constant(m, rest);
  Eigen::VectorXd y_free(p), u_k(m);
  Eigen::Index recorded = 0;
  for (Eigen::Index k = 0; k < num_samples; ++k) {
    const double t_k = static_cast<double>(k) * ts_s;
    // The input of the interval (a feedback law sees y = C x(t_k) before the edge).
    y_free.noalias() = plant_.C * state.head(n);
    input(k, y_free, u_k);
    // Sample edge: the actuators take the jump u_prev -> u[k].
    for (int j = 0; j < static_cast<int>(actuators_.size()); ++j) {
      actuators_[j]->BeginInterval(t_k, u_prev(j), u_k(j), state.data() + n + offsets[j]);
    }
    data.u = u_k;
    u_prev = data.u;
    // Record at t_k (after the edge).
    Eigen::VectorXd v(m);
    for (int j = 0; j < m; ++j) {
      v(j) = actuators_.empty() ? data.u(j)
                                : actuators_[j]->Output(t_k, data.u(j), state.data() + n + offsets[j]);
    }
    result.t_s(k) = t_k;
    result.x.row(k) = state.head(n).transpose();
    result.z.row(k) = state.tail(nz).transpose();
    result.v.row(k) = v.transpose();
    result.y.row(k) = (plant_.C * state.head(n) + plant_.D * v).transpose();
    recorded = k + 1;
    if (k + 1 == num_samples || total == 0) continue;

    // Integrate over [t_k, t_k+1] from the (possibly jumped) state.
    const double t_next = static_cast<double>(k + 1) * ts_s;
    sunrealtype* ys = N_VGetArrayPointer(cv.y);
    std::copy(state.data(), state.data() + total, ys);
    int flag = CVodeReInit(cv.mem, t_k, cv.y);
    if (flag >= 0) flag = CVodeSetStopTime(cv.mem, t_next);
    sunrealtype t_ret = t_k;
    if (flag >= 0) flag = CVode(cv.mem, t_next, cv.y, &t_ret, CV_NORMAL);
    long steps = 0;
    if (CVodeGetNumSteps(cv.mem, &steps) >= 0) result.num_steps += steps;
    if (flag < 0) {
      result.status = SimulationStatus::kSolverFailure;
      result.solver_flag = flag;
      result.solver_flag_name = FlagName(flag);
      result.failed_interval = static_cast<int>(k);
      break;
    }
    std::copy(ys, ys + total, state.data());
  }

  if (recorded < num_samples) {
    result.t_s.conservativeResize(recorded);
    result.y.conservativeResize(recorded, p);
    result.x.conservativeResize(recorded, n);
    result.v.conservativeResize(recorded, m);
    result.z.conservativeResize(recorded, nz);
  }
  return result;
}

}  // namespace spm::sim
