#include "spm/design/repetitive/pid.h"

#include <cmath>

#include "spm/sim/errors.h"

namespace spm::design {

void PidOptions::Validate() const {
  Require(std::isfinite(kp), "PidOptions::kp", kp, "kp finite");
  Require(std::isfinite(ki_per_s) && ki_per_s >= 0.0, "PidOptions::ki_per_s", ki_per_s, "ki_per_s >= 0");
  Require(std::isfinite(kd_s) && kd_s >= 0.0, "PidOptions::kd_s", kd_s, "kd_s >= 0");
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "PidOptions::sample_time_s", sample_time_s,
          "sample_time_s > 0");
}

sim::StateSpace PidToStateSpace(const PidOptions& o) {
  o.Validate();
  const double ts = o.sample_time_s;
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Zero(2, 2);
  g.A(0, 0) = 1.0;
  g.B.resize(2, 1);
  g.B << ts, 1.0;
  g.C.resize(1, 2);
  g.C << o.ki_per_s, -o.kd_s / ts;
  g.D.resize(1, 1);
  g.D << o.kp + o.ki_per_s * ts + o.kd_s / ts;
  g.ts_s = ts;
  return g;
}

PidController::PidController(const PidOptions& o) {
  o.Validate();
  ts_ = o.sample_time_s;
  ci_ = o.ki_per_s;
  cd_ = o.kd_s / ts_;
  d_ = o.kp + o.ki_per_s * ts_ + o.kd_s / ts_;
}

}  // namespace spm::design
