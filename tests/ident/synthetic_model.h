#pragma once
// The synthetic plant of the ident tests: a 12-state continuous model built from its modes
// (lightly damped pairs near 350 Hz and 1000 Hz as in Braker & Pao Sec. II-A, plus better damped
// pairs and two real poles), discretized by ZOH at 25 kHz with 9 samples of input delay.
#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <vector>

#include "spm/sim/discretize.h"
#include "spm/sim/state_space.h"

namespace spm::test {

struct ContinuousPair { double freq_hz, zeta, dc_gain; };
struct ContinuousReal { double freq_hz, dc_gain; };

inline const std::vector<ContinuousPair>& TruthPairs() {
  static const std::vector<ContinuousPair> p = {
      {350.0, 0.020, 1.00}, {1000.0, 0.015, -0.30}, {2600.0, 0.040, 0.10},
      {6000.0, 0.060, -0.04}, {9500.0, 0.080, 0.02}};
  return p;
}
inline const std::vector<ContinuousReal>& TruthReals() {
  static const std::vector<ContinuousReal> r = {{80.0, 0.5}, {3000.0, 0.2}};
  return r;
}
constexpr double kTs = 4e-5;        // 25 kHz (Braker & Pao Sec. II)
constexpr int kDelaySamples = 9;    // n_d = 9 (Braker & Pao Sec. II-B)

/// Parallel sum of the modes: pair k w^2 / (s^2 + 2 zeta w s + w^2) with states (y, y'/w),
/// real k a / (s + a).
inline spm::sim::StateSpace TruthContinuous() {
  const int n = 2 * static_cast<int>(TruthPairs().size()) + static_cast<int>(TruthReals().size());
  spm::sim::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, 1);
  s.C = Eigen::MatrixXd::Zero(1, n);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  int i = 0;
  for (const auto& p : TruthPairs()) {
    const double w = 2.0 * std::numbers::pi * p.freq_hz;
    s.A(i, i + 1) = w;
    s.A(i + 1, i) = -w;
    s.A(i + 1, i + 1) = -2.0 * p.zeta * w;
    s.B(i + 1, 0) = p.dc_gain * w;
    s.C(0, i) = 1.0;
    i += 2;
  }
  for (const auto& r : TruthReals()) {
    const double a = 2.0 * std::numbers::pi * r.freq_hz;
    s.A(i, i) = -a;
    s.B(i, 0) = a * r.dc_gain;
    s.C(0, i) = 1.0;
    ++i;
  }
  return s;
}

/// ZOH at kTs with input_delay_samples = kDelaySamples.
inline spm::sim::StateSpace TruthDiscrete() {
  auto d = spm::sim::C2dZoh(TruthContinuous(), kTs);
  d.input_delay_samples = kDelaySamples;
  return d;
}

/// Discrete poles of the truth in closed form: z = exp(s ts) for each continuous pole.
inline std::vector<std::complex<double>> TruthPolesZ() {
  std::vector<std::complex<double>> z;
  for (const auto& p : TruthPairs()) {
    const double w = 2.0 * std::numbers::pi * p.freq_hz;
    const std::complex<double> s(-p.zeta * w, w * std::sqrt(1.0 - p.zeta * p.zeta));
    z.push_back(std::exp(s * kTs));
    z.push_back(std::exp(std::conj(s) * kTs));
  }
  for (const auto& r : TruthReals()) z.push_back(std::exp(-2.0 * std::numbers::pi * r.freq_hz * kTs));
  return z;
}

}  // namespace spm::test
