#include "spm/ident/frf.h"

#include <cmath>
#include <fmt/format.h>
#include <complex>
#include <filesystem>
#include <vector>

#include "spm/sim/errors.h"

namespace spm::ident {

void Validate(const FrfData& data, const std::string& where_in) {
  const std::string where = where_in.empty() ? (data.source.empty() ? "frf" : data.source) : where_in;
  const auto n = data.freq_hz.size();
  if (n == 0) throw InputError("FRF has no points", where, "0 points");
  if (data.response.size() != n) {
    throw InputError("FRF response count differs from frequency count", where,
                     fmt::format("{} responses, {} frequencies", data.response.size(), n));
  }
  if (data.coherence.size() != 0 && data.coherence.size() != n) {
    throw InputError("FRF coherence count differs from frequency count", where,
                     fmt::format("{} coherences, {} frequencies", data.coherence.size(), n));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string at = fmt::format("{} index {}", where, i);
    const double f = data.freq_hz(i);
    if (std::isnan(f)) throw InputError("NaN frequency", at, ErrorValue(f));
    if (std::isinf(f)) throw InputError("infinite frequency", at, ErrorValue(f));
    if (f < 0.0) throw InputError("negative frequency", at, ErrorValue(f));
    if (i > 0 && f == data.freq_hz(i - 1)) throw InputError("duplicate frequency", at, ErrorValue(f));
    if (i > 0 && f < data.freq_hz(i - 1)) {
      throw InputError("frequencies not increasing", at,
                       fmt::format("{} after {}", ErrorValue(f), ErrorValue(data.freq_hz(i - 1))));
    }
    const auto g = data.response(i);
    if (std::isnan(g.real()) || std::isnan(g.imag())) throw InputError("NaN response", at, ErrorValue(g));
    if (std::isinf(g.real()) || std::isinf(g.imag())) throw InputError("infinite response", at, ErrorValue(g));
    if (data.coherence.size() != 0) {
      const double c = data.coherence(i);
      if (std::isnan(c)) throw InputError("NaN coherence", at, ErrorValue(c));
      if (!(c >= 0.0 && c <= 1.0)) throw InputError("coherence outside [0, 1]", at, ErrorValue(c));
    }
  }
}

void FrfReadOptions::Validate() const {
  Require(max_points >= 1, "FrfReadOptions::max_points", max_points, "max_points >= 1");
  Require(max_file_mib > 0.0 && std::isfinite(max_file_mib), "FrfReadOptions::max_file_mib", max_file_mib,
          "max_file_mib > 0");
}

void RequireFrfFileSize(const std::string& path, const FrfReadOptions& options) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) return;  // unreadable: the reader names it
  const double mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
  if (mib > options.max_file_mib) {
    throw InputError("FRF file larger than the limit (raise frf.max_file_mib, or decimate the measurement)", path,
                     fmt::format("{:.1f} MiB > {} MiB", mib, options.max_file_mib));
  }
}

FrfData CollapseDuplicateFrequencies(const FrfData& data, DuplicatePolicy policy) {
  if (policy == DuplicatePolicy::kError) return data;
  const bool average = policy == DuplicatePolicy::kAverage;
  const bool with_coh = data.coherence.size() == data.freq_hz.size() && data.coherence.size() != 0;
  std::vector<double> f, c;
  std::vector<std::complex<double>> g;
  std::vector<int> count;
  for (Eigen::Index i = 0; i < data.freq_hz.size(); ++i) {
    if (!f.empty() && data.freq_hz(i) == f.back()) {
      if (average) {
        g.back() += data.response(i);
        if (with_coh) c.back() += data.coherence(i);
        ++count.back();
      }
      continue;
    }
    f.push_back(data.freq_hz(i));
    g.push_back(data.response(i));
    if (with_coh) c.push_back(data.coherence(i));
    count.push_back(1);
  }
  FrfData out;
  out.source = data.source;
  const auto m = static_cast<Eigen::Index>(f.size());
  out.freq_hz.resize(m);
  out.response.resize(m);
  if (with_coh) out.coherence.resize(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    out.freq_hz(k) = f[k];
    out.response(k) = g[k] / static_cast<double>(count[k]);
    if (with_coh) out.coherence(k) = c[k] / count[k];
  }
  return out;
}

FrfData Band(const FrfData& data, double lo_hz, double hi_hz) {
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < data.freq_hz.size(); ++i) {
    if (data.freq_hz(i) >= lo_hz && data.freq_hz(i) <= hi_hz) keep.push_back(i);
  }
  FrfData out;
  out.source = data.source;
  const auto m = static_cast<Eigen::Index>(keep.size());
  out.freq_hz.resize(m);
  out.response.resize(m);
  if (data.coherence.size() != 0) out.coherence.resize(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    out.freq_hz(k) = data.freq_hz(keep[k]);
    out.response(k) = data.response(keep[k]);
    if (data.coherence.size() != 0) out.coherence(k) = data.coherence(keep[k]);
  }
  return out;
}

}  // namespace spm::ident
