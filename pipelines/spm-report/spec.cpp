#include "spec.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "spm/pipeline/fields.h"
#include "spm/pipeline/toml_fields.h"
#include "spm/pipeline/value_kind.h"

namespace spm::report {

namespace fs = std::filesystem;

namespace {

using pipeline::FieldKind;
using pipeline::FieldRef;

using pipeline::TomlNodeText;

// "<file> line N, <key>".
std::string Where(const std::string& file, const toml::node& node, const std::string& key) {
  const auto line = node.source().begin.line;
  return line > 0 ? fmt::format("{} line {}, {}", file, line, key) : fmt::format("{}, {}", file, key);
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
    if (it == fields.end()) throw InputError("unknown key", Where(file, v, dotted), TomlNodeText(v));
    pipeline::ReadTomlField(v, *it, Where(file, v, dotted));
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
  if (!a) throw InputError("wrong type, expected an array of tables ([[" + dotted + "]])", Where(file, *node, dotted), TomlNodeText(*node));
  for (size_t i = 0; i < a->size(); ++i) {
    const auto* e = a->get(i)->as_table();
    if (!e) {
      throw InputError("wrong type, expected a table", Where(file, *a->get(i), fmt::format("{}[{}]", dotted, i + 1)),
                       TomlNodeText(*a->get(i)));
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
  Check(!field.empty(), where + ".field", field, "column field not empty");
  Check(IsNumberFormat(format), where + ".format", format, "format is one printf conversion like %.6g");
  Check(IsNumberFormat(deviation_format), where + ".deviation_format", deviation_format,
        "deviation_format is one printf conversion like %.3g");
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
  Check(!columns.empty(), where + ".columns", "none", "a table has >= 1 column");
  Check(title.find('|') == std::string::npos, where + ".title", title, "no | in a table title");
  Check(kind.empty() || pipeline::ParseValueKind(kind).has_value(), where + ".kind", kind,
        "kind is " + pipeline::ValueKindNames());
}

void SeriesSpec::Validate() const {
  Check(!x.empty(), where + ".x", x, "series x column not empty");
  Check(!y.empty(), where + ".y", y, "series y column not empty");
  Check(x_scale != 0.0 && y_scale != 0.0, where + ".x_scale", ErrorValue(x_scale * y_scale), "scales nonzero");
}

void FigureSpec::Validate() const {
  static const std::regex kName("^[a-z0-9_-]+$");
  Check(std::regex_match(name, kName), where + ".name", name, "figure name matches [a-z0-9_-]+");
  const int kinds = !series.empty() + !panels.empty() + !images.empty();
  Check(kinds == 1, where + ".series",
        fmt::format("{} series, {} panels, {} images", series.size(), panels.size(), images.size()),
        "a figure has either [[figure.series]], [[figure.panel]] or images");
  if (!images.empty()) {
    for (const auto& image : images) {
      Check(fs::path(image).extension() == ".png" && !fs::path(image).is_absolute() && image.find("..") == std::string::npos,
            where + ".images", image, "images are .png paths inside results/<study>/");
    }
    return;  // no axes: the stage drew them
  }
  Check(!xlabel.empty(), where + ".xlabel", xlabel, "xlabel (with unit) not empty");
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
      throw InputError("unknown key", Where(file, v, key), TomlNodeText(v));
    }
  }
  if (const toml::node* r = root.get("report")) {
    const auto* t = r->as_table();
    if (!t) throw InputError("wrong type, expected a table", Where(file, *r, "report"), TomlNodeText(*r));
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
      if (!lt) throw InputError("wrong type, expected a table of strings", Where(file, *l, tpath + ".labels"), TomlNodeText(*l));
      for (auto&& [lk, lv] : *lt) {
        auto s = lv.value_exact<std::string>();
        if (!s) throw InputError("wrong type, expected a string", Where(file, lv, tpath + ".labels." + std::string(lk.str())), TomlNodeText(lv));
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
