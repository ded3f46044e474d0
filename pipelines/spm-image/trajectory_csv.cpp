#include "trajectory_csv.h"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "spm/sim/errors.h"
#include "spm/pipeline/text.h"

namespace spm::image_stage {

namespace {

using pipeline::Trim;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) cells.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// "x_<m>_angstrom" -> m (empty when the name does not have that form).
std::string MethodOf(const std::string& name, char axis) {
  const std::string prefix = std::string(1, axis) + "_", suffix = "_angstrom";
  if (name.size() <= prefix.size() + suffix.size()) return "";
  if (name.compare(0, prefix.size(), prefix) != 0) return "";
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return "";
  return name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
}

}  // namespace

TrajectoryFile ReadTrajectoryCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read trajectory file", path, "missing or unreadable");
  std::string line;
  int line_no = 0;
  // Header: the first non-empty line.
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (!Trim(line).empty()) { header = SplitCsvLine(line); break; }
  }
  if (header.empty()) throw InputError("empty trajectory file", path, "no header row");
  const int header_line = line_no;
  const std::string where_header = fmt::format("{} line {}", path, header_line);

  std::map<std::string, int> column;
  for (int c = 0; c < static_cast<int>(header.size()); ++c) {
    if (header[c].empty()) throw InputError("empty column name", where_header, fmt::format("column {}", c + 1));
    if (!column.emplace(header[c], c).second) throw InputError("duplicate column", where_header, header[c]);
  }
  for (const char* required : {"t_ms", "x_des_angstrom", "y_des_angstrom"}) {
    if (!column.count(required)) throw InputError("missing column", where_header, required);
  }
  // Methods in the order of their x (or y) column; each needs both.
  std::vector<std::string> methods;
  std::vector<std::string> ignored;
  for (const auto& name : header) {
    if (name == "t_ms" || name == "x_des_angstrom" || name == "y_des_angstrom") continue;
    const std::string mx = MethodOf(name, 'x'), my = MethodOf(name, 'y');
    if (!mx.empty()) {
      if (!column.count("y_" + mx + "_angstrom")) throw InputError("missing column", where_header, "y_" + mx + "_angstrom");
      methods.push_back(mx);
    } else if (!my.empty()) {
      if (!column.count("x_" + my + "_angstrom")) throw InputError("missing column", where_header, "x_" + my + "_angstrom");
    } else {
      ignored.push_back(name);
    }
  }
  if (methods.empty()) {
    throw InputError("missing column", where_header, "x_<method>_angstrom,y_<method>_angstrom (no method)");
  }

  std::vector<std::vector<double>> data(header.size());
  double t_prev = 0.0;
  int rows = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    const auto cells = SplitCsvLine(line);
    const std::string where = fmt::format("{} line {}", path, line_no);
    if (cells.size() != header.size()) {
      throw InputError(fmt::format("row has {} values, header has {}", cells.size(), header.size()), where,
                       Trim(line).substr(0, 80));
    }
    for (size_t c = 0; c < cells.size(); ++c) {
      const char* s = cells[c].c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(s, &end);
      if (cells[c].empty() || end == s || *end != '\0' || !std::isfinite(v)) {
        throw InputError("not a finite number", where + ", column " + header[c], cells[c]);
      }
      data[c].push_back(v);
    }
    const double t = data[column["t_ms"]].back();
    if (rows > 0 && !(t > t_prev)) {
      throw InputError("Violated constraint: t_ms strictly increasing", where + ", column t_ms", ErrorValue(t));
    }
    t_prev = t;
    ++rows;
  }
  if (rows < 2) throw InputError("Violated constraint: at least 2 rows", path, ErrorValue(rows));

  auto vec = [&](const std::string& name) {
    const auto& d = data[column.at(name)];
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(d.data(), static_cast<Eigen::Index>(d.size())));
  };
  TrajectoryFile f;
  f.t_ms = vec("t_ms");
  f.x_des_angstrom = vec("x_des_angstrom");
  f.y_des_angstrom = vec("y_des_angstrom");
  for (const auto& m : methods) {
    f.methods.push_back({m, vec("x_" + m + "_angstrom"), vec("y_" + m + "_angstrom")});
  }
  f.ignored_columns = ignored;
  return f;
}

}  // namespace spm::image_stage
