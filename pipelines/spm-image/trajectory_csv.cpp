#include "trajectory_csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string_view>
#include <sstream>

#include "spm/pipeline/text.h"
#include "spm/pipeline/run_manifest.h"
#include "spm/sim/errors.h"

namespace spm::image_stage {

namespace {

using pipeline::Trim;
using pipeline::TrimView;

// A uniform step: every t_{k+1} - t_k within this fraction of the mean step.
constexpr double kUniformStepTol = 1e-6;

// The lines of a text one at a time as std::getline gives them (split at '\n', no empty line
// after a final '\n'), as views into it: no copy of the file (a trajectories.csv is tens of MB).
class LineCursor {
 public:
  explicit LineCursor(const std::string& text) : text_(text) {}
  bool Next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const size_t end = std::min(text_.find('\n', pos_), text_.size());
    line = std::string_view(text_).substr(pos_, end - pos_);
    pos_ = end + 1;
    return true;
  }

 private:
  const std::string& text_;
  size_t pos_ = 0;
};

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) cells.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// "<axis>_<m><suffix>" -> m (empty when the name does not have that form).
std::string MethodOf(const std::string& name, char axis, const std::string& suffix = "_angstrom") {
  const std::string prefix = std::string(1, axis) + "_";
  if (name.size() <= prefix.size() + suffix.size()) return "";
  if (name.compare(0, prefix.size(), prefix) != 0) return "";
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return "";
  return name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
}

}  // namespace

std::string NumericCsv::WhereHeader() const { return fmt::format("{} line {}", path, header_line); }

int NumericCsv::Find(const std::string& name) const {
  for (size_t c = 0; c < header.size(); ++c) {
    if (header[c] == name) return static_cast<int>(c);
  }
  return -1;
}

Eigen::VectorXd NumericCsv::Column(const std::string& name) const {
  const auto& d = columns.at(static_cast<size_t>(Find(name)));
  return Eigen::Map<const Eigen::VectorXd>(d.data(), static_cast<Eigen::Index>(d.size()));
}

NumericCsv ReadNumericCsv(const std::string& path, const std::string& time_column,
                          const std::function<void(const NumericCsv&)>& check_header) {
  std::ifstream probe(path);
  if (!probe) throw InputError("cannot read trajectory file", path, "missing or unreadable");
  // Checked against the manifest of the run that wrote it, when a results.json is beside it.
  const std::string text = pipeline::ReadRunFile(path);
  LineCursor in(text);
  NumericCsv csv;
  csv.path = path;
  std::string_view line;
  int line_no = 0;
  // Header: the first non-empty line.
  while (in.Next(line)) {
    ++line_no;
    if (!TrimView(line).empty()) { csv.header = SplitCsvLine(std::string(line)); break; }
  }
  if (csv.header.empty()) throw InputError("empty trajectory file", path, "no header row");
  csv.header_line = line_no;
  const std::string where_header = csv.WhereHeader();
  std::map<std::string, int> column;
  for (int c = 0; c < static_cast<int>(csv.header.size()); ++c) {
    if (csv.header[c].empty()) throw InputError("empty column name", where_header, fmt::format("column {}", c + 1));
    if (!column.emplace(csv.header[c], c).second) throw InputError("duplicate column", where_header, csv.header[c]);
  }
  check_header(csv);
  const int time_index = csv.Find(time_column);

  csv.columns.assign(csv.header.size(), {});
  double t_prev = 0.0;
  std::string cell;  // the trimmed cell, NUL-terminated for strtod (reused: no allocation per cell)
  while (in.Next(line)) {
    ++line_no;
    if (TrimView(line).empty()) continue;
    auto where = [&] { return fmt::format("{} line {}", path, line_no); };
    const size_t cells = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;  // as SplitCsvLine
    if (cells != csv.header.size()) {
      throw InputError(fmt::format("row has {} values, header has {}", cells, csv.header.size()), where(),
                       std::string(TrimView(line).substr(0, 80)));
    }
    size_t start = 0;
    for (size_t c = 0; c < cells; ++c) {
      const size_t comma = std::min(line.find(',', start), line.size());
      cell.assign(TrimView(line.substr(start, comma - start)));
      start = comma + 1;
      const char* s = cell.c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(s, &end);
      if (cell.empty() || end == s || *end != '\0' || !std::isfinite(v)) {
        throw InputError("not a finite number", where() + ", column " + csv.header[c], cell);
      }
      csv.columns[c].push_back(v);
    }
    if (time_index >= 0) {
      const double t = csv.columns[time_index].back();
      if (!csv.row_lines.empty() && !(t > t_prev)) {
        throw InputError("Violated constraint: " + time_column + " strictly increasing",
                         where() + ", column " + time_column, ErrorValue(t));
      }
      t_prev = t;
    }
    csv.row_lines.push_back(line_no);
  }
  const int rows = static_cast<int>(csv.row_lines.size());
  if (rows < 2) throw InputError("Violated constraint: at least 2 rows", path, ErrorValue(rows));
  return csv;
}

