#include "spm/sim/discretize.h"

#include <fmt/format.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "spm/sim/errors.h"

namespace spm::sim {

StateSpace C2dZoh(const StateSpace& continuous, double ts_s) {
  Validate(continuous, "C2dZoh(continuous)");
  if (continuous.IsDiscrete()) {
    throw InputError("C2dZoh needs a continuous model", "C2dZoh(continuous).ts_s",
                     ErrorValue(continuous.ts_s));
  }
  Require(std::isfinite(ts_s) && ts_s > 0.0, "C2dZoh(ts_s)", ts_s, "ts_s > 0 and finite");
  const int n = continuous.NumStates(), m = continuous.NumInputs();
  StateSpace out;
  out.C = continuous.C;
  out.D = continuous.D;
  out.ts_s = ts_s;
  out.input_delay_samples = 0;
  if (n == 0) {
    out.A.resize(0, 0);
    out.B.resize(0, m);
    return out;
  }
  // expm([A B; 0 0] ts) = [Ad Bd; 0 I] (Van Loan): Bd = int_0^ts e^{A t} dt B without
  // inverting A (works for integrators).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = continuous.A * ts_s;
  M.topRightCorner(n, m) = continuous.B * ts_s;
  const Eigen::MatrixXd E = M.exp();
  if (!E.allFinite()) {
    throw NumericalError("matrix exponential overflowed", "C2dZoh",
                         fmt::format("||A ts|| = {}", (continuous.A * ts_s).norm()));
  }
  out.A = E.topLeftCorner(n, n);
  out.B = E.topRightCorner(n, m);
  return out;
}

StateSpace AppendDelayStates(const StateSpace& discrete) {
  Validate(discrete, "AppendDelayStates(discrete)");
  if (!discrete.IsDiscrete()) {
    throw InputError("AppendDelayStates needs a discrete model", "AppendDelayStates(discrete).ts_s",
                     ErrorValue(discrete.ts_s));
  }
  const int nd = discrete.input_delay_samples;
  if (nd == 0) return discrete;
  const int ns = discrete.NumStates(), m = discrete.NumInputs(), p = discrete.NumOutputs();
  const int nx = nd * m;  // one chain of nd states per input
  StateSpace out;
  out.ts_s = discrete.ts_s;
  out.input_delay_samples = 0;
  // Braker & Pao eqs. (4)-(6), per input channel: x_d = [u(k-nd); ...; u(k-1)] (blocks of m),
  // Phi = [A Psi; 0 S], Psi = [B 0], S the block left shift, Gamma = [0; e_nd (x) I_m],
  // H = [C, D, 0]: the feedthrough D acts on the delayed input too, so G_2 = G_1 z^-nd.
  out.A = Eigen::MatrixXd::Zero(ns + nx, ns + nx);
  out.A.topLeftCorner(ns, ns) = discrete.A;
  out.A.block(0, ns, ns, m) = discrete.B;  // Psi
  for (int k = 0; k + 1 < nd; ++k) {
    out.A.block(ns + k * m, ns + (k + 1) * m, m, m).setIdentity();  // S
  }
  out.B = Eigen::MatrixXd::Zero(ns + nx, m);
  out.B.bottomRows(m).setIdentity();  // Gamma
  out.C = Eigen::MatrixXd::Zero(p, ns + nx);
  out.C.leftCols(ns) = discrete.C;
  out.C.block(0, ns, p, m) = discrete.D;
  out.D = Eigen::MatrixXd::Zero(p, m);
  return out;
}

}  // namespace spm::sim
