#pragma once
// The report spec of a study: studies/<study>/report.toml (format in README.md). Each struct
// lists its scalar fields once in VisitFields (key, field, unit, comment); nested arrays of
// tables (columns, trends, series, panels) are read by spec.cpp. Unknown keys are InputErrors
// naming "<file> line N, <dotted key>".
#include <array>
#include <map>
#include <string>
#include <vector>

#include "spm/sim/enum_names.h"
#include "spm/sim/errors.h"

namespace spm::report {

/// Which deviation columns a compared column prints (ColumnSpec::deviation).
enum class DeviationColumns { kBoth, kAbs, kRel, kNone };
constexpr std::array<EnumName<DeviationColumns>, 4> EnumNames(DeviationColumns) {
  return {{{DeviationColumns::kBoth, "both"},
           {DeviationColumns::kAbs, "abs"},
           {DeviationColumns::kRel, "rel"},
           {DeviationColumns::kNone, "none"}}};
}

/// How value rows are paired with the paper values (TableSpec::match): by position, or each
/// computed value with the nearest paper value.
enum class PaperMatch { kIndex, kNearest };
constexpr std::array<EnumName<PaperMatch>, 2> EnumNames(PaperMatch) {
  return {{{PaperMatch::kIndex, "index"}, {PaperMatch::kNearest, "nearest"}}};
}

/// How a figure series is drawn (SeriesSpec::style).
enum class SeriesStyle { kLines, kPoints, kLinespoints };
constexpr std::array<EnumName<SeriesStyle>, 3> EnumNames(SeriesStyle) {
  return {{{SeriesStyle::kLines, "lines"}, {SeriesStyle::kPoints, "points"}, {SeriesStyle::kLinespoints, "linespoints"}}};
}

/// One column of a mirrored table: a field of each row, printed with a format; when the table
/// has paper values the paper value and the deviation follow.
struct ColumnSpec {
  std::string field;                 ///< path in the row: "a/b" (keys or indices), or for values "value", "re", "im", "abs"
  std::string header;                ///< column header with its unit, e.g. "Re (rad/ms)"
  std::string format = "%.6g";       ///< printf conversion for the value and the paper value
  std::string deviation_format = "%.3g";  ///< printf conversion for the deviation columns
  bool paper = true;                 ///< print the paper value and deviation when the table has paper values
  DeviationColumns deviation = DeviationColumns::kBoth;  ///< deviation columns: both (abs and %), abs, rel, none
  std::string where;                 ///< "<file> line N, table[i].columns[j]" (not a key)

  template <class V>
  void VisitFields(V&& v) {
    v("field", field, "", "path of the value in a row; required");
    v("header", header, "", "column header, with the unit");
    v("format", format, "", "printf conversion, e.g. %.6g or %.4f");
    v("deviation_format", deviation_format, "", "printf conversion of the deviation columns");
    v("paper", paper, "", "compare with the paper value");
    v("deviation", deviation, "", "both | abs | rel | none");
  }
  void Validate() const;
};

/// A trend rule evaluated on the computed values of a table (README "Trends").
struct TrendSpec {
  std::string field;                 ///< row field the rule is about (as in ColumnSpec::field; "value" of a [re, im] row is complex)
  std::string relation;              ///< increasing | decreasing | within | less | greater
  std::vector<std::string> order;    ///< row keys in the order of the rule (increasing/decreasing); empty = table order
  std::string row;                   ///< row key (within/less/greater); empty = every row
  double target = 0.0;               ///< the number compared with (within/less/greater) unless `paper`
  bool paper = false;                ///< within: the target is each row's paper value
  double tolerance = 0.0;            ///< within: absolute tolerance, >= 0
  double tolerance_rel = 0.0;        ///< within: tolerance relative to |target|, >= 0
  std::string label;                 ///< text of the verdict entry (default: generated)
  bool has_target = false;           ///< target given (not a key)
  std::string where;                 ///< "<file> line N, table[i].trends[k]" (not a key)

  template <class V>
  void VisitFields(V&& v) {
    v("field", field, "", "row field of the rule; required");
    v("relation", relation, "", "increasing | decreasing | within | less | greater");
    v("order", order, "", "row keys in order (increasing/decreasing)");
    v("row", row, "", "row key (within/less/greater), empty = every row");
    v("target", target, "", "number compared with");
    v("paper", paper, "", "within: compare with each row's paper value");
    v("tolerance", tolerance, "", "absolute tolerance, >= 0");
    v("tolerance_rel", tolerance_rel, "", "relative tolerance, >= 0");
    v("label", label, "", "verdict text");
  }
  void Validate() const;
};

/// A table mirrored from a paper (or a target-versus-achieved table).
struct TableSpec {
  std::string title;                 ///< heading, also the table's identity in --check
  std::string results = "results.json";  ///< results file relative to results/<study>/
  std::string rows;                  ///< JSON pointer to an array or object of rows
  std::string key;                   ///< field of an object row that labels it (default: member name or prefix + index)
  std::string label_prefix = "#";    ///< label of value rows: prefix + 1-based index
  std::string paper;                 ///< JSON pointer (same results file) to the paper values, empty = none
  PaperMatch match = PaperMatch::kIndex;  ///< value rows: pair paper values by index or nearest
  std::string key_header = "";       ///< header of the label column (default "row")
  std::string note;                  ///< paragraph under the table (source of the paper values, assumptions)
  /// Kind of the rows that carry no `kind` field of their own (value rows such as poles computed
  /// from a published model): predicted | fitted | derived | assumed | check; empty = none.
  std::string kind;
  std::map<std::string, std::string> labels;  ///< row key -> printed label (optional [table.labels])
  std::vector<ColumnSpec> columns;
  std::vector<TrendSpec> trends;
  std::string where;                 ///< "<file> line N, table[i]" (not a key)

