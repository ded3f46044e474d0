#pragma once
// Discretization with zero-order hold and the explicit delay-state form of Braker & Pao.
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Zero-order-hold discretization: [Ad Bd; 0 I] = expm([A B; 0 0] * ts_s) (Eigen unsupported
/// MatrixFunctions). C and D are kept. The continuous model's time unit must be seconds.
/// Preconditions: continuous model, ts_s > 0 and finite. Throws InputError.
StateSpace C2dZoh(const StateSpace& continuous, double ts_s);

/// Appends the n_d = input_delay_samples delay states of a discrete model as states (Braker &
/// Pao eqs. (2)-(6)): state [xi; x_d] with the delay chain after the plant states, so that the
/// result is G_2 = G_1 z^-n_d with input_delay_samples = 0. A model with delay 0 is returned as is.
/// Throws InputError for continuous models.
StateSpace AppendDelayStates(const StateSpace& discrete);

}  // namespace spm::sim
