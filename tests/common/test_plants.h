#pragma once
// Plants that several tests and benchmarks share: the STM scanner models of Zou & Devasia and the
// stand-in resonance of the repetitive-control tests.
#include <complex>
#include <numbers>
#include <utility>
#include <vector>

#include "spm/sim/conversions.h"

#include "spm/sim/discretize.h"
#include "spm/sim/state_space.h"

namespace spm::test {

/// A state-space model from its matrices (tests spell models out this way).
inline sim::StateSpace MakeStateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D,
                                      double ts = 0.0, int delay = 0) {
  sim::StateSpace s;
  s.A = std::move(A);
  s.B = std::move(B);
  s.C = std::move(C);
  s.D = std::move(D);
  s.ts_s = ts;
  s.input_delay_samples = delay;
  return s;
}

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

/// A lightly damped mode: natural frequency (Hz) and damping ratio.
struct ModeSpec {
  double freq_hz;
  double zeta;
};

/// Continuous ZPK (s in rad/s) with real poles at -2 pi f (real_poles_hz), complex pole pairs
/// of the given modes, likewise for the zeros, and the gain that makes G(0) = 1.
inline sim::Zpk UnitDcGainZpk(const std::vector<double>& real_poles_hz, const std::vector<ModeSpec>& pole_pairs,
                              const std::vector<double>& real_zeros_hz, const std::vector<ModeSpec>& zero_pairs) {
  const double w = 2 * std::numbers::pi;
  auto add = [&](const std::vector<double>& reals, const std::vector<ModeSpec>& pairs, sim::ComplexVector& v) {
    for (double f : reals) v.emplace_back(-w * f, 0.0);
    for (const auto& m : pairs) {
      const std::complex<double> p(-m.zeta * w * m.freq_hz, w * m.freq_hz * std::sqrt(1 - m.zeta * m.zeta));
      v.push_back(p);
      v.push_back(std::conj(p));
    }
  };
  sim::Zpk zpk;
  add(real_poles_hz, pole_pairs, zpk.poles);
  add(real_zeros_hz, zero_pairs, zpk.zeros);
  std::complex<double> k = 1.0;
  for (const auto& p : zpk.poles) k *= -p;
  for (const auto& z : zpk.zeros) k /= -z;
  zpk.gain = k.real();
  return zpk;
}

/// The 12-state piezo-like G_1 of the LQR tests (modes at 350, 1000, 2200, 4000, 6500 Hz, real
/// poles at 5 Hz and 3 kHz, a real zero at 5.5 Hz, zero pairs at 800 and 1800 Hz), unit DC gain,
/// ZOH at ts_s (25 kHz) with `delay` samples of input delay (Braker & Pao: 9).
inline sim::StateSpace PiezoLikeG1(double ts_s = 4e-5, int delay = 9) {
  const sim::Zpk zpk = UnitDcGainZpk({5.0, 3000.0}, {{350.0, 0.01}, {1000.0, 0.008}, {2200.0, 0.01}, {4000.0, 0.02}, {6500.0, 0.015}},
                                     {5.5}, {{800.0, 0.02}, {1800.0, 0.03}});
  sim::StateSpace g = sim::C2dZoh(sim::ZpkToStateSpace(zpk), ts_s);
  g.input_delay_samples = delay;
  return g;
}

}  // namespace spm::test
