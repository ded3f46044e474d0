#pragma once
// Linear simulation (lsim) of state-space models: discrete time with the input delay handled
// exactly, and continuous time through the exact zero-order-hold discretization (C2dZoh).
#include <Eigen/Dense>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// Trajectories of a linear simulation over N samples.
struct LsimResult {
  Eigen::VectorXd t_s;      ///< N sample instants k * ts (k = 0..N-1), in the model's time unit
  Eigen::MatrixXd y;        ///< N x p outputs y[k]
  Eigen::MatrixXd x;        ///< N x n plant states x[k] (delay buffer not included)
  Eigen::VectorXd x_final;  ///< n plant state x[N] after the last sample
};

/// Discrete-time lsim of sys (ts_s > 0) with its input delay n_d = sys.input_delay_samples:
///   x[k+1] = A x[k] + B u[k - n_d],   y[k] = C x[k] + D u[k - n_d],   k = 0..N-1,
/// i.e. the transfer function G(z) z^-n_d (as in FrequencyResponse and Braker & Pao eqs. (2)-(7)).
/// Inputs before the record are zero (u[j] = 0 for j < 0: the delay line starts empty).
/// Sizes: u is N x m (one row per sample, N >= 0), x0 has n entries or is empty (zero state).
/// Returns y (N x p), x (N x n), x_final. Cost O(N (n^2 + n m + p n + p m)).
/// Throws InputError for a continuous or invalid model, a column count != m, a wrong x0 size or
/// a non-finite input.
LsimResult Lsim(const StateSpace& sys, const Eigen::MatrixXd& u,
                const Eigen::VectorXd& x0 = Eigen::VectorXd());

/// Continuous-time lsim for piecewise-constant inputs (zero-order hold at sample_time): exact
/// by C2dZoh (x at the sample instants is exact up to the matrix exponential's rounding), then
/// Lsim. u[k] is held on [k T, (k+1) T); y[k] = C x(kT) + D u[k]. sample_time is in the model's
/// own time unit (seconds unless the study says otherwise); result t_s in that unit too.
/// Sizes as in Lsim. Throws InputError for a discrete or invalid model, sample_time <= 0 or not
/// finite, and the errors of Lsim.
LsimResult LsimZoh(const StateSpace& continuous, const Eigen::MatrixXd& u, double sample_time,
                   const Eigen::VectorXd& x0 = Eigen::VectorXd());

}  // namespace spm::sim
