// CSV reader for FRF data. Hand-parsed (std::from_chars): the dependency list (cmake/
// Dependencies.cmake) has no CSV library, the format is four numeric columns, and parsing by hand
// lets every error name the file, line, column and offending text.
#include "spm/ident/frf_csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <string_view>
#include <vector>

#include "spm/sim/errors.h"

namespace spm::ident {

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                          : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// Parses one number; throws with the location on garbled text, NaN or Inf.
double ParseNumber(std::string_view text, const std::string& where) {
  std::string_view t = text;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);  // from_chars rejects a leading '+'
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size()) {
    if (ec == std::errc::result_out_of_range) {
      throw InputError("number out of range", where, fmt::format("\"{}\"", text));
    }
    throw InputError("not a number", where, fmt::format("\"{}\"", text));
  }
  if (std::isnan(value)) throw InputError("NaN value", where, fmt::format("\"{}\"", text));
  if (std::isinf(value)) throw InputError("infinite value", where, fmt::format("\"{}\"", text));
  return value;
}

}  // namespace

FrfData ReadFrfCsv(const std::string& path, const FrfReadOptions& options) {
  options.Validate();
  std::ifstream in(path);
  if (!in) throw InputError("cannot open FRF file", path, "(unreadable)");
  RequireFrfFileSize(path, options);

  std::vector<double> freq, re, im, coh;
  std::vector<int> line_of_row;
  std::optional<size_t> col_f, col_re, col_im, col_coh;
  size_t num_cols = 0;
  bool have_header = false;
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    std::string_view line(raw);
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;
    const auto fields = SplitFields(line);
    const std::string at = fmt::format("{} line {}", path, line_no);
    if (!have_header) {
      for (size_t c = 0; c < fields.size(); ++c) {
        const std::string name = Lower(fields[c]);
        auto set = [&](std::optional<size_t>& col) {
          if (col) throw InputError("duplicate column", at, fmt::format("\"{}\"", name));
          col = c;
        };
        if (name == "freq_hz") set(col_f);
        else if (name == "re") set(col_re);
        else if (name == "im") set(col_im);
        else if (name == "coherence") set(col_coh);
      }
      const char* missing = !col_f ? "freq_hz" : !col_re ? "re" : !col_im ? "im" : nullptr;
      if (missing) {
        throw InputError(fmt::format("missing column {} in header (need freq_hz,re,im[,coherence])", missing),
                         at, fmt::format("\"{}\"", line));
      }
      num_cols = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != num_cols) {
      throw InputError(fmt::format("expected {} fields", num_cols), at,
                       fmt::format("{} fields: \"{}\"", fields.size(), line));
    }
    if (freq.size() >= static_cast<size_t>(options.max_points)) {
      throw InputError("more FRF points than the limit (raise frf.max_points, or decimate the measurement)", at,
                       fmt::format("limit {} rows", options.max_points));
    }
    const double f = ParseNumber(fields[*col_f], at + " column freq_hz");
    const double r = ParseNumber(fields[*col_re], at + " column re");
    const double i = ParseNumber(fields[*col_im], at + " column im");
    if (f < 0.0) throw InputError("negative frequency", at + " column freq_hz", ErrorValue(f));
    if (!freq.empty() && f == freq.back() && options.duplicates == DuplicatePolicy::kError) {
      throw InputError("duplicate frequency", at + " column freq_hz", ErrorValue(f));
    }
    if (!freq.empty() && f < freq.back()) {
      throw InputError("frequencies not increasing", at + " column freq_hz",
                       fmt::format("{} after {} (line {})", ErrorValue(f), ErrorValue(freq.back()),
                                   line_of_row.back()));
    }
    if (col_coh) {
      const double c = ParseNumber(fields[*col_coh], at + " column coherence");
      if (!(c >= 0.0 && c <= 1.0)) {
        throw InputError("coherence outside [0, 1]", at + " column coherence", ErrorValue(c));
      }
      coh.push_back(c);
    }
    freq.push_back(f);
    re.push_back(r);
    im.push_back(i);
    line_of_row.push_back(line_no);
  }
  if (!have_header) throw InputError("no header row (need freq_hz,re,im[,coherence])", path, "empty file");
  if (freq.empty()) throw InputError("no data rows", path, fmt::format("{} lines", line_no));

  FrfData out;
  out.source = path;
  const auto n = static_cast<Eigen::Index>(freq.size());
  out.freq_hz = Eigen::Map<const Eigen::VectorXd>(freq.data(), n);
  out.response.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) out.response(k) = {re[k], im[k]};
  if (col_coh) out.coherence = Eigen::Map<const Eigen::VectorXd>(coh.data(), n);
  out = CollapseDuplicateFrequencies(out, options.duplicates);
  Validate(out, path);
  return out;
}

}  // namespace spm::ident