  template <class V>
  void VisitFields(V&& v) {
    v("title", title, "", "table heading (unique in the study); required");
    v("results", results, "", "results file relative to results/<study>/");
    v("rows", rows, "", "JSON pointer to the rows");
    v("key", key, "", "field labelling an object row");
    v("label_prefix", label_prefix, "", "label prefix of value rows");
    v("paper", paper, "", "JSON pointer to the paper values");
    v("match", match, "", "index | nearest");
    v("key_header", key_header, "", "header of the label column");
    v("note", note, "", "text under the table");
    v("kind", kind, "", "kind of the rows without a kind field: predicted | fitted | derived | assumed | check");
  }
  void Validate() const;
};

/// One curve of a figure, from a CSV with a header row.
struct SeriesSpec {
  std::string csv;                   ///< CSV relative to results/<study>/ (default: the figure's)
  std::string x;                     ///< x column name
  std::string y;                     ///< y column name
  std::string title;                 ///< legend entry
  SeriesStyle style = SeriesStyle::kLines;  ///< lines | points | linespoints
  double x_scale = 1.0;              ///< factor applied to x (unit change)
  double y_scale = 1.0;              ///< factor applied to y (unit change)
  std::string where;

  template <class V>
  void VisitFields(V&& v) {
    v("csv", csv, "", "CSV file relative to results/<study>/");
    v("x", x, "", "x column; required");
    v("y", y, "", "y column; required");
    v("title", title, "", "legend entry");
    v("style", style, "", "lines | points | linespoints");
    v("x_scale", x_scale, "", "factor on x");
    v("y_scale", y_scale, "", "factor on y");
  }
  void Validate() const;
};

/// One plot of a figure (a figure has one, or several stacked panels sharing the x axis).
struct PanelSpec {
  std::string ylabel;                ///< y axis label with unit
  bool logy = false;                 ///< logarithmic y axis
  std::vector<SeriesSpec> series;
  std::string where;

  template <class V>
  void VisitFields(V&& v) {
    v("ylabel", ylabel, "", "y axis label with unit");
    v("logy", logy, "", "logarithmic y axis");
  }
};

/// A figure mirrored from a paper, drawn by gnuplot into reports/<study>/<name>.png.
struct FigureSpec {
  std::string name;                  ///< file name without .png: [a-z0-9_-]+
  std::string title;                 ///< title printed above the plot and in the report
  std::string csv;                   ///< default CSV of the series
  std::string xlabel;                ///< x axis label with unit
  std::string ylabel;                ///< y axis label with unit (single-panel figures)
  bool logx = false;                 ///< logarithmic x axis
  bool logy = false;                 ///< logarithmic y axis (single-panel figures)
  std::vector<int> size;             ///< [width, height] in pixels (default 900 x 560, or 900 x 320 per panel + 80)
  std::string caption;               ///< text under the figure (which paper figure it mirrors)
  std::vector<SeriesSpec> series;    ///< single-panel figures
  std::vector<PanelSpec> panels;     ///< stacked panels (instead of `series`)
  /// PNGs a stage made (simulated images), relative to results/<study>/: copied to
  /// reports/<study>/<name>_<k>.png and embedded side by side, instead of a gnuplot drawing.
  std::vector<std::string> images;
  std::string where;

  template <class V>
  void VisitFields(V&& v) {
    v("name", name, "", "PNG name without extension ([a-z0-9_-]+); required");
    v("title", title, "", "figure title");
    v("csv", csv, "", "default CSV of the series");
    v("xlabel", xlabel, "", "x axis label with unit");
    v("ylabel", ylabel, "", "y axis label with unit");
    v("logx", logx, "", "logarithmic x axis");
    v("logy", logy, "", "logarithmic y axis");
    v("size", size, "px", "[width, height]");
    v("caption", caption, "", "text under the figure");
    v("images", images, "", "PNGs made by a stage, relative to results/<study>/ (instead of series)");
  }
  void Validate() const;
};

/// Which settings of a results file the report prints.
struct SettingsSpec {
  std::string results = "results.json";  ///< results file relative to results/<study>/
  std::vector<std::string> keys;     ///< JSON pointers printed one a line (e.g. "/config/bode")
  bool full_config = true;           ///< the whole resolved "config", collapsed
  std::string where;

  template <class V>
  void VisitFields(V&& v) {
    v("results", results, "", "results file relative to results/<study>/");
    v("keys", keys, "", "JSON pointers printed one a line");
    v("full_config", full_config, "", "print the whole config collapsed");
  }
};

/// The whole report.toml of one study.
struct ReportSpec {
  std::string study;                 ///< folder name (not a key)
  std::string file;                  ///< path of report.toml (not a key)
  std::string title;                 ///< [report] title
  std::string paper;                 ///< [report] citation
  std::string summary;               ///< [report] summary paragraph
  std::vector<TableSpec> tables;
  std::vector<FigureSpec> figures;
  std::vector<SettingsSpec> settings;  ///< default: one entry for results.json

  template <class V>
  void VisitFields(V&& v) {
    v("title", title, "", "report title");
    v("paper", paper, "", "citation of the paper mirrored");
    v("summary", summary, "", "summary paragraph");
  }
};

/// Reads and validates `file` (study name `study`). Throws InputError("malformed TOML (...)",
/// "<file> line N", "column C"), ("unknown key", "<file> line N, <key>", value), wrong types,
/// violated constraints (empty title, unknown relation, bad format, duplicate table title ...).
ReportSpec LoadReportSpec(const std::string& file, const std::string& study);

/// True when `format` is one printf conversion for a double ("%[flags][width][.prec](e|f|g|E|G)").
bool IsNumberFormat(const std::string& format);

}  // namespace spm::report
