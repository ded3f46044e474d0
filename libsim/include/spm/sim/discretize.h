#pragma once
// Discretization with zero-order hold and the explicit delay-state form of Braker & Pao.
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Zero-order-hold discretization: [Ad Bd; 0 I] = expm([A B; 0 0] * ts_s) (Eigen unsupported
/// MatrixFunctions). C and D are kept; the result has input_delay_samples = 0. ts_s is in the
/// continuous model's time unit (seconds for every model except the rad/ms STM models, whose
/// studies convert first).
/// Preconditions: continuous model, ts_s > 0 and finite. Throws InputError.
StateSpace C2dZoh(const StateSpace& continuous, double ts_s);

/// Appends the n_d = input_delay_samples delay states of a discrete model as states (Braker &
/// Pao eqs. (2)-(6)): state [xi; x_d] with the delay chain after the plant states, so that the
/// result is G_2 = G_1 z^-n_d with input_delay_samples = 0. A model with delay 0 is returned as is.
/// MIMO: one chain per input (n_d m states, ordered [u(k-n_d); ...; u(k-1)] in blocks of m),
/// Phi = [A Psi; 0 S], Psi = [B 0], Gamma = [0; I_m], H = [C D 0], D_2 = 0: the feedthrough D
/// acts on the delayed input as well (y[k] = C x[k] + D u[k - n_d], the convention of
/// FrequencyResponse's e^{-j w ts n_d} factor).
/// Throws InputError for continuous models.
StateSpace AppendDelayStates(const StateSpace& discrete);

}  // namespace spm::sim
