#pragma once
// The calibrated surrogate of studies/afm_rc/rc.toml ([plant]) for the tests and benchmarks that
// need a realistic RC plant without reading the TOML. When the study is recalibrated, copy the
// new values here (test_picoplus_tube's TheStudyPlantMeetsTheFactsItIsFittedOn checks them
// against the facts of the calibration set).
#include "spm/plants/picoplus_tube.h"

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

}  // namespace spm::test
