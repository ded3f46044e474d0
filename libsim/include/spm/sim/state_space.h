#pragma once
// LTI model types: state space (continuous or discrete, with an input delay in samples),
// zero-pole-gain and polynomial transfer functions (SISO).
#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

namespace spm::sim {

using Complex = std::complex<double>;
using ComplexVector = std::vector<Complex>;

/// x' = A x + B u (ts_s = 0) or x[k+1] = A x[k] + B u[k - input_delay_samples] (ts_s > 0);
/// y = C x + D u. Sizes: A n x n, B n x m, C p x n, D p x m (n may be 0: a static gain).
/// Time unit: seconds for discrete models (ts_s); for continuous models the unit of s is the
/// model's own (the STM models of Zou & Devasia use rad/ms) and is stated by the study.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  double ts_s = 0.0;             ///< sample time in s; 0 = continuous time
  int input_delay_samples = 0;   ///< discrete models only; >= 0

  int NumStates() const { return static_cast<int>(A.rows()); }
  int NumInputs() const { return static_cast<int>(B.cols()); }
  int NumOutputs() const { return static_cast<int>(C.rows()); }
  bool IsDiscrete() const { return ts_s > 0.0; }
};

/// Checks sizes, finiteness, ts_s >= 0, delay >= 0 and delay == 0 for continuous models.
/// Throws spm::InputError naming `where` and the first offending value.
void Validate(const StateSpace& sys, const std::string& where = "model");

/// SISO zero-pole-gain model: G(s) = gain * prod(s - z_i) / prod(s - p_j). Complex zeros and
/// poles must come in conjugate pairs (checked to 1e-9 relative by the converters).
struct Zpk {
  ComplexVector zeros;
  ComplexVector poles;
  double gain = 1.0;
  double ts_s = 0.0;  ///< 0 = continuous (s), > 0 = discrete (z)
};

/// SISO polynomial transfer function num(s)/den(s), coefficients in descending powers
/// (den(0) != 0). Only for low-order weights and controllers: high-order plants are kept in
/// state space or ZPK.
struct TransferFunction {
  Eigen::VectorXd num;
  Eigen::VectorXd den;
  double ts_s = 0.0;
};

}  // namespace spm::sim
