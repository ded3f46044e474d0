#include "spm/sim/simulate.h"

#include <cmath>
#include <fmt/format.h>

#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"

namespace spm::sim {

namespace {

void RequireFiniteInput(const Eigen::MatrixXd& u, const char* where) {
  for (Eigen::Index j = 0; j < u.cols(); ++j) {
    for (Eigen::Index i = 0; i < u.rows(); ++i) {
      if (!std::isfinite(u(i, j))) {
        throw InputError("non-finite input sample", fmt::format("{} u[{}][{}]", where, i, j),
                         ErrorValue(u(i, j)));
      }
    }
  }
}

}  // namespace

LsimResult Lsim(const StateSpace& sys, const Eigen::MatrixXd& u, const Eigen::VectorXd& x0) {
  Validate(sys, "Lsim sys");
  Require(sys.IsDiscrete(), "Lsim sys.ts_s", sys.ts_s, "ts_s > 0 (discrete model; use LsimZoh)");
  const int n = sys.NumStates(), m = sys.NumInputs(), p = sys.NumOutputs();
  Require(u.cols() == m, "Lsim u columns", u.cols(), fmt::format("columns == inputs ({})", m));
  Require(x0.size() == 0 || x0.size() == n, "Lsim x0 size", x0.size(),
          fmt::format("size 0 or states ({})", n));
  RequireFiniteInput(u, "Lsim");
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    if (!std::isfinite(x0(i))) {
      throw InputError("non-finite initial state", fmt::format("Lsim x0[{}]", i), ErrorValue(x0(i)));
    }
  }

  const Eigen::Index num_samples = u.rows();
  const int nd = sys.input_delay_samples;
  // Column-major work arrays: one column per sample.
  const Eigen::MatrixXd ut = u.transpose();  // m x N
  Eigen::MatrixXd xs(n, num_samples);
  Eigen::MatrixXd ys(p, num_samples);
  Eigen::VectorXd x = x0.size() == n ? x0 : Eigen::VectorXd::Zero(n);
  Eigen::VectorXd x_next(n);
  for (Eigen::Index k = 0; k < num_samples; ++k) {
    xs.col(k) = x;
    const Eigen::Index j = k - nd;  // delayed input index
    if (j >= 0) {
      ys.col(k).noalias() = sys.C * x + sys.D * ut.col(j);
      x_next.noalias() = sys.A * x + sys.B * ut.col(j);
    } else {
      ys.col(k).noalias() = sys.C * x;
      x_next.noalias() = sys.A * x;
    }
    x.swap(x_next);
  }

  LsimResult result;
  result.t_s = Eigen::VectorXd::LinSpaced(num_samples, 0.0, static_cast<double>(num_samples - 1)) * sys.ts_s;
  if (num_samples == 1) result.t_s(0) = 0.0;
  result.y = ys.transpose();
  result.x = xs.transpose();
  result.x_final = x;
  return result;
}

LsimResult LsimZoh(const StateSpace& continuous, const Eigen::MatrixXd& u, double sample_time,
                   const Eigen::VectorXd& x0) {
  Validate(continuous, "LsimZoh continuous");
  Require(!continuous.IsDiscrete(), "LsimZoh continuous.ts_s", continuous.ts_s,
          "ts_s == 0 (continuous model; use Lsim)");
  Require(std::isfinite(sample_time) && sample_time > 0.0, "LsimZoh sample_time", sample_time,
          "sample_time > 0 and finite");
  const StateSpace discrete = C2dZoh(continuous, sample_time);
  return Lsim(discrete, u, x0);
}

}  // namespace spm::sim
