#pragma once
// Plants that several tests and benchmarks share: the STM scanner models of Zou & Devasia and the
// stand-in resonance of the repetitive-control tests.
#include <numbers>

#include "spm/sim/discretize.h"
#include "spm/sim/state_space.h"

namespace spm::test {

/// G_x of Zou & Devasia eq. (26): s in rad/ms, angstrom per volt. The OCR lost the "i" of the
/// first zero pair: 9.274 +- 41.659i.
inline sim::Zpk StmModelX() {
  sim::Zpk z;
  z.gain = 29.28;
  z.zeros = {{9.274, 41.659}, {9.274, -41.659}, {-2.484, 30.434}, {-2.484, -30.434}};
  z.poles = {{-0.188, 31.326}, {-0.188, -31.326}, {-0.857, 24.570}, {-0.857, -24.570}, {-7.263, 0}, {-3.198, 0}};
  return z;
}

/// G_y of Zou & Devasia eq. (27): s in rad/ms, angstrom per volt.
inline sim::Zpk StmModelY() {
  sim::Zpk z;
  z.gain = 15.26;
  z.zeros = {{-0.7135, 26.6719}, {-0.7135, -26.6719}, {44.8250, 63.1009}, {44.8250, -63.1009}};
  z.poles = {{-0.3722, 25.6469}, {-0.3722, -25.6469}, {-0.2239, 31.3441}, {-0.2239, -31.3441}, {-8.566, 0}, {-3.866, 0}};
  return z;
}

/// Stand-in plant of the repetitive-control tests (the study's 12th-order surrogate is not built
/// yet): a lightly damped resonance with unit DC gain, G(s) = w^2 / (s^2 + 2 zeta w s + w^2),
/// w = 2 pi f_hz, ZOH at ts_s (10 kHz, the RC paper's sampling, by default).
inline sim::StateSpace RcStandInPlant(double f_hz = 1000.0, double zeta = 0.1, double ts_s = 1e-4) {
  const double w = 2 * std::numbers::pi * f_hz;
  sim::StateSpace c;
  c.A.resize(2, 2);
  c.A << 0.0, w, -w, -2.0 * zeta * w;
  c.B.resize(2, 1);
  c.B << 0.0, w;
  c.C.resize(1, 2);
  c.C << 1.0, 0.0;
  c.D = Eigen::MatrixXd::Zero(1, 1);
  return sim::C2dZoh(c, ts_s);
}

}  // namespace spm::test
