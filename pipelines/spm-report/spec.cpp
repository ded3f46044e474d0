#include "spec.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "spm/pipeline/fields.h"

namespace spm::report {

namespace {

using pipeline::FieldKind;
using pipeline::FieldRef;

std::string NodeText(const toml::node& node) {
  if (auto v = node.value_exact<std::string>()) return *v;
  std::ostringstream os;
  node.visit([&](auto&& n) { os << n; });
  std::string s = os.str();
  for (auto& c : s) {
    if (c == '\n') c = ' ';
  }
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

// "<file> line N, <key>".
std::string Where(const std::string& file, const toml::node& node, const std::string& key) {
  const auto line = node.source().begin.line;
  return line > 0 ? fmt::format("{} line {}, {}", file, line, key) : fmt::format("{}, {}", file, key);
}

double AsDouble(const toml::node& node, const std::string& where) {
  if (auto v = node.value_exact<double>()) {
    if (!std::isfinite(*v)) throw InputError("non-finite number", where, NodeText(node));
    return *v;
  }
  if (auto v = node.value_exact<int64_t>()) return static_cast<double>(*v);
  throw InputError("wrong type, expected a number", where, NodeText(node));
}

int AsInt(const toml::node& node, const std::string& where) {
  if (auto v = node.value_exact<int64_t>(); v && std::abs(*v) < 2000000000) return static_cast<int>(*v);
  throw InputError("wrong type, expected an integer", where, NodeText(node));
}

const toml::array& AsArray(const toml::node& node, const std::string& where, const char* expected) {
  if (auto* a = node.as_array()) return *a;
  throw InputError(fmt::format("wrong type, expected {}", expected), where, NodeText(node));
}

void ReadField(const toml::node& node, const FieldRef& f, const std::string& where) {
  switch (f.kind) {
    case FieldKind::kDouble:
      *static_cast<double*>(f.ptr) = AsDouble(node, where);
      return;
    case FieldKind::kInt:
      *static_cast<int*>(f.ptr) = AsInt(node, where);
      return;
    case FieldKind::kBool:
      if (auto v = node.value_exact<bool>()) {
        *static_cast<bool*>(f.ptr) = *v;
        return;
      }
      throw InputError("wrong type, expected true or false", where, NodeText(node));
    case FieldKind::kString:
      if (auto v = node.value_exact<std::string>()) {
        *static_cast<std::string*>(f.ptr) = *v;
        return;
      }
      throw InputError("wrong type, expected a string", where, NodeText(node));
    case FieldKind::kDoubleList: {
      auto& out = *static_cast<std::vector<double>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of numbers")) out.push_back(AsDouble(e, where));
      return;
    }
    case FieldKind::kIntList: {
      auto& out = *static_cast<std::vector<int>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of integers")) out.push_back(AsInt(e, where));
      return;
    }
    case FieldKind::kStringList: {
      auto& out = *static_cast<std::vector<std::string>*>(f.ptr);
      out.clear();
      for (auto&& e : AsArray(node, where, "an array of strings")) {
        auto v = e.value_exact<std::string>();
        if (!v) throw InputError("wrong type, expected an array of strings", where, NodeText(e));
        out.push_back(*v);
      }
      return;
    }
    default:
      throw std::logic_error("spm-report spec: unsupported field kind");
  }
}

// Binds the scalar fields of `options` from table `t` (dotted name `path`); keys in `nested` are
// left to the caller; any other unknown key is an InputError. Returns the keys present.
template <class Options>
std::set<std::string> BindTable(const toml::table& t, Options& options, const std::string& file,
                                const std::string& path, const std::set<std::string>& nested = {}) {
  auto fields = pipeline::CollectFields(options);
  std::set<std::string> present;
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    const std::string dotted = path.empty() ? key : path + "." + key;
    if (nested.count(key)) {
      present.insert(key);
      continue;
    }
    auto it = std::find_if(fields.begin(), fields.end(), [&](const FieldRef& f) { return f.name == key; });
    if (it == fields.end()) throw InputError("unknown key", Where(file, v, dotted), NodeText(v));
    ReadField(v, *it, Where(file, v, dotted));
    present.insert(key);
  }
  return present;
}

// The array of tables at t[key] (absent = empty); each element with its dotted name.
std::vector<std::pair<const toml::table*, std::string>> TableArray(const toml::table& t, const std::string& key,
                                                                    const std::string& file,
                                                                    const std::string& path) {
  std::vector<std::pair<const toml::table*, std::string>> out;
  const toml::node* node = t.get(key);
  if (!node) return out;
  const std::string dotted = path.empty() ? key : path + "." + key;
  const auto* a = node->as_array();
  if (!a) throw InputError("wrong type, expected an array of tables ([[" + dotted + "]])", Where(file, *node, dotted), NodeText(*node));
  for (size_t i = 0; i < a->size(); ++i) {
    const auto* e = a->get(i)->as_table();
    if (!e) {
      throw InputError("wrong type, expected a table", Where(file, *a->get(i), fmt::format("{}[{}]", dotted, i + 1)),
                       NodeText(*a->get(i)));
    }
    out.emplace_back(e, fmt::format("{}[{}]", dotted, i + 1));
  }
  return out;
}

std::string LineWhere(const std::string& file, const toml::node& node, const std::string& path) {
  return Where(file, node, path);
}

void Check(bool ok, const std::string& where, const std::string& value, const std::string& constraint) {
  if (!ok) throw InputError("Violated constraint: " + constraint, where, value);
}

bool IsPointer(const std::string& p) { return p.empty() || p[0] == '/'; }

std::vector<SeriesSpec> ReadSeries(const toml::table& t, const std::string& file, const std::string& path) {
  std::vector<SeriesSpec> out;
  for (auto& [st, spath] : TableArray(t, "series", file, path)) {
    SeriesSpec s;
    BindTable(*st, s, file, spath);
    s.where = LineWhere(file, *st, spath);
    s.Validate();
    out.push_back(s);
  }
  return out;
}

}  // namespace

bool IsNumberFormat(const std::string& format) {
  static const std::regex kFormat(R"(^[^%]*%[-+ 0#]*[0-9]{0,2}(\.[0-9]{1,2})?[efgEG][^%]*$)");
  return std::regex_match(format, kFormat);
}

void ColumnSpec::Validate() const {
  Check(!field.empty(), where, field, "column field not empty");
  Check(IsNumberFormat(format), where + ".format", format, "format is one printf conversion like %.6g");
  Check(IsNumberFormat(deviation_format), where + ".deviation_format", deviation_format,
        "deviation_format is one printf conversion like %.3g");
  Check(deviation == "both" || deviation == "abs" || deviation == "rel" || deviation == "none",
        where + ".deviation", deviation, "deviation is both, abs, rel or none");
}

void TrendSpec::Validate() const {
  Check(!field.empty(), where + ".field", field, "trend field not empty");
  const bool ordered = relation == "increasing" || relation == "decreasing";
  const bool compare = relation == "within" || relation == "less" || relation == "greater";
  Check(ordered || compare, where + ".relation", relation, "relation is increasing, decreasing, within, less or greater");
  if (ordered) Check(order.empty() || order.size() >= 2, where + ".order", fmt::format("{} rows", order.size()), "order names >= 2 rows");
  if (compare) {
    Check(has_target != paper, where + ".target", has_target ? "target and paper" : "none",
          "exactly one of target or paper = true");
    Check(relation == "within" || !paper, where + ".paper", "true", "paper = true only with relation within");
  }
  Check(tolerance >= 0.0, where + ".tolerance", ErrorValue(tolerance), "tolerance >= 0");
  Check(tolerance_rel >= 0.0, where + ".tolerance_rel", ErrorValue(tolerance_rel), "tolerance_rel >= 0");
}

void TableSpec::Validate() const {
  Check(!title.empty(), where + ".title", title, "table title not empty");
  Check(!rows.empty() && IsPointer(rows), where + ".rows", rows, "rows is a JSON pointer starting with /");
  Check(IsPointer(paper), where + ".paper", paper, "paper is empty or a JSON pointer starting with /");
  Check(match == "index" || match == "nearest", where + ".match", match, "match is index or nearest");
  Check(!columns.empty(), where + ".columns", "none", "a table has >= 1 column");
  Check(title.find('|') == std::string::npos, where + ".title", title, "no | in a table title");
}

void SeriesSpec::Validate() const {
  Check(!x.empty(), where + ".x", x, "series x column not empty");
  Check(!y.empty(), where + ".y", y, "series y column not empty");
  Check(style == "lines" || style == "points" || style == "linespoints", where + ".style", style,
        "style is lines, points or linespoints");
  Check(x_scale != 0.0 && y_scale != 0.0, where + ".x_scale", ErrorValue(x_scale * y_scale), "scales nonzero");
}

void FigureSpec::Validate() const {
  static const std::regex kName("^[a-z0-9_-]+$");
  Check(std::regex_match(name, kName), where + ".name", name, "figure name matches [a-z0-9_-]+");
  Check(!xlabel.empty(), where + ".xlabel", xlabel, "xlabel (with unit) not empty");
  Check(series.empty() != panels.empty(), where + ".series", fmt::format("{} series, {} panels", series.size(), panels.size()),
        "a figure has either [[figure.series]] or [[figure.panel]]");
  Check(size.empty() || (size.size() == 2 && size[0] >= 200 && size[1] >= 150 && size[0] <= 4000 && size[1] <= 4000),
        where + ".size", fmt::format("{} values", size.size()), "size is [width, height] in 200..4000 px");
  for (const auto& p : panels) Check(!p.series.empty(), p.where, "no series", "a panel has >= 1 [[figure.panel.series]]");
  auto csv_given = [&](const SeriesSpec& s) { return !s.csv.empty() || !csv.empty(); };
  for (const auto& s : series) Check(csv_given(s), s.where + ".csv", "none", "csv given in the series or the figure");
  for (const auto& p : panels) {
    for (const auto& s : p.series) Check(csv_given(s), s.where + ".csv", "none", "csv given in the series or the figure");
  }
}

ReportSpec LoadReportSpec(const std::string& file, const std::string& study) {
  toml::table root;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw InputError("cannot read report spec", file, "no such file");
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("malformed TOML ({})", e.description()), fmt::format("{} line {}", file, e.source().begin.line),
                     fmt::format("column {}", e.source().begin.column));
  }
  ReportSpec spec;
  spec.study = study;
  spec.file = file;
  for (auto&& [k, v] : root) {
    const std::string key(k.str());
    if (key != "report" && key != "table" && key != "figure" && key != "settings") {
      throw InputError("unknown key", Where(file, v, key), NodeText(v));
    }
  }
  if (const toml::node* r = root.get("report")) {
    const auto* t = r->as_table();
    if (!t) throw InputError("wrong type, expected a table", Where(file, *r, "report"), NodeText(*r));
    BindTable(*t, spec, file, "report");
  } else {
    throw InputError("missing section", file, "[report]");
  }
  Check(!spec.title.empty(), file + ", report.title", "", "report.title not empty");

  std::set<std::string> titles;
  for (auto& [tt, tpath] : TableArray(root, "table", file, "")) {
    TableSpec table;
    table.where = LineWhere(file, *tt, tpath);
    BindTable(*tt, table, file, tpath, {"columns", "column", "trends", "trend", "labels"});
    if (tt->get("column")) throw InputError("unknown key (use columns = [...] or [[table.columns]])", Where(file, *tt->get("column"), tpath + ".column"), "");
    if (tt->get("trend")) throw InputError("unknown key (use trends = [...] or [[table.trends]])", Where(file, *tt->get("trend"), tpath + ".trend"), "");
    for (auto& [ct, cpath] : TableArray(*tt, "columns", file, tpath)) {
      ColumnSpec c;
      c.where = LineWhere(file, *ct, cpath);
      BindTable(*ct, c, file, cpath);
      if (c.header.empty()) c.header = c.field;
      c.Validate();
      table.columns.push_back(c);
    }
    for (auto& [rt, rpath] : TableArray(*tt, "trends", file, tpath)) {
      TrendSpec r;
      r.where = LineWhere(file, *rt, rpath);
      const auto present = BindTable(*rt, r, file, rpath);
      r.has_target = present.count("target") > 0;
      r.Validate();
      table.trends.push_back(r);
    }
    if (const toml::node* l = tt->get("labels")) {
      const auto* lt = l->as_table();
      if (!lt) throw InputError("wrong type, expected a table of strings", Where(file, *l, tpath + ".labels"), NodeText(*l));
      for (auto&& [lk, lv] : *lt) {
        auto s = lv.value_exact<std::string>();
        if (!s) throw InputError("wrong type, expected a string", Where(file, lv, tpath + ".labels." + std::string(lk.str())), NodeText(lv));
        table.labels[std::string(lk.str())] = *s;
      }
    }
    table.Validate();
    Check(titles.insert(table.title).second, table.where + ".title", table.title, "table titles unique in a study");
    spec.tables.push_back(table);
  }

  std::set<std::string> names;
  for (auto& [ft, fpath] : TableArray(root, "figure", file, "")) {
    FigureSpec fig;
    fig.where = LineWhere(file, *ft, fpath);
    BindTable(*ft, fig, file, fpath, {"series", "panel"});
    fig.series = ReadSeries(*ft, file, fpath);
    for (auto& [pt, ppath] : TableArray(*ft, "panel", file, fpath)) {
      PanelSpec p;
      p.where = LineWhere(file, *pt, ppath);
      BindTable(*pt, p, file, ppath, {"series"});
      p.series = ReadSeries(*pt, file, ppath);
      fig.panels.push_back(p);
    }
    fig.Validate();
    Check(names.insert(fig.name).second, fig.where + ".name", fig.name, "figure names unique in a study");
    spec.figures.push_back(fig);
  }

  for (auto& [st, spath] : TableArray(root, "settings", file, "")) {
    SettingsSpec s;
    s.where = LineWhere(file, *st, spath);
    BindTable(*st, s, file, spath);
    for (const auto& k : s.keys) Check(IsPointer(k) && !k.empty(), s.where + ".keys", k, "keys are JSON pointers starting with /");
    spec.settings.push_back(s);
  }
  if (spec.settings.empty()) spec.settings.push_back(SettingsSpec{});
  return spec;
}

}  // namespace spm::report
