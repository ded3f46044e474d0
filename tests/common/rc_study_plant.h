#pragma once
// The calibrated surrogate of studies/afm_rc/rc.toml ([plant]) for the tests and benchmarks that
// need a realistic RC plant without reading the TOML. When the study is recalibrated, copy the
// new values here (test_picoplus_tube's TheStudyPlantMeetsTheFactsItIsFittedOn checks them
// against the facts of the calibration set).
#include <memory>
#include <vector>

#include "spm/plants/picoplus_tube.h"
#include "spm/sim/actuators.h"

namespace spm::test {

inline plants::RcPlantOptions AfmRcStudyPlant() {
  plants::RcPlantOptions p;
  p.dc_gain = 0.32;
  p.delay_s = 0.000382018519;
  p.pole_freq_hz = {560.952596, 2200.0, 3000.0};
  p.pole_zeta = {0.24529299, 0.1, 0.4};
  p.zero_freq_hz = {1814.67791};
  p.zero_zeta = {-0.0139951453};
  return p;
}

/// The truth actuator of studies/afm_rc/rc.toml: [truth.hysteresis] (plays at 0, 0.15, 0.3,
/// 0.5 V, weights 0.85, 0.06, 0.05, 0.04) then [truth.creep] (the LogCreepOptions defaults: 1 %
/// per decade, 10 ms..100 s, 3 modes per decade, 13 modes).
inline sim::ActuatorChain AfmRcStudyTruthActuator() {
  sim::PrandtlIshlinskiiOptions pi;
  pi.thresholds_v = {0.0, 0.15, 0.3, 0.5};
  pi.weights = {0.85, 0.06, 0.05, 0.04};
  std::vector<std::unique_ptr<sim::Actuator>> parts;
  parts.push_back(std::make_unique<sim::PrandtlIshlinskiiHysteresis>(pi));
  parts.push_back(std::make_unique<sim::LogCreep>(sim::LogCreepOptions{}));
  return sim::ActuatorChain(std::move(parts));
}

}  // namespace spm::test
