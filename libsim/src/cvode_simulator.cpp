#include "spm/sim/cvode_simulator.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <fmt/format.h>

#include "spm/sim/discretize.h"
#include "spm/sim/interconnect.h"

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

// Where the actuator states of each channel sit in the state [x; z].
struct StateLayout {
  std::vector<int> offsets;  // z offset of each channel
  int nz = 0;                // actuator states in total
  int total = 0;             // n + nz
};

StateLayout MakeLayout(int n, const std::vector<std::unique_ptr<Actuator>>& actuators) {
  StateLayout layout;
  for (const auto& a : actuators) {
    layout.offsets.push_back(layout.nz);
    layout.nz += a->NumStates();
  }
  layout.total = n + layout.nz;
  return layout;
}

// The exact sampled-data step of ContinuousIntegrator::kExactZoh: w = the state entries `index`
// (linear actuator states, then x), w <- ad w + bd s.
struct ExactZohStep {
  Eigen::MatrixXd ad, bd;
  std::vector<int> index;
  Eigen::VectorXd w, next;  // work
  void Apply(const Eigen::VectorXd& s, Eigen::VectorXd& state) {
    for (size_t i = 0; i < index.size(); ++i) w(static_cast<Eigen::Index>(i)) = state(index[i]);
    next.noalias() = ad * w;
    next.noalias() += bd * s;
    for (size_t i = 0; i < index.size(); ++i) state(index[i]) = next(static_cast<Eigen::Index>(i));
  }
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

ContinuousSimulationResult EmptyResult(Eigen::Index num_samples, int n, int m, int p, int nz) {
  ContinuousSimulationResult result;
  result.solver_flag_name = "CV_SUCCESS";
  result.t_s.resize(num_samples);
  result.y.resize(num_samples, p);
  result.x.resize(num_samples, n);
  result.v.resize(num_samples, m);
  result.z.resize(num_samples, nz);
  return result;
}

void TruncateResult(Eigen::Index recorded, ContinuousSimulationResult& result) {
  result.t_s.conservativeResize(recorded);
  result.y.conservativeResize(recorded, result.y.cols());
  result.x.conservativeResize(recorded, result.x.cols());
  result.v.conservativeResize(recorded, result.v.cols());
  result.z.conservativeResize(recorded, result.z.cols());
}

// CVODE BDF with the dense matrix and linear solver, started from `state` at t = 0.
void SetUpCvode(CvodeResources& cv, RhsData& data, const Eigen::VectorXd& state,
                const ContinuousSimulatorOptions& options, std::string* message) {
  const auto total = static_cast<sunindextype>(state.size());
  CheckSetup(SUNContext_Create(nullptr, &cv.ctx), "SUNContext_Create");
  cv.y = N_VNew_Serial(total, cv.ctx);
  if (!cv.y) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator N_VNew_Serial", "null");
  cv.mem = CVodeCreate(CV_BDF, cv.ctx);
  if (!cv.mem) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator CVodeCreate", "null");
  std::copy(state.data(), state.data() + total, N_VGetArrayPointer(cv.y));
  CheckSetup(CVodeSetErrHandlerFn(cv.mem, StoreErrorMessage, message), "CVodeSetErrHandlerFn");
  CheckSetup(CVodeInit(cv.mem, Rhs, 0.0, cv.y), "CVodeInit");
  CheckSetup(CVodeSStolerances(cv.mem, options.rel_tol, options.abs_tol), "CVodeSStolerances");
  CheckSetup(CVodeSetUserData(cv.mem, &data), "CVodeSetUserData");
  CheckSetup(CVodeSetMaxNumSteps(cv.mem, options.max_steps_per_sample), "CVodeSetMaxNumSteps");
  CheckSetup(CVodeSetMaxOrd(cv.mem, options.max_order), "CVodeSetMaxOrd");
  cv.J = SUNDenseMatrix(total, total, cv.ctx);
  if (!cv.J) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator SUNDenseMatrix", "null");
  cv.ls = SUNLinSol_Dense(cv.y, cv.J, cv.ctx);
  if (!cv.ls) throw NumericalError("SUNDIALS set-up call failed", "ContinuousSimulator SUNLinSol_Dense", "null");
  CheckSetup(CVodeSetLinearSolver(cv.mem, cv.ls, cv.J), "CVodeSetLinearSolver");
}

// One CVODE interval [t_k, t_next] from `state` (re-initialised: the right-hand side jumps at
// the edge); adds the steps taken to *steps. Returns CVODE's flag (< 0: failure, state unchanged).
int IntegrateInterval(CvodeResources& cv, double t_k, double t_next, Eigen::VectorXd& state, long* steps) {
  sunrealtype* ys = N_VGetArrayPointer(cv.y);
  std::copy(state.data(), state.data() + state.size(), ys);
  int flag = CVodeReInit(cv.mem, t_k, cv.y);
  if (flag >= 0) flag = CVodeSetStopTime(cv.mem, t_next);
  sunrealtype t_ret = t_k;
  if (flag >= 0) flag = CVode(cv.mem, t_next, cv.y, &t_ret, CV_NORMAL);
  long taken = 0;
  if (CVodeGetNumSteps(cv.mem, &taken) >= 0) *steps += taken;
  if (flag >= 0) std::copy(ys, ys + state.size(), state.data());
  return flag;
}

// The continuous linear part of kExactZoh: w = [z_l of every channel; x], input s (one per
// channel), i.e. the block-diagonal linear suffixes in series with the plant.
StateSpace HeldLinearPart(const StateSpace& plant, const std::vector<ZeroOrderHoldSplit>& splits) {
  const int m = plant.NumInputs();
  if (splits.empty()) return plant;  // no actuator: s = v = u
  int nl = 0;
  for (const auto& s : splits) nl += s.linear.NumStates();
  StateSpace lin;
  lin.A = Eigen::MatrixXd::Zero(nl, nl);
  lin.B = Eigen::MatrixXd::Zero(nl, m);
  lin.C = Eigen::MatrixXd::Zero(m, nl);
  lin.D = Eigen::MatrixXd::Zero(m, m);
  for (int j = 0, at = 0; j < m; ++j) {
    const StateSpace& l = splits[j].linear;
    const int k = l.NumStates();
    lin.A.block(at, at, k, k) = l.A;
    lin.B.block(at, j, k, 1) = l.B;
    lin.C.block(j, at, 1, k) = l.C;
    lin.D(j, j) = l.D(0, 0);
    at += k;
  }
  return Series(lin, plant);
}

ExactZohStep MakeExactZohStep(const StateSpace& plant, const std::vector<ZeroOrderHoldSplit>& splits,
                              const std::vector<int>& offsets, double ts_s) {
  const StateSpace d = C2dZoh(HeldLinearPart(plant, splits), ts_s);
  ExactZohStep step;
  step.ad = d.A;
  step.bd = d.B;
  const int n = plant.NumStates();
  for (size_t j = 0; j < splits.size(); ++j) {
    const int first = n + offsets[j] + splits[j].held_states;
    for (int i = 0; i < splits[j].linear.NumStates(); ++i) step.index.push_back(first + i);
  }
  for (int i = 0; i < n; ++i) step.index.push_back(i);
  step.w.resize(static_cast<Eigen::Index>(step.index.size()));
  step.next.resize(step.w.size());
  return step;
}

// Row k of the result at t_k, after the edge: x, z, v = N[u_k] and y = C x + D v.
void RecordSample(const StateSpace& plant, const std::vector<std::unique_ptr<Actuator>>& actuators, Eigen::Index k,
                  double t_k, const Eigen::VectorXd& u_k, const Eigen::VectorXd& state, const StateLayout& layout,
                  ContinuousSimulationResult& result) {
  const int n = plant.NumStates(), m = plant.NumInputs();
  Eigen::VectorXd v(m);
  for (int j = 0; j < m; ++j) {
    v(j) = actuators.empty() ? u_k(j) : actuators[j]->Output(t_k, u_k(j), state.data() + n + layout.offsets[j]);
  }
  result.t_s(k) = t_k;
  result.x.row(k) = state.head(n).transpose();
  result.z.row(k) = state.tail(layout.nz).transpose();
  result.v.row(k) = v.transpose();
  result.y.row(k) = (plant.C * state.head(n) + plant.D * v).transpose();
}

}  // namespace