TrajectoryFile ReadTrajectoryCsv(const std::string& path) {
  // Methods in the order of their x (or y) column; each needs both.
  std::vector<std::string> methods;
  std::vector<std::string> ignored;
  const NumericCsv csv = ReadNumericCsv(path, "t_ms", [&](const NumericCsv& c) {
    const std::string where_header = c.WhereHeader();
    for (const char* required : {"t_ms", "x_des_angstrom", "y_des_angstrom"}) {
      if (c.Find(required) < 0) throw InputError("missing column", where_header, required);
    }
    for (const auto& name : c.header) {
      if (name == "t_ms" || name == "x_des_angstrom" || name == "y_des_angstrom") continue;
      const std::string mx = MethodOf(name, 'x'), my = MethodOf(name, 'y');
      if (!mx.empty()) {
        if (c.Find("y_" + mx + "_angstrom") < 0) throw InputError("missing column", where_header, "y_" + mx + "_angstrom");
        methods.push_back(mx);
      } else if (!my.empty()) {
        if (c.Find("x_" + my + "_angstrom") < 0) throw InputError("missing column", where_header, "x_" + my + "_angstrom");
      } else {
        ignored.push_back(name);
      }
    }
    if (methods.empty()) {
      throw InputError("missing column", where_header, "x_<method>_angstrom,y_<method>_angstrom (no method)");
    }
  });
  TrajectoryFile f;
  f.t_ms = csv.Column("t_ms");
  f.x_des_angstrom = csv.Column("x_des_angstrom");
  f.y_des_angstrom = csv.Column("y_des_angstrom");
  for (const auto& m : methods) {
    f.methods.push_back({m, csv.Column("x_" + m + "_angstrom"), csv.Column("y_" + m + "_angstrom")});
  }
  f.ignored_columns = ignored;
  return f;
}

AfmTrajectoryFile ReadAfmTrajectoryCsv(const std::string& path, const std::vector<std::string>& required) {
  AfmTrajectoryFile f;
  const NumericCsv csv = ReadNumericCsv(path, "t_s", [&](const NumericCsv& c) {
    const std::string where_header = c.WhereHeader();
    const std::string expected = "columns t_s x_ref_um x_<controller>_um...";
    if (c.header.size() < 3 || c.header[0] != "t_s" || c.header[1] != "x_ref_um") {
      throw InputError("unexpected header (expected " + expected + ")", where_header,
                       c.header[0] + (c.header.size() > 1 ? "," + c.header[1] : ""));
    }
    for (size_t k = 2; k < c.header.size(); ++k) {
      const std::string name = MethodOf(c.header[k], 'x', "_um");
      if (name.empty()) {
        throw InputError("unexpected header (expected " + expected + ")", where_header + ", column " +
                         std::to_string(k + 1), c.header[k]);
      }
      f.controllers.push_back(name);
    }
    for (const auto& name : required) {
      if (c.Find("x_" + name + "_um") < 0) throw InputError("missing column", where_header, "x_" + name + "_um");
    }
  });
  f.t_s = csv.Column("t_s");
  f.x_ref_um = csv.Column("x_ref_um");
  for (const auto& name : f.controllers) f.x_um.push_back(csv.Column("x_" + name + "_um"));
  const Eigen::Index n = f.t_s.size();
  f.sample_time_s = (f.t_s(n - 1) - f.t_s(0)) / static_cast<double>(n - 1);
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    const double step = f.t_s(k + 1) - f.t_s(k);
    if (std::abs(step - f.sample_time_s) > kUniformStepTol * f.sample_time_s) {
      throw InputError(fmt::format("Violated constraint: uniform time step (mean {} s)", ErrorValue(f.sample_time_s)),
                       fmt::format("{} line {}, column t_s", path, csv.row_lines[k + 1]), ErrorValue(f.t_s(k + 1)));
    }
  }
  return f;
}

}  // namespace spm::image_stage
