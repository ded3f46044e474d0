// --check: the tables of a committed report read back from its Markdown and compared with the
// regenerated ones, number by number.
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "report.h"
#include "spm/pipeline/text.h"

namespace spm::report {

namespace {

using pipeline::Trim;

// Cells of a pipe-table line "| a | b \| c |" (escaped pipes kept as "|").
std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cur;
  const std::string s = Trim(line);
  for (size_t i = 1; i < s.size(); ++i) {  // skip the leading '|'
    if (s[i] == '\\' && i + 1 < s.size() && s[i + 1] == '|') {
      cur += '|';
      ++i;
    } else if (s[i] == '|') {
      cells.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += s[i];
    }
  }
  if (!Trim(cur).empty()) cells.push_back(Trim(cur));
  return cells;
}

std::optional<double> ParseNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (text == "nan") return std::nan("");
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;
  return x;
}

bool Close(double a, double b, double scale) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  const double m = std::max({std::abs(a), std::abs(b), std::abs(scale)});
  return std::abs(a - b) <= kCheckRelTol * m;
}

std::string Full(double x) { return fmt::format("{:.17g}", x); }

}  // namespace

std::map<std::string, ParsedTable> ParseReportTables(const std::string& markdown) {
  std::map<std::string, ParsedTable> tables;
  std::istringstream is(markdown);
  std::vector<std::string> lines;
  for (std::string line; std::getline(is, line);) lines.push_back(line);
  std::string title;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (line.rfind("### ", 0) == 0) {
      title = Trim(line.substr(4));
      continue;
    }
    if (title.empty()) continue;
    if (line.rfind("|", 0) == 0 && !tables.count(title)) {
      ParsedTable t;
      t.headers = SplitCells(line);
      size_t k = i + 2;  // header, separator
      for (; k < lines.size() && lines[k].rfind("|", 0) == 0; ++k) {
        auto cells = SplitCells(lines[k]);
        if (cells.empty()) continue;
        t.row_labels.push_back(cells[0]);
        t.cells.emplace_back(cells.begin() + 1, cells.end());
      }
      tables[title] = std::move(t);
      i = k - 1;
      continue;
    }
    if (line.rfind("<!-- spm-report-values", 0) == 0 && i + 1 < lines.size()) {
      Json head;
      try {
        head = Json::parse(lines[i + 1]);
      } catch (const Json::exception&) {
        continue;
      }
      const std::string t_title = head.value("table", std::string());
      auto& t = tables[t_title];
      if (head.contains("unavailable")) t.unavailable = true;
      for (size_t k = i + 2; k < lines.size() && lines[k].rfind("-->", 0) != 0; ++k) {
        try {
          const Json row = Json::parse(lines[k]);
          std::vector<std::optional<double>> values;
          for (size_t c = 1; c < row.size(); ++c) {
            if (row[c].is_number()) values.emplace_back(row[c].get<double>());
            else values.emplace_back(std::nullopt);
          }
          t.full.push_back(values);
        } catch (const Json::exception&) {
          t.full.emplace_back();
        }
      }
    }
  }
  return tables;
}

std::string Difference::Text(const std::string& report) const {
  return fmt::format("{}, table \"{}\", row \"{}\", column \"{}\": committed {}, regenerated {}", report, table, row,
                     column, committed, regenerated);
}

std::vector<Difference> CompareTables(const std::vector<RenderedTable>& regenerated,
                                      const std::map<std::string, ParsedTable>& committed) {
  std::vector<Difference> diffs;
  for (const auto& t : regenerated) {
    auto it = committed.find(t.title);
    if (it == committed.end()) {
      diffs.push_back({t.title, "-", "-", "no such table", t.unavailable.empty() ? "a table" : "not available"});
      continue;
    }
    const ParsedTable& c = it->second;
    if (!t.unavailable.empty() || c.unavailable) {
      if (t.unavailable.empty() != !c.unavailable) {
        diffs.push_back({t.title, "-", "-", c.unavailable ? "not available" : "a table",
                         t.unavailable.empty() ? "a table" : "not available: " + t.unavailable});
      }
      continue;
    }
    if (c.headers != t.headers) {
      diffs.push_back({t.title, "header", "-", fmt::format("{}", fmt::join(c.headers, " | ")),
                       fmt::format("{}", fmt::join(t.headers, " | "))});
      continue;
    }
    for (size_t r = 0; r < t.row_labels.size(); ++r) {
      size_t cr = 0;
      while (cr < c.row_labels.size() && c.row_labels[cr] != t.row_labels[r]) ++cr;
      if (cr == c.row_labels.size()) {
        diffs.push_back({t.title, t.row_labels[r], "-", "no such row", "a row"});
        continue;
      }
      for (size_t k = 0; k < t.cells[r].size(); ++k) {
        const Cell& cell = t.cells[r][k];
        const std::string& name = t.column_names[k + 1];
        const std::string ctext = k < c.cells[cr].size() ? c.cells[cr][k] : "(missing)";
        const auto cnum = ParseNumber(ctext);
        const auto rnum = ParseNumber(cell.text);
        // The printed numbers.
        if (cnum && rnum) {
          if (!Close(*cnum, *rnum, cell.scale)) diffs.push_back({t.title, t.row_labels[r], name, ctext, cell.text});
        } else if (ctext != cell.text) {
          diffs.push_back({t.title, t.row_labels[r], name, ctext, cell.text});
          continue;
        }
        // The full-precision values behind them.
        if (cell.value && cr < c.full.size() && k < c.full[cr].size()) {
          const auto& cf = c.full[cr][k];
          const bool nan = std::isnan(*cell.value);
          if ((!cf && !nan) || (cf && !Close(*cf, *cell.value, cell.scale))) {
            diffs.push_back({t.title, t.row_labels[r], name + " (full precision)", cf ? Full(*cf) : "none", Full(*cell.value)});
          }
        } else if (cell.value) {
          diffs.push_back({t.title, t.row_labels[r], name + " (full precision)", "none", Full(*cell.value)});
        }
      }
    }
    for (const auto& label : c.row_labels) {
      if (std::find(t.row_labels.begin(), t.row_labels.end(), label) == t.row_labels.end()) {
        diffs.push_back({t.title, label, "-", "a row", "no such row"});
      }
    }
  }
  return diffs;
}

}  // namespace spm::report
