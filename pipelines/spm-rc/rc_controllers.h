#pragma once
// The controllers spm-rc exports (issue 15 part 6, docs/CONTROLLERS.md): the PID of eq. (14) and,
// per tracking scan rate, the PID + RC (m1 = m2 = 0) and the PID + RC with the leads of [rc], as
// kind pid_rc; the discrete design model G_p(z) as the plant of controllers.h.
#include <string>

#include "rc_results.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"

namespace spm::rc_stage {

/// Queues pid.json, rc_<f>hz.json, rc_leads_<f>hz.json (f = HzLabel of each tracking.scan_hz,
/// '.' written as 'p') and controllers.h into `out`; returns the results.json "controllers" array.
/// No limits (the stage designs and simulates without saturation). Throws what design:: throws.
pipeline::Json WriteRcControllers(const StageInputs& in, const RcModels& m, const SampleCounts& n,
                                  const std::string& config_path, pipeline::OutputDir& out);

}  // namespace spm::rc_stage
