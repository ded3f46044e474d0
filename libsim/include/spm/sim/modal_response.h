#pragma once
// A SISO model's frequency response on a grid from its complex diagonal (modal) form: n complex
// divisions per frequency instead of the O(n^2) Hessenberg solve of FrequencyResponseSiso, with
// an a-posteriori error estimate so that a caller can fall back to the Hessenberg path where the
// modal form is not accurate (ill-conditioned eigenvectors, residues that cancel).
#include <string>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// G(s) = D + sum_i r_i / (s - lambda_i), from the balanced A_b = S^-1 A S (LAPACK dgebal, scaling
/// by powers of 2) = V diag(lambda) V^-1 (Eigen::ComplexEigenSolver), r_i = (C S V)_i (V^-1 S^-1 B)_i;
/// s = jw (continuous) or e^{jw ts} (discrete, times e^{-jw ts n_d}).
struct ModalSiso {
  Eigen::VectorXcd lambda;        ///< eigenvalues of A (n)
  Eigen::VectorXcd residue;       ///< residues r_i (n)
  Eigen::VectorXd residue_abs;    ///< |r_i| (n), for the error estimate
  double d = 0.0;                 ///< feedthrough D
  double ts_s = 0.0;              ///< the model's sample time (0: continuous)
  int input_delay_samples = 0;    ///< the model's input delay (discrete)
  double eigvec_condition = 1.0;  ///< kappa_1(V) = ||V||_1 ||V^-1||_1 of A_b's eigenvectors (unit 2-norm)
};

enum class ModalStatus {
  kOk,              ///< the modal form is built
  kIllConditioned,  ///< kappa_1(V) above the caller's bound (nearly defective A): use the Hessenberg path
  kNotConverged,    ///< the eigenvalue iteration did not converge
};

/// Result of MakeModalSiso: model valid when Ok(); message says why not otherwise.
struct ModalSisoResult {
  ModalSiso model;
  ModalStatus status = ModalStatus::kOk;
  std::string message;
  bool Ok() const { return status == ModalStatus::kOk; }
};

/// The modal form of a SISO model (sizes: A n x n, n >= 0). Cost O(n^3) once. kIllConditioned
/// when kappa_1(V) > max_condition (> 0). Throws InputError (invalid or non-SISO sys,
/// max_condition <= 0), NumericalError (dgebal failed).
ModalSisoResult MakeModalSiso(const StateSpace& sys, double max_condition = 1e8);

/// G on the grid omega (rad per the model's time unit; any order) and the estimate of its
/// relative error: per point e_i = n eps kappa_1(V) (|D| + sum_j |r_j| / |s_i - lambda_j|) / |G_i|
/// (round-off of the eigendecomposition, amplified by the cancellation of the terms), and
/// max_rel_error = max_i e_i (infinite where G_i = 0 or s_i hits an eigenvalue). Sizes: omega
/// n_w, response n_w. Throws InputError (a non-finite frequency).
struct ModalResponse {
  Eigen::VectorXcd response;   ///< G(s_i)
  double max_rel_error = 0.0;  ///< max_i e_i
};
ModalResponse ModalFrequencyResponse(const ModalSiso& model, const Eigen::VectorXd& omega);

}  // namespace spm::sim
