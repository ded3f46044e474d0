#pragma once
// Conversions between model forms. State-space methods throughout: no polynomial is expanded
// and rooted where a structured method exists.
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Minimal real state-space realization of a proper ZPK model as a cascade of first- and
/// second-order real sections (each pair of conjugate poles with at most one pair of zeros),
/// which keeps lightly damped high-order models well conditioned.
/// Preconditions: #zeros <= #poles, conjugate pairs complete, finite values.
/// Throws InputError (improper model, unpaired complex value, NaN).
StateSpace ZpkToStateSpace(const Zpk& zpk);

/// Realization of a proper SISO transfer function (observer canonical form, then balanced by
/// Eigen-free diagonal scaling). Throws InputError when improper, den leading coefficient is 0,
/// or coefficients are not finite.
StateSpace TfToStateSpace(const TransferFunction& tf);

/// Poles: eigenvalues of A (Eigen's real Schur/EigenSolver), sorted by (real, imag).
ComplexVector Poles(const StateSpace& sys);

/// Transmission zeros of a square system from the Rosenbrock pencil
/// ([A B; C D] - lambda [I 0; 0 0]) by the QZ algorithm (Eigen::GeneralizedEigenSolver), infinite
/// generalized eigenvalues (|beta| <= tol * |alpha|) dropped. Sorted by (real, imag).
/// Throws InputError when the system is not square.
ComplexVector TransmissionZeros(const StateSpace& sys);

/// ZPK form of a SISO model: poles, transmission zeros and the gain, the latter taken as the
/// ratio of the first nonzero Markov parameter (C A^(r-1) B, or D) to the monic leading term.
Zpk StateSpaceToZpk(const StateSpace& sys);

/// Steady-state gain: D - C A^-1 B (continuous) or D + C (I - A)^-1 B (discrete), p x m.
/// Throws InputError when the model has a pole at s = 0 / z = 1 (gain is infinite).
Eigen::MatrixXd DcGain(const StateSpace& sys);

/// The model with s -> -s (continuous only): G^T(-s) = [-A^T, -C^T; B^T, D^T] (Zou & Devasia
/// eq. (6) needs G^T(-s)). Throws InputError for discrete models.
StateSpace ParaConjugate(const StateSpace& sys);

}  // namespace spm::sim
