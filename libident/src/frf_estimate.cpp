#include "spm/ident/frf_estimate.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <numeric>

#include "spm/sim/errors.h"

namespace spm::ident {

void FrfEstimateOptions::Validate() const {
  Require(std::isfinite(settle_time_s) && settle_time_s >= 0.0, "FrfEstimateOptions::settle_time_s",
          settle_time_s, "settle_time_s >= 0");
  Require(settle_periods >= 0, "FrfEstimateOptions::settle_periods", settle_periods, "settle_periods >= 0");
  Require(max_periods >= 0, "FrfEstimateOptions::max_periods", max_periods, "max_periods >= 0");
  Require(num_blocks >= 1, "FrfEstimateOptions::num_blocks", num_blocks, "num_blocks >= 1");
}

namespace {

// Running sums over a window for two signals (u, y) against cos, sin, 1.
struct Sums {
  double cc = 0, ss = 0, cs = 0, c1 = 0, s1 = 0, n = 0;  // Gram entries
  double uc = 0, us = 0, u1 = 0, yc = 0, ys = 0, y1 = 0;
  void Add(const Sums& o) {
    cc += o.cc; ss += o.ss; cs += o.cs; c1 += o.c1; s1 += o.s1; n += o.n;
    uc += o.uc; us += o.us; u1 += o.u1; yc += o.yc; ys += o.ys; y1 += o.y1;
  }
};

// Accumulates samples [j0, j1) of the window starting at x0 (phase origin at window start).
// cos/sin by complex rotation, re-seeded exactly every kReseed samples (error < kReseed * eps).
void Accumulate(const double* u, const double* y, int j0, int j1, double theta, Sums& s) {
  constexpr int kReseed = 128;
  const std::complex<double> rot = std::polar(1.0, theta);
  std::complex<double> e;
  for (int j = j0; j < j1; ++j) {
    if ((j - j0) % kReseed == 0) e = std::polar(1.0, theta * j);
    const double c = e.real(), sn = e.imag();
    s.cc += c * c; s.ss += sn * sn; s.cs += c * sn; s.c1 += c; s.s1 += sn; s.n += 1.0;
    s.uc += u[j] * c; s.us += u[j] * sn; s.u1 += u[j];
    s.yc += y[j] * c; s.ys += y[j] * sn; s.y1 += y[j];
    e *= rot;
  }
}

// Solves the Gram system for x ~ a cos + b sin (+ c) and returns X = a - j b.
std::complex<double> Solve(const Sums& s, double xc, double xs, double x1, bool fit_offset) {
  if (fit_offset) {
    Eigen::Matrix3d G;
    G << s.cc, s.cs, s.c1, s.cs, s.ss, s.s1, s.c1, s.s1, s.n;
    const Eigen::Vector3d r(xc, xs, x1);
    const Eigen::Vector3d p = G.ldlt().solve(r);
    return {p(0), -p(1)};
  }
  Eigen::Matrix2d G;
  G << s.cc, s.cs, s.cs, s.ss;
  const Eigen::Vector2d p = G.ldlt().solve(Eigen::Vector2d(xc, xs));
  return {p(0), -p(1)};
}

}  // namespace

std::complex<double> FirstFourierCoefficient(const double* x, int n, double theta, bool fit_offset) {
  assert(n >= 3 && theta > 0.0 && theta < std::numbers::pi);
  Sums s;
  Accumulate(x, x, 0, n, theta, s);
  return Solve(s, s.uc, s.us, s.u1, fit_offset);
}

FrfEstimate EstimateFrf(const std::vector<SineRecord>& records, const FrfEstimateOptions& options) {
  options.Validate();
  if (records.empty()) throw InputError("no sine records", "records", "0 records");
  const auto m = static_cast<Eigen::Index>(records.size());
  std::vector<Eigen::Index> order(records.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](auto a, auto b) { return records[a].freq_hz < records[b].freq_hz; });

  FrfEstimate out;
  out.frf.source = "estimated from sine records";
  out.frf.freq_hz.resize(m);
  out.frf.response.resize(m);
  if (options.num_blocks >= 2) out.frf.coherence.resize(m);
  out.rel_std = Eigen::VectorXd::Zero(m);
  out.periods.resize(m);
  out.samples.resize(m);
  const int B = options.num_blocks;

