#pragma once
// The controllers spm-lqr exports (issue 15 part 6, docs/CONTROLLERS.md): the linear integral +
// observer law as state_space ([r; y] with its feedforward folded in, and [r; y; u_ff] for the
// constrained-LQR trajectories), one feedforward table per constrained-LQR move, the design
// model G_1 as the plant of controllers.h.
#include <string>
#include <vector>

#include "lqr_config.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"

namespace spm::lqr_stage {

/// Queues linear.json, tracking.json, clqr_move_<i>.csv (one per segment of `clqr_segments`,
/// all its samples: the buffer (Y, U_ff), then (y_ref, u_ff_ss)) and controllers.h into `out`;
/// returns the results.json "controllers" array. Limits: +-actuator.u_max_v and the slew limit
/// (the actuator's; the law has no anti-windup: its estimator is driven by the commanded u).
/// `command` and `config_path` name the run in the header. Throws what design:: throws.
pipeline::Json WriteLqrControllers(const design::TrackingController& controller,
                                   const std::vector<design::SetpointSegment>& clqr_segments, const LqrConfig& c,
                                   const std::string& command, const std::string& config_path,
                                   pipeline::OutputDir& out);

}  // namespace spm::lqr_stage
