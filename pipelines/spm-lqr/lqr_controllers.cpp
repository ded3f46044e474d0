// spm-lqr's exported controllers (lqr_controllers.h).
#include "lqr_controllers.h"

#include "spm/design/lq/controller_realization.h"
#include "spm/pipeline/controller_export.h"

namespace spm::lqr_stage {

namespace {

/// The actuator's limits; the law itself does nothing about them.
pipeline::ControllerLimits ActuatorLimits(const LqrConfig& c) {
  pipeline::ControllerLimits limits;
  limits.u_min = -c.actuator.u_max_v;
  limits.u_max = c.actuator.u_max_v;
  limits.slew_max_per_sample = c.actuator.slew_max_v_per_sample;
  limits.anti_windup =
      "none: the limits act in the actuator after the law; the observer and its delay register take the "
      "commanded u (Braker & Pao Sec. III-A), the integrator keeps integrating y - r";
  return limits;
}

}  // namespace

pipeline::Json WriteLqrControllers(const design::TrackingController& controller,
                                   const std::vector<design::SetpointSegment>& clqr_segments, const LqrConfig& c,
                                   const std::string& command, const std::string& config_path,
                                   pipeline::OutputDir& out) {
  pipeline::ControllerSet set;
  set.stage = "lqr";
  set.run = pipeline::RunComment(command, config_path);
  set.plant = controller.g1;
  pipeline::ControllerInfo linear{"linear",
                                  "integral + observer feedback (8)-(9), (19)-(20) with the steady-state feedforward "
                                  "u_ss + K xi_ss of a step folded into the r column",
                                  {"r_um", "y_um"}, "u_v", ActuatorLimits(c)};
  set.state_space.push_back({linear, design::LinearTrackingLawToStateSpace(controller), {}});
  pipeline::ControllerInfo tracking{"tracking",
                                    "integral + observer feedback with trajectory feedforward (35): r = y_star(k), "
                                    "u_ff = U_ff(k) from a feedforward table",
                                    {"r_um", "y_um", "u_ff_v"}, "u_v", ActuatorLimits(c)};
  set.state_space.push_back({tracking, design::TrackingLawToStateSpace(controller), {}});
  for (size_t i = 0; i < clqr_segments.size(); ++i) {
    const design::SetpointSegment& s = clqr_segments[i];
    pipeline::FeedforwardController ff;
    ff.info = {"clqr_move_" + std::to_string(i + 1),
               "constrained-LQR move " + std::to_string(i + 1) + " (34)-(36): buffered y*, U_ff, then y_ss, u_ss + K xi_ss",
               {}, "y_star_um, u_ff_v", ActuatorLimits(c)};
    ff.ts_s = controller.g1.ts_s;
    ff.law = "tracking";
    for (int k = 0; k < s.samples; ++k) {
      const bool buffered = k < s.Y.size();
      ff.y_star.push_back(buffered ? s.Y(k) : s.y_ref);
      ff.u_ff.push_back(buffered ? s.U_ff(k) : s.u_ff_ss);
    }
    set.feedforward.push_back(std::move(ff));
  }
  return pipeline::WriteControllers(set, out);
}

}  // namespace spm::lqr_stage