  for (Eigen::Index idx = 0; idx < m; ++idx) {
    const auto r = order[idx];
    const SineRecord& rec = records[r];
    const std::string at = fmt::format("records[{}]", r);
    Require(std::isfinite(rec.ts_s) && rec.ts_s > 0.0, at + ".ts_s", rec.ts_s, "ts_s > 0");
    Require(std::isfinite(rec.freq_hz) && rec.freq_hz > 0.0 && rec.freq_hz * rec.ts_s < 0.5,
            at + ".freq_hz", rec.freq_hz, "0 < freq_hz < 1 / (2 ts_s)");
    if (rec.u.size() != rec.y.size()) {
      throw InputError("u and y lengths differ", at, fmt::format("{} vs {}", rec.u.size(), rec.y.size()));
    }
    for (Eigen::Index k = 0; k < rec.u.size(); ++k) {
      if (!std::isfinite(rec.u(k))) throw InputError("non-finite input sample", fmt::format("{}.u[{}]", at, k), ErrorValue(rec.u(k)));
      if (!std::isfinite(rec.y(k))) throw InputError("non-finite output sample", fmt::format("{}.y[{}]", at, k), ErrorValue(rec.y(k)));
    }
    if (idx > 0 && rec.freq_hz == out.frf.freq_hz(idx - 1)) {
      throw InputError("duplicate excitation frequency", at + ".freq_hz", ErrorValue(rec.freq_hz));
    }
    const double f = rec.freq_hz, ts = rec.ts_s;
    const double samples_per_period = 1.0 / (f * ts);
    const double settle_s = std::max(options.settle_time_s, options.settle_periods / f);
    const auto k0 = static_cast<Eigen::Index>(std::ceil(settle_s / ts - 1e-9));
    const Eigen::Index avail = rec.u.size() - k0;
    long K = avail > 0 ? static_cast<long>(std::floor(avail / samples_per_period + 1e-9)) : 0;
    if (options.max_periods > 0) K = std::min<long>(K, options.max_periods);
    K -= K % B;
    if (K < B || avail < 3) {
      throw InputError(fmt::format("fewer than {} whole periods after settling", B), at,
                       fmt::format("{} samples, {} after settling, {} samples per period", rec.u.size(),
                                   std::max<Eigen::Index>(avail, 0), samples_per_period));
    }
    const long Kb = K / B;
    const double theta = 2.0 * std::numbers::pi * f * ts;
    const double* u = rec.u.data() + k0;
    const double* y = rec.y.data() + k0;
    Sums total;
    std::vector<std::complex<double>> Ub(B), Yb(B);
    int j_prev = 0;
    for (int b = 0; b < B; ++b) {
      const int j_end = static_cast<int>(std::min<double>(
          static_cast<double>(avail), std::llround((b + 1) * Kb * samples_per_period)));
      Sums s;
      Accumulate(u, y, j_prev, j_end, theta, s);
      if (B >= 2) {
        Ub[b] = Solve(s, s.uc, s.us, s.u1, options.fit_offset);
        Yb[b] = Solve(s, s.yc, s.ys, s.y1, options.fit_offset);
      }
      total.Add(s);
      j_prev = j_end;
    }
    const auto U = Solve(total, total.uc, total.us, total.u1, options.fit_offset);
    const auto Y = Solve(total, total.yc, total.ys, total.y1, options.fit_offset);
    if (std::abs(U) == 0.0) throw InputError("input has no component at the excitation frequency", at, "U = 0");
    out.frf.freq_hz(idx) = f;
    out.frf.response(idx) = Y / U;
    out.periods(idx) = static_cast<int>(K);
    out.samples(idx) = j_prev;
    if (B >= 2) {
      std::complex<double> mean = 0, cross = 0;
      double uu = 0, yy = 0;
      std::vector<std::complex<double>> Gb(B);
      for (int b = 0; b < B; ++b) {
        Gb[b] = Yb[b] / Ub[b];
        mean += Gb[b] / static_cast<double>(B);
        cross += std::conj(Ub[b]) * Yb[b];
        uu += std::norm(Ub[b]);
        yy += std::norm(Yb[b]);
      }
      double var = 0;
      for (int b = 0; b < B; ++b) var += std::norm(Gb[b] - mean);
      var /= (B - 1);
      out.rel_std(idx) = std::abs(mean) > 0 ? std::sqrt(var) / std::abs(mean) : 0.0;
      out.frf.coherence(idx) = (uu > 0 && yy > 0) ? std::min(1.0, std::norm(cross) / (uu * yy)) : 0.0;
    }
  }
  Validate(out.frf);
  return out;
}

std::vector<SineRecord> ToSineRecords(const std::vector<spm::sim::SweptSineRecord>& records) {
  std::vector<SineRecord> out;
  out.reserve(records.size());
  for (const auto& r : records) out.push_back({r.freq_hz, r.ts_s, r.u, r.y});
  return out;
}

FrfEstimate EstimateFrf(const std::vector<spm::sim::SweptSineRecord>& records, const FrfEstimateOptions& options) {
  return EstimateFrf(ToSineRecords(records), options);
}

}  // namespace spm::ident
