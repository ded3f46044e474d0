// spm-rc's exported controllers (rc_controllers.h).
#include "rc_controllers.h"

#include <algorithm>

#include "spm/pipeline/controller_export.h"

namespace spm::rc_stage {

namespace {

/// The PID of [pid] with the RC of `rc` at N samples per period (nullptr: the PID alone).
pipeline::PidRcController PidRc(const StageInputs& in, const std::string& name, const std::string& what,
                                const design::RcOptions* rc, int samples_per_period) {
  pipeline::PidRcController c;
  c.info = {name, what, {"r_v", "y_v"}, "u_v", {}};
  c.info.limits.anti_windup = "none: the design has no saturation (the truth's limits are the amplifier's)";
  c.kp = in.pid.kp;
  c.ki_per_s = in.pid.ki_per_s;
  c.kd_s = in.pid.kd_s;
  c.ts_s = in.pid.sample_time_s;
  if (rc) {
    const design::QFilter q = design::DesignQFilter(rc->q_cutoff_hz, in.pid.sample_time_s);
    c.has_rc = true;
    c.samples_per_period = samples_per_period;
    c.m1 = rc->m1;
    c.m2 = rc->m2;
    c.k_rc = rc->krc;
    c.q_a = q.a;
    c.q_b = q.b;
  }
  return c;
}

}  // namespace

pipeline::Json WriteRcControllers(const StageInputs& in, const RcModels& m, const SampleCounts& n,
                                  const std::string& config_path, pipeline::OutputDir& out) {
  pipeline::ControllerSet set;
  set.stage = "rc";
  set.run = pipeline::RunComment("spm-rc", config_path);
  set.plant = m.gp;
  set.pid_rc.push_back(PidRc(in, "pid", "PID of eq. (14), T_s explicit", nullptr, 0));
  design::RcOptions plain = in.rc;
  plain.m1 = 0;
  plain.m2 = 0;
  for (size_t s = 0; s < in.tracking.scan_hz.size() && s < n.tracking.size(); ++s) {
    std::string f = HzLabel(in.tracking.scan_hz[s]);
    std::replace(f.begin(), f.end(), '.', 'p');
    const std::string at = " at " + HzLabel(in.tracking.scan_hz[s]) + " Hz (N = " + std::to_string(n.tracking[s]) + ")";
    set.pid_rc.push_back(PidRc(in, "rc_" + f + "hz", "PID + plug-in RC of Fig. 2(a), no leads" + at, &plain, n.tracking[s]));
    set.pid_rc.push_back(PidRc(in, "rc_leads_" + f + "hz", "PID + plug-in RC with the leads m1, m2 of [rc]" + at,
                               &in.rc, n.tracking[s]));
  }
  return pipeline::WriteControllers(set, out);
}

}  // namespace spm::rc_stage
