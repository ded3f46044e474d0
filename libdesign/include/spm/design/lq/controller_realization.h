#pragma once
// The observer-based integral tracking law of Braker & Pao (setpoint_tracking.h, eqs. (8)-(9),
// (19)-(20), (35)) as one discrete state-space model from [r; y; u_ff] (or [r; y]) to u: the
// form a real-time implementation runs and the controller export writes (docs/CONTROLLERS.md).
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// The law SimulateSetpoints runs, with state z = [x_hat (n_s); x_hat_d (n_d); xi_i] and inputs
/// w = [r; y; u_ff] (reference and measurement in units of y, feedforward in V):
///   u       = -K [x_hat; x_hat_d] - k_i xi_i + u_ff                        (35)
///   x_hat+  = (A - L_1 C) x_hat + B x_hat_d[0] + L_1 y                     (19)  (n_d > 0)
///           = (A - L_1 C) x_hat + B u + L_1 y                                    (n_d = 0)
///   x_hat_d+ = [x_hat_d[1..n_d-1]; u]  (shift register of the commanded u)  (20)
///   xi_i+   = xi_i + y - r                                                  (8)
/// u is substituted where the next state needs it, so the result is {A_c, B_c, C_c, D_c} with
/// n_s + n_d + 1 states, 3 inputs, 1 output, ts_s of G_1, no input delay; zero initial state
/// reproduces SimulateSetpoints (which starts from rest). Sizes: K has n_s + n_d entries, L_1 n_s.
/// Throws InputError when G_1 is not discrete SISO or the gain sizes do not match it.
sim::StateSpace TrackingLawToStateSpace(const TrackingController& controller);

/// The linear feedback of StepSegment with its feedforward folded in: inputs [r; y], u_ff =
/// n_ff r with n_ff = u_ss + K xi_ss for y_ref = 1 (SteadyStateOf is linear in y_ref), i.e. the
/// columns B_c(:, r) + n_ff B_c(:, u_ff) and D_c(:, r) + n_ff D_c(:, u_ff) of
/// TrackingLawToStateSpace. Throws as TrackingLawToStateSpace and SteadyStateOf (pole at z = 1,
/// zero DC gain).
sim::StateSpace LinearTrackingLawToStateSpace(const TrackingController& controller);

/// The law's feedback from the measurement, K(z) = -U(z) / Y(z) with r = u_ff = 0: the y column
/// of TrackingLawToStateSpace negated, {A_c, B_c(:, y), -C_c, -D_c(:, y)} (n_s + n_d + 1 states,
/// SISO, ts_s of G_1). The observer and its delay register take the commanded u inside the law,
/// so with the loop broken at the plant input (negative unit feedback u = -K y, S = 1 / (1 + L))
/// the open loop is L(z) = K(z) G_1(z) z^-n_d; its closed loop has the placed poles of
/// (Phi_aug - Gamma_aug K_aug), the observer's eig(A - L_1 C) and n_d poles at z = 0 (the
/// register's estimation error, which is zero after n_d samples). Throws as
/// TrackingLawToStateSpace.
sim::StateSpace MeasurementFeedbackOf(const TrackingController& controller);

/// The open loop L = K(z) G_1(z) z^-n_d broken at the plant input (MeasurementFeedbackOf in
/// series after G_1 with its input delay appended as states: n_s + n_d states of the plant, then
/// the law's), SISO, no input delay. Throws as TrackingLawToStateSpace.
sim::StateSpace LoopAtPlantInput(const TrackingController& controller);

}  // namespace spm::design
