#pragma once
// Integral augmentation of Braker & Pao eqs. (8)-(12) on the delay-augmented G_2 (eq. (7)):
// state [xi_i; xi], xi_i(k+1) = xi_i(k) + H xi(k) - y_ref(k).
#include <Eigen/Dense>

#include "spm/sim/state_space.h"

namespace spm::design {

/// G_3 = {Phi_aug, Gamma_aug, H_aug, 0} of eqs. (11)-(12), (22):
///   Phi_aug = [1 H; 0 Phi],  Gamma_aug = [0; Gamma],  H_aug = [0 H],
/// for a SISO discrete G_2 = {Phi, Gamma, H, 0} without input delay (append it first:
/// sim::AppendDelayStates). Size n + 1 states (the integrator first); ts_s copied, D = 0.
/// The reference enters as -[1; 0] y_ref (IntegralReferenceColumn).
/// Throws InputError (continuous model, delay > 0, not SISO, D != 0, invalid model).
sim::StateSpace IntegralAugment(const sim::StateSpace& g2);

/// The column [1; 0] (n_aug entries) multiplying -y_ref in eq. (8).
Eigen::VectorXd IntegralReferenceColumn(int num_augmented_states);

/// K_aug = [k_i K] of eq. (12) split into its integral and state parts.
struct SplitGain {
  double k_i = 0.0;        ///< integral gain k_i
  Eigen::RowVectorXd K;    ///< state gain K (n entries)
};

/// Splits a 1 x (n + 1) K_aug. Throws InputError when K_aug is not a row with >= 2 entries.
SplitGain SplitAugmentedGain(const Eigen::MatrixXd& K_aug);

/// One step of the augmented closed-loop law (9) with the integrator update (8):
/// u = -k_i xi_i - K (xi_hat - xi_ref) + u_ref; the caller then advances
/// xi_i <- xi_i + y - y_ref. Pure helper for simulations and tests.
double AugmentedControl(const SplitGain& gain, double xi_i, const Eigen::VectorXd& xi_hat,
                        const Eigen::VectorXd& xi_ref, double u_ref);

}  // namespace spm::design
