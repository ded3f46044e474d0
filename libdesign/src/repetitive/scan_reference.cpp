#include "spm/design/repetitive/scan_reference.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/errors.h"

namespace spm::design {

namespace {
constexpr double kPi = std::numbers::pi;

void RequireFiniteVector(const Eigen::VectorXd& x, const char* where) {
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x(i))) throw InputError("non-finite sample", fmt::format("{}[{}]", where, i), ErrorValue(x(i)));
  }
}

// Runs the biquad (DF2T) over x in place, the state initialized to the steady state of a
// constant input x[0] (zero state when steady = false).
void RunBiquad(const Biquad& f, std::vector<double>& x, bool steady) {
  double z1 = 0.0, z2 = 0.0;
  if (steady && !x.empty()) {
    const double g = (f.b0 + f.b1 + f.b2) / (1.0 + f.a1 + f.a2);
    z1 = (g - f.b0) * x[0];
    z2 = (f.b2 - f.a2 * g) * x[0];
  }
  for (double& v : x) {
    const double in = v;
    const double out = f.b0 * in + z1;
    z1 = f.b1 * in - f.a1 * out + z2;
    z2 = f.b2 * in - f.a2 * out;
    v = out;
  }
}

double MaxPoleModulus(const Biquad& f) {
  // z^2 + a1 z + a2 = 0
  const double disc = f.a1 * f.a1 - 4.0 * f.a2;
  if (disc < 0.0) return std::sqrt(f.a2);
  const double s = std::sqrt(disc);
  return std::max(std::abs(0.5 * (-f.a1 + s)), std::abs(0.5 * (-f.a1 - s)));
}
}  // namespace

Eigen::VectorXd TriangleReference(double amplitude, double scan_rate_hz, double sample_time_s, int num_samples,
                                  double offset) {
  Require(std::isfinite(amplitude), "TriangleReference(amplitude)", amplitude, "amplitude finite");
  Require(std::isfinite(offset), "TriangleReference(offset)", offset, "offset finite");
  Require(std::isfinite(scan_rate_hz) && scan_rate_hz > 0.0, "scan_rate_hz", scan_rate_hz, "scan_rate_hz > 0");
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "sample_time_s", sample_time_s, "sample_time_s > 0");
  Require(num_samples >= 0, "TriangleReference(num_samples)", num_samples, "num_samples >= 0");
  const double n_per = 1.0 / (scan_rate_hz * sample_time_s);
  const double n_round = std::round(n_per);
  const bool whole = n_round >= 1.0 && std::abs(n_per - n_round) <= 1e-9 * n_round;
  const long nn = static_cast<long>(n_round);
  Eigen::VectorXd r(num_samples);
  for (int k = 0; k < num_samples; ++k) {
    double phi;
    if (whole) {
      phi = static_cast<double>(k % nn) / static_cast<double>(nn);
    } else {
      const double t = k * sample_time_s * scan_rate_hz;
      phi = t - std::floor(t);
    }
    double tri;
    if (phi < 0.25) {
      tri = 4.0 * phi;
    } else if (phi < 0.75) {
      tri = 2.0 - 4.0 * phi;
    } else {
      tri = 4.0 * phi - 4.0;
    }
    r(k) = offset + amplitude * tri;
  }
  return r;
}

Biquad ButterworthLowpass2(double cutoff_hz, double sample_time_s) {
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "ButterworthLowpass2(sample_time_s)", sample_time_s,
          "sample_time_s > 0");
  Require(std::isfinite(cutoff_hz) && cutoff_hz > 0.0 && cutoff_hz < 0.5 / sample_time_s, "prefilter_cutoff_hz",
          cutoff_hz, fmt::format("0 < cutoff_hz < Nyquist = {} Hz", 0.5 / sample_time_s));
  const double K = std::tan(kPi * cutoff_hz * sample_time_s);
  const double K2 = K * K;
  const double den = 1.0 + std::numbers::sqrt2 * K + K2;
  Biquad f;
  f.b0 = K2 / den;
  f.b1 = 2.0 * f.b0;
  f.b2 = f.b0;
  f.a1 = 2.0 * (K2 - 1.0) / den;
  f.a2 = (1.0 - std::numbers::sqrt2 * K + K2) / den;
  return f;
}

Eigen::VectorXcd BiquadResponse(const Biquad& f, double sample_time_s, const Eigen::VectorXd& omega) {
  Eigen::VectorXcd h(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const std::complex<double> zi = std::polar(1.0, -omega(i) * sample_time_s);  // z^-1
    h(i) = (f.b0 + zi * (f.b1 + zi * f.b2)) / (1.0 + zi * (f.a1 + zi * f.a2));
  }
  return h;
}

Eigen::VectorXd FilterForward(const Biquad& f, const Eigen::VectorXd& x) {
  std::vector<double> v(x.data(), x.data() + x.size());
  RunBiquad(f, v, false);
  return Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::VectorXd ZeroPhaseFilter(const Biquad& f, const Eigen::VectorXd& x, bool periodic, int pad) {
  const long n = x.size();
  Require(n >= 1, "ZeroPhaseFilter(x)", n, "at least 1 sample");
  RequireFiniteVector(x, "ZeroPhaseFilter(x)");
  const double rho = MaxPoleModulus(f);
  Require(rho < 1.0, "ZeroPhaseFilter(f)", rho, "stable biquad (pole modulus < 1)");
  if (pad < 0) {
    const long auto_pad = rho > 0.0 ? static_cast<long>(std::ceil(1.5 * std::log(1e-16) / std::log(rho))) : 2;
    pad = static_cast<int>(periodic ? auto_pad : std::min(auto_pad, n - 1));
  }
  Require(periodic || pad < n, "ZeroPhaseFilter(pad)", pad, "pad < number of samples (reflection padding)");
  std::vector<double> v(static_cast<size_t>(n + 2 * pad));
  for (long i = 0; i < n + 2 * pad; ++i) {
    const long j = i - pad;  // index into x
    double val;
    if (j >= 0 && j < n) {
      val = x(j);
    } else if (periodic) {
      val = x(((j % n) + n) % n);
    } else if (j < 0) {
      val = 2.0 * x(0) - x(-j);
    } else {
      val = 2.0 * x(n - 1) - x(2 * (n - 1) - j);
    }
    v[static_cast<size_t>(i)] = val;
  }
  RunBiquad(f, v, true);
  std::reverse(v.begin(), v.end());
  RunBiquad(f, v, true);
  std::reverse(v.begin(), v.end());
  Eigen::VectorXd out(n);
  for (long i = 0; i < n; ++i) out(i) = v[static_cast<size_t>(i + pad)];
  return out;
}

Eigen::VectorXd PrefilteredTriangle(double amplitude, double scan_rate_hz, double sample_time_s, int periods,
                                    double prefilter_cutoff_hz, double offset) {
  Require(periods >= 1, "PrefilteredTriangle periods", periods, "periods >= 1");
  const int n = SamplesPerPeriod(scan_rate_hz, sample_time_s);
  const Eigen::VectorXd tri = TriangleReference(amplitude, scan_rate_hz, sample_time_s, n * periods, offset);
  if (!(prefilter_cutoff_hz > 0.0)) return tri;
  return ZeroPhaseFilter(ButterworthLowpass2(prefilter_cutoff_hz, sample_time_s), tri, /*periodic=*/true);
}

}  // namespace spm::design
