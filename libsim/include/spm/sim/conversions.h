#pragma once
// Conversions between model forms. State-space methods throughout: no polynomial is expanded
// and rooted where a structured method exists.
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Minimal real state-space realization of a proper ZPK model as a cascade of first- and
/// second-order real sections (each pair of conjugate poles with at most one pair of zeros),
/// which keeps lightly damped high-order models well conditioned. A conjugate pole pair
/// sigma +- j omega is realized as A_i = [sigma omega; -omega sigma] (normal), two real poles
/// as [p1 1; 0 p2], one as [p]; complex zero pairs go to the nearest pole pair, real zeros to
/// the nearest section with room; each section's B and C have equal norms; the gain sits on the
/// output (C, D). Sections in order of increasing |pole|. Minimal unless a zero equals a pole.
/// ts_s is copied (discrete ZPK in z gives a discrete model without delay).
/// Preconditions: #zeros <= #poles, conjugate pairs complete, finite values.
/// Throws InputError (improper model, unpaired complex value, NaN).
StateSpace ZpkToStateSpace(const Zpk& zpk);

/// Realization of a proper SISO transfer function (observer canonical form, then balanced by
/// diagonal power-of-2 scaling of A, Parlett-Reinsch). Exact leading zeros of num are dropped. Throws InputError when improper, den leading coefficient is 0,
/// or coefficients are not finite.
StateSpace TfToStateSpace(const TransferFunction& tf);

/// Poles: eigenvalues of A (Eigen's real Schur/EigenSolver), sorted by (real, imag).
ComplexVector Poles(const StateSpace& sys);

/// Transmission (invariant) zeros of a square system: the finite generalized eigenvalues of the
/// Rosenbrock pencil ([A B; C D] - lambda [I 0; 0 0]), decoupling zeros included.
/// Method: the infinite eigenvalues are deflated exactly via the zero dynamics (Isidori normal
/// form): per-output relative degrees r_i (first nonzero row of D, C B, C A B, ...), decoupling
/// matrix Delta (rows (C A^(r_i-1) B)_i or D_i), then the zeros are the eigenvalues of
/// A - B Delta^-1 Gamma (rows c_i A^r_i) restricted (orthonormal basis) to
/// V = {x: c_i A^k x = 0, k < r_i}: dim V = n - sum r_i zeros. This covers every SISO model and
/// D = 0 with C B invertible, D invertible (eig(A - B D^-1 C)), etc. When Delta is singular the
/// undeflated pencil is solved by QZ (TransmissionZerosQz). Discrete models always use QZ: after
/// ZOH sampling their Markov parameters are tiny but nonzero, which makes the numerical relative
/// degree ill-determined. Sorted by (real, imag).
/// Throws InputError when the system is not square or (continuous) an output row of G(s) is
/// identically 0.
ComplexVector TransmissionZeros(const StateSpace& sys);

/// The same zeros from the undeflated Rosenbrock pencil by QZ (Eigen::GeneralizedEigenSolver):
/// generalized eigenvalues alpha/beta with |beta| ||M|| <= 1e-4 |alpha| ||N|| are taken as
/// infinite (QZ returns an index-k infinite eigenvalue with |beta/alpha| ~ eps^(1/k)), so zeros
/// beyond about 1e4 ||[A B; C D]|| are lost and relative degrees >= 4 may leave spurious large
/// values. Reference path for tests and fallback of TransmissionZeros. Sorted by (real, imag).
/// Throws InputError when the system is not square.
ComplexVector TransmissionZerosQz(const StateSpace& sys);

/// ZPK form of a SISO model: poles, transmission zeros and the gain, the latter taken as the
/// ratio of the first nonzero Markov parameter (C A^(r-1) B, or D) to the monic leading term
/// (gain = that Markov parameter). An identically zero model gives gain 0 and no zeros.
/// The input delay of a discrete model is not represented (ZPK has no delay field).
/// Throws InputError when not SISO or not valid.
Zpk StateSpaceToZpk(const StateSpace& sys);

/// Steady-state gain: D - C A^-1 B (continuous) or D + C (I - A)^-1 B (discrete), p x m.
/// Throws InputError when the model has a pole at s = 0 / z = 1 (A resp. I - A with reciprocal
/// condition <= 1e-13, even when that pole is uncontrollable or unobservable).
Eigen::MatrixXd DcGain(const StateSpace& sys);

/// The model with s -> -s (continuous only): G^T(-s) = [-A^T, -C^T; B^T, D^T] (Zou & Devasia
/// eq. (6) needs G^T(-s)). Throws InputError for discrete models.
StateSpace ParaConjugate(const StateSpace& sys);

}  // namespace spm::sim
