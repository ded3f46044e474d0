#pragma once
// Interconnections of state-space models with sample-time checks.
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Throws InputError("sample times differ", where) unless g1 and g2 have the same ts_s to 1e-12
/// relative (both 0: both continuous). The rule every interconnection of two models checks.
void RequireSameSampleTime(const StateSpace& g1, const StateSpace& g2, const char* where);

/// y = G2 (G1 u): state [x1; x2]. Sample times must match; input delays of discrete models are
/// first appended as states (AppendDelayStates). Sample times must agree to 1e-12 relative.
/// Throws InputError on size/sample-time mismatch or invalid models.
StateSpace Series(const StateSpace& g1, const StateSpace& g2);

/// y = G1 u + G2 u. Same checks as Series.
StateSpace Parallel(const StateSpace& g1, const StateSpace& g2);

/// Closed loop of G with H in the feedback path: y = G e, e = u - sign * H y with sign = +1 for
/// negative feedback (default) and -1 for positive. Throws InputError when I + sign D_G D_H is
/// singular (reciprocal condition <= 1e-12: algebraic loop), sign is not +-1, or sizes/sample
/// times mismatch. State [x_G; x_H] (delays appended first, as in Series).
StateSpace Feedback(const StateSpace& g, const StateSpace& h, double sign = +1.0);

/// Static gain as a state-space model with no states (p x m = K's size). Sample times must
/// match when it is connected (pass the partner's ts_s). Throws InputError on NaN or bad ts_s.
StateSpace StaticGain(const Eigen::MatrixXd& K, double ts_s = 0.0);

}  // namespace spm::sim
