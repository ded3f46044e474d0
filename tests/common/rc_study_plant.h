#pragma once
// The calibrated surrogate of studies/afm_rc/rc.toml ([plant]) for the tests and benchmarks that
// need a realistic RC plant without reading the TOML. When the study is recalibrated, copy the
// new values here (test_rc_surrogate's TheStudyPlantReproducesTheCrossoversAndTable1 checks
// that these values reproduce the published facts).
#include "spm/design/rc_surrogate.h"

namespace spm::test {

inline design::RcPlantOptions AfmRcStudyPlant() {
  design::RcPlantOptions p;
  p.dc_gain = 0.32;
  p.delay_s = 0.000265932;
  p.pole_freq_hz = {596.137, 2456.78, 1875.0};
  p.pole_zeta = {0.253873, 0.0115965, 0.9};
  p.zero_freq_hz = {1777.15};
  p.zero_zeta = {-0.12886};
  return p;
}

}  // namespace spm::test