ContinuousSimulator::ContinuousSimulator(const StateSpace& plant, const Actuator* actuator,
                                         const ContinuousSimulatorOptions& options, ContinuousIntegrator integrator)
    : plant_(plant), options_(options), integrator_(integrator) {
  Validate(plant_, "ContinuousSimulator plant");
  Require(!plant_.IsDiscrete(), "ContinuousSimulator plant.ts_s", plant_.ts_s,
          "ts_s == 0 (continuous plant)");
  options_.Validate();
  if (actuator) {
    for (int j = 0; j < plant_.NumInputs(); ++j) actuators_.push_back(actuator->Clone());
  }
  if (integrator_ == ContinuousIntegrator::kExactZoh) {
    for (const auto& a : actuators_) splits_.push_back(SplitForZeroOrderHold(*a));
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
  const StateLayout layout = MakeLayout(n, actuators_);
  ContinuousSimulationResult result = EmptyResult(num_samples, n, m, p, layout.nz);

  // State [x; z] in a plain vector (also when CVODE is not needed: total == 0).
  Eigen::VectorXd state = Eigen::VectorXd::Zero(layout.total);
  if (x0.size() == n) state.head(n) = x0;
  const double rest = options_.rest_input_v;
  for (size_t j = 0; j < actuators_.size(); ++j) {
    actuators_[j]->Reset(rest);
    actuators_[j]->InitialStates(rest, state.data() + n + layout.offsets[j]);
  }

  const bool exact = integrator_ == ContinuousIntegrator::kExactZoh;
  CvodeResources cv;
  RhsData data{&plant_, &actuators_, &layout.offsets, Eigen::VectorXd::Constant(m, rest), Eigen::VectorXd::Zero(m)};
  ExactZohStep zoh;
  if (layout.total > 0 && num_samples > 1) {
    if (exact) {
      zoh = MakeExactZohStep(plant_, splits_, layout.offsets, ts_s);
    } else {
      SetUpCvode(cv, data, state, options_, &result.solver_message);
    }
  }

  Eigen::VectorXd u_prev = Eigen::VectorXd::Constant(m, rest);
  Eigen::VectorXd y_free(p), u_k(m), s_k(m);
  Eigen::Index recorded = 0;
  for (Eigen::Index k = 0; k < num_samples; ++k) {
    const double t_k = static_cast<double>(k) * ts_s;
    // The input of the interval (a feedback law sees y = C x(t_k) before the edge).
    y_free.noalias() = plant_.C * state.head(n);
    input(k, y_free, u_k);
    // Sample edge: the actuators take the jump u_prev -> u[k].
    for (int j = 0; j < static_cast<int>(actuators_.size()); ++j) {
      actuators_[j]->BeginInterval(t_k, u_prev(j), u_k(j), state.data() + n + layout.offsets[j]);
    }
    data.u = u_k;
    u_prev = u_k;
    RecordSample(plant_, actuators_, k, t_k, u_k, state, layout, result);
    recorded = k + 1;
    if (k + 1 == num_samples || layout.total == 0) continue;

    // Integrate over [t_k, t_k+1] from the (possibly jumped) state.
    if (exact) {
      for (int j = 0; j < m; ++j) {
        s_k(j) = actuators_.empty() ? u_k(j) : splits_[j].HeldOutput(t_k, u_k(j), state.data() + n + layout.offsets[j]);
      }
      zoh.Apply(s_k, state);
      continue;
    }
    const int flag = IntegrateInterval(cv, t_k, static_cast<double>(k + 1) * ts_s, state, &result.num_steps);
    if (flag < 0) {
      result.status = SimulationStatus::kSolverFailure;
      result.solver_flag = flag;
      result.solver_flag_name = FlagName(flag);
      result.failed_interval = static_cast<int>(k);
      break;
    }
  }
  if (recorded < num_samples) TruncateResult(recorded, result);
  return result;
}

}  // namespace spm::sim
