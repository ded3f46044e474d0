#pragma once
// Modal (partial-fraction) form of a discrete SISO model: the parametrization of the refinement.
#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "spm/sim/state_space.h"

namespace spm::ident {

/// G(z) = z^-n_d ( sum_pairs [R/(z - lambda) + conj(R)/(z - conj(lambda))] + sum_real r/(z - p) + d ),
/// lambda = exp(s ts), s = omega_n (-zeta + j sqrt(1 - zeta^2)) (the continuous pole the
/// discrete pole maps back to).
struct ModalModel {
  struct Pair {
    double omega_n_rad_s = 0.0;          ///< natural frequency of the mapped-back pole, rad/s
    double zeta = 0.0;                   ///< damping ratio, |zeta| < 1
    std::complex<double> residue;        ///< R at lambda (z-domain residue)
  };
  struct Real {
    double pole_z = 0.0;                 ///< real discrete pole p
    double residue = 0.0;                ///< r
  };
  std::vector<Pair> pairs;               ///< sorted by omega_n
  std::vector<Real> reals;               ///< sorted by pole
  double d = 0.0;                        ///< feedthrough
  double ts_s = 0.0;                     ///< sample time, s
  int delay_samples = 0;                 ///< n_d

  int NumStates() const { return static_cast<int>(2 * pairs.size() + reals.size()); }
};

/// z-domain pole of a pair: exp(ts omega_n (-zeta + j sqrt(max(0, 1 - zeta^2)))).
std::complex<double> PairPole(const ModalModel::Pair& pair, double ts_s);

/// Modal form of a discrete SISO model from the eigendecomposition A = V diag(lambda) V^-1,
/// residues (C V)_i (V^-1 B)_i; eigenvalues with |Im| > 1e-9 max(1, |lambda|) are pairs (the one
/// with Im > 0 kept). The model's input_delay_samples is carried over. Preconditions:
/// diagonalizable A (distinct poles). Throws InputError (continuous, not SISO, a complex pole on
/// the negative real axis is impossible so no further check).
ModalModel ToModal(const spm::sim::StateSpace& discrete);

/// Real block-diagonal realization of a modal model: per pair lambda = a + jb the block
/// [[a, -b], [b, a]], B = [1; 0], C = [2 Re R, -2 Im R]; per real pole [p], 1, [r]; D = [d];
/// input_delay_samples = delay_samples.
spm::sim::StateSpace FromModal(const ModalModel& modal);

/// G(e^{j 2 pi f ts}) including the delay factor, at each frequency in Hz.
Eigen::VectorXcd ModalResponse(const ModalModel& modal, const Eigen::VectorXd& freq_hz);

}  // namespace spm::ident
