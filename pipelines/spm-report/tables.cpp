// Mirrored tables: rows from a results file, paper values beside them, deviations, trends.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <set>
#include <optional>
#include <sstream>
#include <tuple>

#include "report.h"
#include "spm/pipeline/value_kind.h"

namespace spm::report {

const Json* ResultsCache::Get(const std::string& rel, std::string& error) {
  auto it = files_.find(rel);
  if (it == files_.end()) {
    Json j;
    std::string err;
    const auto path = dir_ / rel;
    std::ifstream in(path);
    if (!in) {
      err = fmt::format("no results file {}", rel);
    } else {
      try {
        j = Json::parse(in);
      } catch (const Json::parse_error& e) {
        err = fmt::format("malformed JSON in {} (byte {})", rel, e.byte);
      } catch (const Json::exception& e) {  // e.g. a number beyond the range of a double
        err = fmt::format("malformed JSON in {} ({})", rel, e.what());
      }
    }
    it = files_.emplace(rel, std::make_pair(std::move(j), err)).first;
  }
  error = it->second.second;
  return error.empty() ? &it->second.first : nullptr;
}

std::string FormatNumber(const std::string& format, double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[128];
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  std::snprintf(buf, sizeof buf, format.c_str(), x);
#pragma GCC diagnostic pop
  std::string s(buf);
  // "-0", "-0.000", "-0e+00": a negative zero after rounding reads as a sign error.
  if (!s.empty() && s[0] == '-' && s.find_first_of("123456789") == std::string::npos) s.erase(0, 1);
  return s;
}

namespace {

// A value read from a row: real or complex ([re, im]).
struct Value {
  std::complex<double> z;
  bool complex = false;
  double scale = 0.0;  // |z| for the parts of a complex number
};

bool IsPair(const Json& j) {
  return j.is_array() && j.size() == 2 && j[0].is_number() && j[1].is_number();
}

std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream is(path);
  while (std::getline(is, part, '/')) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

// Field `path` of `row`: keys / indices separated by '/'; on a [re, im] pair the last part may be
// re, im or abs; "value" is the row itself.
std::optional<Value> GetValue(const Json& row, const std::string& path) {
  const Json* cur = &row;
  const auto parts = SplitPath(path);
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const bool last = i + 1 == parts.size();
    if (p == "value" && last) break;
    if (IsPair(*cur) && last && (p == "re" || p == "im" || p == "abs")) {
      const std::complex<double> z((*cur)[0].get<double>(), (*cur)[1].get<double>());
      Value v;
      v.z = p == "re" ? z.real() : p == "im" ? z.imag() : std::abs(z);
      v.scale = std::abs(z);
      return v;
    }
    if (cur->is_object()) {
      auto it = cur->find(p);
      if (it == cur->end()) return std::nullopt;
      cur = &*it;
    } else if (cur->is_array() && !p.empty() && std::all_of(p.begin(), p.end(), ::isdigit)) {
      const size_t k = std::stoul(p);
      if (k >= cur->size()) return std::nullopt;
      cur = &(*cur)[k];
    } else {
      return std::nullopt;
    }
  }
  if (cur->is_number()) return Value{cur->get<double>(), false, 0.0};
  if (IsPair(*cur)) {
    const std::complex<double> z((*cur)[0].get<double>(), (*cur)[1].get<double>());
    return Value{z, true, std::abs(z)};
  }
  return std::nullopt;
}

std::optional<double> GetReal(const Json* row, const std::string& path, double* scale) {
  if (!row) return std::nullopt;
  auto v = GetValue(*row, path);
  if (!v || v->complex) return std::nullopt;
  if (scale) *scale = v->scale;
  return v->z.real();
}

// The last path component: what a scalar paper entry of an object row stands for.
std::string LastPart(const std::string& path) {
  const auto parts = SplitPath(path);
  return parts.empty() ? "value" : parts.back();
}

std::string KeyText(const Json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number_integer()) return std::to_string(j.get<long long>());
  if (j.is_number()) return FormatNumber("%.6g", j.get<double>());
  return j.dump();
}

using pipeline::ValueKind;

struct Row {
  std::string key;        // key used by trends and paper matching
  std::string label;      // printed
  const Json* data = nullptr;   // computed row (nullptr: paper-only row)
  const Json* paper = nullptr;  // its paper entry
  bool object = false;          // object row (fields by path) or value row
  std::optional<ValueKind> kind;  // the row's `kind` field, else the table's (README "Kinds")
  std::string fitted_key;         // the row's `fitted_key` (the calibration target it was tuned to)
};

double Distance(const Json& a, const Json& b) {
  auto as_complex = [](const Json& j) -> std::optional<std::complex<double>> {
    if (j.is_number()) return std::complex<double>(j.get<double>(), 0.0);
    if (IsPair(j)) return std::complex<double>(j[0].get<double>(), j[1].get<double>());
    return std::nullopt;
  };
  auto za = as_complex(a), zb = as_complex(b);
  if (!za || !zb) return std::numeric_limits<double>::infinity();
  return std::abs(*za - *zb);
}

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

// Paper entry of an object row (the whole entry) and the field value it holds for `path`.
std::optional<double> PaperValue(const Row& row, const std::string& path, bool first_paper_column, double* scale) {
  if (!row.paper) return std::nullopt;
  if (row.object) {
    if (row.paper->is_object()) return GetReal(row.paper, path, scale);
    if (!first_paper_column) return std::nullopt;
    return GetReal(row.paper, LastPart(path) == "re" || LastPart(path) == "im" || LastPart(path) == "abs" ? LastPart(path) : "value", scale);
  }
  return GetReal(row.paper, path, scale);
}

std::optional<Value> PaperComplex(const Row& row, const std::string& path) {
  if (!row.paper) return std::nullopt;
  if (row.object && !row.paper->is_object()) return GetValue(*row.paper, "value");
  return GetValue(*row.paper, path);
}

std::string TolText(const TrendSpec& t) {
  if (t.tolerance == 0.0 && t.tolerance_rel == 0.0) return "exactly";
  std::string s = "within ";
  if (t.tolerance > 0.0) s += FormatNumber("%.3g", t.tolerance);
  if (t.tolerance > 0.0 && t.tolerance_rel > 0.0) s += " + ";
  if (t.tolerance_rel > 0.0) s += FormatNumber("%.3g", t.tolerance_rel) + " relative";
  return s;
}

// Values in verdict details: 10 digits, enough to show why a tight tolerance failed.
std::string ValueText(const Value& v) {
  if (!v.complex) return FormatNumber("%.10g", v.z.real());
  return FormatNumber("%.10g", v.z.real()) + (v.z.imag() < 0 ? " - " : " + ") + FormatNumber("%.10g", std::abs(v.z.imag())) + "i";
}

// One evaluated trend: whether it holds, its text and, when it does not, why.
struct TrendOutcome {
  bool holds = true;
  std::string text;
  std::string failures;  // "values 1.1, 2.5" (empty when it holds)
};

// The computed row with key `key`, nullptr when there is none.
const Row* FindComputedRow(const std::vector<Row>& rows, const std::string& key) {
  for (const auto& r : rows) {
    if (r.key == key && r.data) return &r;
  }
  return nullptr;
}

// A trend checked on the values, before its label and the summary of its failures.
struct TrendCheck {
  bool holds = true;
  std::string text;
  std::vector<std::string> failures;
};

// "increasing" / "decreasing": the field over `order` (or every computed row) in that order.
TrendCheck CheckMonotoneTrend(const TrendSpec& t, const std::vector<Row>& rows) {
  TrendCheck c;
  std::vector<const Row*> seq;
  if (t.order.empty()) {
    for (const auto& r : rows) {
      if (r.data) seq.push_back(&r);
    }
  } else {
    for (const auto& k : t.order) {
      const Row* r = FindComputedRow(rows, k);
      if (!r) c.failures.push_back(fmt::format("no row {}", k));
      seq.push_back(r);
    }
  }
  const char* op = t.relation == "increasing" ? " < " : " > ";
  std::vector<std::string> labels, values;
  double prev = 0.0;
  bool has_prev = false;
  for (size_t i = 0; i < seq.size(); ++i) {
    labels.push_back(seq[i] ? seq[i]->label : t.order[i]);
    auto v = seq[i] ? GetValue(*seq[i]->data, t.field) : std::nullopt;
    if (seq[i] && (!v || v->complex)) c.failures.push_back(fmt::format("{} has no real {}", labels.back(), t.field));
    values.push_back(v && !v->complex ? FormatNumber("%.4g", v->z.real()) : "?");
    if (v && !v->complex) {
      const double x = v->z.real();
      if (has_prev && !(t.relation == "increasing" ? x > prev : x < prev)) c.holds = false;
      prev = x;
      has_prev = true;
    } else {
      has_prev = false;
    }
  }
  if (seq.size() < 2) c.failures.push_back("fewer than 2 rows");
  c.text = fmt::format("{} {} over {}", t.field, t.relation, fmt::join(labels, op));
  if (!c.holds && c.failures.empty()) c.failures.push_back(fmt::format("values {}", fmt::join(values, ", ")));
  return c;
}

// "within" / "less" / "greater" on one row: the failure text, none when the row satisfies it.
std::optional<std::string> CompareRowWithTarget(const TrendSpec& t, const Row& r) {
  if (!r.data) {
    if (t.paper) return fmt::format("{}: paper value without a computed one", r.label);
    return std::nullopt;
  }
  auto v = GetValue(*r.data, t.field);
  if (!v) return fmt::format("{}: no {}", r.label, t.field);
  Value target{t.target, false, 0.0};
  if (t.paper) {
    auto p = PaperComplex(r, t.field);
    if (!p) return fmt::format("{}: no paper value", r.label);
    target = *p;
  }
  bool ok;
  if (t.relation == "within") {
    ok = std::abs(v->z - target.z) <= t.tolerance + t.tolerance_rel * std::abs(target.z);
  } else {
    if (v->complex) return fmt::format("{}: {} is complex", r.label, t.field);
    ok = t.relation == "less" ? v->z.real() < target.z.real() : v->z.real() > target.z.real();
  }
  if (ok) return std::nullopt;
  return t.relation == "within" ? fmt::format("{}: {} vs {}, |Δ| {}", r.label, ValueText(*v), ValueText(target),
                                              FormatNumber("%.3g", std::abs(v->z - target.z)))
                                : fmt::format("{}: {}", r.label, ValueText(*v));
}

// "within" / "less" / "greater": the field of `row` (or of every row) against the paper or target.
TrendCheck CheckValueTrend(const TrendSpec& t, const std::vector<Row>& rows) {
  TrendCheck c;
  std::vector<const Row*> targets;
  if (!t.row.empty()) {
    const Row* r = FindComputedRow(rows, t.row);
    if (!r) c.failures.push_back(fmt::format("no row {}", t.row));
    else targets.push_back(r);
  } else {
    for (const auto& r : rows) targets.push_back(&r);
  }
  for (const Row* r : targets) {
    if (auto failure = CompareRowWithTarget(t, *r)) c.failures.push_back(*failure);
  }
  const std::string subject = t.row.empty() ? fmt::format("every {}", t.field) : fmt::format("{} of {}", t.field, targets.empty() ? t.row : targets[0]->label);
  if (t.relation == "within") {
    c.text = t.paper ? fmt::format("{} {} of the paper", subject, TolText(t))
                     : fmt::format("{} {} of {}", subject, TolText(t), FormatNumber("%.6g", t.target));
  } else {
    c.text = fmt::format("{} {} {}", subject, t.relation == "less" ? "<" : ">", FormatNumber("%.6g", t.target));
  }
  return c;
}

// Evaluates one trend on the computed values: its check, its label, at most three failures.
TrendOutcome EvaluateTrend(const TrendSpec& t, const std::vector<Row>& rows) {
  const bool monotone = t.relation == "increasing" || t.relation == "decreasing";
  TrendCheck c = monotone ? CheckMonotoneTrend(t, rows) : CheckValueTrend(t, rows);
  if (!c.failures.empty()) c.holds = false;
  if (!t.label.empty()) c.text = t.label;
  TrendOutcome out{c.holds, c.text, ""};
  if (!c.holds && !c.failures.empty()) {
    const size_t shown = std::min<size_t>(c.failures.size(), 3);
    std::vector<std::string> head(c.failures.begin(), c.failures.begin() + static_cast<long>(shown));
    out.failures = fmt::format("{}{}", fmt::join(head, "; "),
                               c.failures.size() > shown ? fmt::format("; {} more", c.failures.size() - shown) : "");
  }
  return out;
}

// The rows a trend speaks of: its `order` (or every computed row) for increasing/decreasing, its
// `row` (or every computed row) otherwise. Rows it names that do not exist are left out (the
// trend fails on them anyway).
std::vector<const Row*> TrendRows(const TrendSpec& t, const std::vector<Row>& rows) {
  std::vector<const Row*> out;
  const bool ordered = t.relation == "increasing" || t.relation == "decreasing";
  std::vector<std::string> keys = ordered ? t.order : std::vector<std::string>();
  if (!ordered && !t.row.empty()) keys.push_back(t.row);
  for (const auto& r : rows) {
    if (!r.data) continue;
    if (keys.empty() || std::find(keys.begin(), keys.end(), r.key) != keys.end()) out.push_back(&r);
  }
  return out;
}

// What a trend is about (README "Kinds"): a fitted value when any of its rows is fitted (it then
// restates the calibration), a check when all its rows are checks, an assumption when all are
// assumed, else a prediction (predicted or derived rows).
ValueKind TrendKind(const std::vector<const Row*>& rows) {
  auto all = [&](ValueKind k) {
    return !rows.empty() && std::all_of(rows.begin(), rows.end(), [&](const Row* r) { return r->kind == k; });
  };
  if (std::any_of(rows.begin(), rows.end(), [](const Row* r) { return r->kind == ValueKind::kFitted; })) {
    return ValueKind::kFitted;
  }
  if (all(ValueKind::kCheck)) return ValueKind::kCheck;
  if (all(ValueKind::kAssumed)) return ValueKind::kAssumed;
  return ValueKind::kPredicted;
}

// Reads each computed row's kind (its `kind` field, else the table's `kind`) and `fitted_key`.
// Returns an error text when a kind is not one of the names, or when a table with paper values or
// trends has a computed row of no kind (every number compared with a paper must say what it is).
std::string AssignKinds(const TableSpec& spec, std::vector<Row>& rows) {
  const auto table_kind = spec.kind.empty() ? std::nullopt : pipeline::ParseValueKind(spec.kind);
  for (auto& r : rows) {
    r.kind = table_kind;
    if (!r.data || !r.data->is_object()) continue;
    if (auto it = r.data->find("kind"); it != r.data->end()) {
      const std::string name = it->is_string() ? it->get<std::string>() : it->dump();
      r.kind = pipeline::ParseValueKind(name);
      if (!r.kind) return fmt::format("row {} has kind \"{}\" (expected {})", r.key, name, pipeline::ValueKindNames());
    }
    if (auto it = r.data->find("fitted_key"); it != r.data->end() && it->is_string()) r.fitted_key = it->get<std::string>();
  }
  if (spec.paper.empty() && spec.trends.empty()) return "";
  for (const auto& r : rows) {
    if (r.data && !r.kind) {
      return fmt::format("row {} has no kind (a `kind` field in the results row, or `kind` in the table spec: {})",
                         r.key, pipeline::ValueKindNames());
    }
  }
  return "";
}

// The kind column's text of a row: "predicted", "derived", ...; a fitted row says how close it was
// fitted to its target (the first paper column's relative deviation) and the key it was fitted to.
std::string KindText(const Row& r, const TableSpec& spec, size_t first_paper_column) {
  if (!r.kind) return "—";
  std::string text(pipeline::ToString(*r.kind));
  if (*r.kind != ValueKind::kFitted) return text;
  if (first_paper_column < spec.columns.size()) {
    const std::string& field = spec.columns[first_paper_column].field;
    const auto v = GetReal(r.data, field, nullptr);
    const auto p = PaperValue(r, field, true, nullptr);
    if (v && p && *p != 0.0) text += " to " + FormatNumber("%.2g", 100.0 * std::abs(*v - *p) / std::abs(*p)) + " %";
  }
  if (!r.fitted_key.empty()) text += " (" + r.fitted_key + ")";
  return text;
}

// The verdict of a table: trends sorted by what they are about. Only predictions and checks are
// counted; a trend on a fitted row is shown with "◦" and whether the calibration met it.
void EvaluateTrends(const TableSpec& spec, const std::vector<Row>& rows, RenderedTable& out) {
  std::vector<std::string> predictions, checks, fitted, assumed;
  for (const auto& t : spec.trends) {
    const TrendOutcome o = EvaluateTrend(t, rows);
    const ValueKind kind = TrendKind(TrendRows(t, rows));
    const std::string failing = o.failures.empty() ? "" : " (fails: " + o.failures + ")";
    const std::string mark = o.holds ? "✓ " : "✗ ";
    switch (kind) {
      case ValueKind::kFitted:
        fitted.push_back("◦ " + o.text + (o.holds ? " (met by the fit)" : " (missed by the fit: " + o.failures + ")"));
        break;
      case ValueKind::kAssumed:
        assumed.push_back("◦ " + o.text + (o.holds ? "" : failing));
        break;
      case ValueKind::kCheck:
        out.checks_hold += o.holds ? 1 : 0;
        ++out.checks_total;
        checks.push_back(mark + o.text + failing);
        break;
      default:
        out.predictions_hold += o.holds ? 1 : 0;
        ++out.predictions_total;
        predictions.push_back(mark + o.text + failing);
    }
  }
  std::vector<std::string> parts;
  if (!predictions.empty()) {
    parts.push_back(fmt::format("predictions: {} of {} hold: {}", out.predictions_hold, out.predictions_total,
                                fmt::join(predictions, "; ")));
  }
  if (!checks.empty()) {
    parts.push_back(fmt::format("checks: {} of {} hold: {}", out.checks_hold, out.checks_total, fmt::join(checks, "; ")));
  }
  if (!fitted.empty()) parts.push_back(fmt::format("fitted, not counted: {}", fmt::join(fitted, "; ")));
  if (!assumed.empty()) parts.push_back(fmt::format("assumed, not counted: {}", fmt::join(assumed, "; ")));
  out.verdict = fmt::format("{}", fmt::join(parts, ". "));
}

// The value at JSON pointer `pointer` of `doc`; null with `unavailable` set when it is missing or
// malformed (`what` names it in the message).
const Json* ResolvePointer(const Json& doc, const TableSpec& spec, const std::string& pointer, const char* what,
                           std::string& unavailable) {
  try {
    const Json::json_pointer ptr(pointer);
    if (!doc.contains(ptr)) {
      unavailable = fmt::format("{} has no {} ({})", spec.results, pointer, what);
      return nullptr;
    }
    return &doc.at(ptr);
  } catch (const Json::exception&) {
    unavailable = fmt::format("bad JSON pointer {} ({})", pointer, what);
    return nullptr;
  }
}

// The computed rows and their keys: the `key` field of an object row, else the object key, else
// label_prefix + index (1-based).
std::vector<Row> ReadRows(const TableSpec& spec, const Json& rows_json) {
  std::vector<Row> rows;
  size_t index = 0;
  for (auto it = rows_json.begin(); it != rows_json.end(); ++it, ++index) {
    Row r;
    r.data = &*it;
    r.object = it->is_object();
    if (r.object && !spec.key.empty() && it->contains(spec.key)) {
      r.key = KeyText((*it)[spec.key]);
    } else if (rows_json.is_object()) {
      r.key = it.key();
    } else {
      r.key = spec.label_prefix + std::to_string(index + 1);
    }
    rows.push_back(r);
  }
  return rows;
}

// Pairs rows with an array of paper values: by `match` = "nearest" (greedy by increasing distance,
// exact for well separated sets such as poles) or in order; paper values that no computed row
// matches get rows of their own.
void PairPaperArray(const TableSpec& spec, const Json& paper_json, std::vector<Row>& rows) {
  std::vector<bool> used(paper_json.size(), false);
  if (spec.match == PaperMatch::kNearest) {
    std::vector<std::tuple<double, size_t, size_t>> pairs;
    for (size_t i = 0; i < rows.size(); ++i) {
      for (size_t k = 0; k < paper_json.size(); ++k) {
        const double d = Distance(*rows[i].data, paper_json[k]);
        if (std::isfinite(d)) pairs.emplace_back(d, i, k);
      }
    }
    std::sort(pairs.begin(), pairs.end());
    std::vector<bool> row_done(rows.size(), false);
    for (const auto& [d, i, k] : pairs) {
      if (row_done[i] || used[k]) continue;
      rows[i].paper = &paper_json[k];
      row_done[i] = true;
      used[k] = true;
    }
  } else {
    for (size_t i = 0; i < rows.size() && i < paper_json.size(); ++i) {
      rows[i].paper = &paper_json[i];
      used[i] = true;
    }
  }
  for (size_t k = 0; k < paper_json.size(); ++k) {
    if (used[k]) continue;
    Row r;
    r.key = spec.label_prefix + std::to_string(rows.size() + 1);
    r.paper = &paper_json[k];
    r.object = paper_json[k].is_object();
    rows.push_back(r);
  }
}

// Attaches the paper entries to the rows: an object keyed by row or an array with the key field
// (object rows), an array (PairPaperArray). Returns an error text when they do not fit.
std::string AttachPaper(const TableSpec& spec, const Json& paper_json, std::vector<Row>& rows) {
  const bool value_rows = !rows.empty() && !rows[0].object;
  if (paper_json.is_object() && !value_rows) {
    for (auto& r : rows) {
      auto it = paper_json.find(r.key);
      if (it != paper_json.end()) r.paper = &*it;
    }
  } else if (paper_json.is_array() && !value_rows && !spec.key.empty()) {
    for (auto& r : rows) {
      for (const auto& e : paper_json) {
        if (e.is_object() && e.contains(spec.key) && KeyText(e[spec.key]) == r.key) r.paper = &e;
      }
    }
  } else if (paper_json.is_array()) {
    PairPaperArray(spec, paper_json, rows);
  } else {
    return fmt::format("paper values {} do not fit the rows (object rows take an object keyed "
                       "by row or an array with the key field; value rows an array)", spec.paper);
  }
  return "";
}

// Printed labels: spec.labels or the key, " (paper only)" for rows without data, made unique.
void AssignLabels(const TableSpec& spec, std::vector<Row>& rows) {
  std::set<std::string> seen;
  for (auto& r : rows) {
    auto it = spec.labels.find(r.key);
    r.label = it != spec.labels.end() ? it->second : r.key;
    if (!r.data) r.label += " (paper only)";
    std::string label = r.label;
    for (int n = 2; !seen.insert(label).second; ++n) label = fmt::format("{} ({})", r.label, n);
    r.label = label;
  }
}

// One printed column after the row label (and kind): a spec column's value, paper value or
// deviation.
struct SubColumn {
  enum Part { kValue, kPaper, kAbsDeviation, kRelDeviation };
  size_t column;  // index in spec.columns
  Part part;
};

// The headers and column names of the table (row, kind, then each spec column with its paper
// value and deviations) into `out`; returns what each column after row and kind shows.
std::vector<SubColumn> LayoutColumns(const TableSpec& spec, bool has_paper, bool kind_column, RenderedTable& out) {
  auto add = [&](const std::string& header, const std::string& name) {
    out.headers.push_back(header);
    out.column_names.push_back(name);
  };
  add(spec.key_header.empty() ? "row" : spec.key_header, spec.key_header.empty() ? "row" : spec.key_header);
  if (kind_column) add("kind", "kind");
  std::vector<SubColumn> subs;
  for (size_t c = 0; c < spec.columns.size(); ++c) {
    const auto& col = spec.columns[c];
    add(col.header, col.header);
    subs.push_back({c, SubColumn::kValue});
    if (!(has_paper && col.paper)) continue;
    add("paper", col.header + " paper");
    subs.push_back({c, SubColumn::kPaper});
    if (col.deviation == DeviationColumns::kBoth || col.deviation == DeviationColumns::kAbs) {
      add("Δ", col.header + " Δ");
      subs.push_back({c, SubColumn::kAbsDeviation});
    }
    if (col.deviation == DeviationColumns::kBoth || col.deviation == DeviationColumns::kRel) {
      add("Δ %", col.header + " Δ %");
      subs.push_back({c, SubColumn::kRelDeviation});
    }
  }
  return subs;
}

// Index of the first spec column with paper values, spec.columns.size() when none has them.
size_t FirstPaperColumn(const TableSpec& spec) {
  for (size_t c = 0; c < spec.columns.size(); ++c) {
    if (spec.columns[c].paper) return c;
  }
  return spec.columns.size();
}

// The cell of row `r` in sub-column `sub`: the value or paper value in the column's format, or
// the absolute or relative (%) deviation with the scale of its operands; "—" when absent.
Cell RenderCell(const TableSpec& spec, const SubColumn& sub, const Row& r, size_t first_paper_column) {
  const auto& col = spec.columns[sub.column];
  double vscale = 0.0, pscale = 0.0;
  const auto v = GetReal(r.data, col.field, &vscale);
  const auto p = PaperValue(r, col.field, sub.column == first_paper_column, &pscale);
  switch (sub.part) {
    case SubColumn::kValue:
      if (v) return Cell{FormatNumber(col.format, *v), *v, vscale};
      break;
    case SubColumn::kPaper:
      if (p) return Cell{FormatNumber(col.format, *p), *p, pscale};
      break;
    case SubColumn::kAbsDeviation:
      if (v && p) {
        const double d = *v - *p;
        return Cell{FormatNumber(col.deviation_format, d), d, std::max({std::abs(*v), std::abs(*p), vscale, pscale})};
      }
      break;
    case SubColumn::kRelDeviation:
      if (v && p && *p != 0.0) {
        const double d = 100.0 * (*v - *p) / std::abs(*p);
        const double s = 100.0 * std::max({std::abs(*v), std::abs(*p), vscale, pscale}) / std::abs(*p);
        return Cell{FormatNumber(col.deviation_format, d), d, s};
      }
      break;
  }
  return Cell{"—", std::nullopt, 0.0};
}

// The row labels and cells of every row into `out` (the kind column first when shown).
void FillCells(const TableSpec& spec, const std::vector<Row>& rows, const std::vector<SubColumn>& subs,
               bool kind_column, RenderedTable& out) {
  const size_t first_paper_column = FirstPaperColumn(spec);
  for (const auto& r : rows) {
    out.row_labels.push_back(r.label);
    std::vector<Cell> line;
    if (kind_column) line.push_back(Cell{r.data ? KindText(r, spec, first_paper_column) : "—", std::nullopt, 0.0});
    for (const auto& sub : subs) line.push_back(RenderCell(spec, sub, r, first_paper_column));
    out.cells.push_back(line);
  }
}

}  // namespace

RenderedTable BuildTable(const TableSpec& spec, ResultsCache& results) {
  RenderedTable out;
  out.title = spec.title;
  out.note = spec.note;
  std::string error;
  const Json* doc = results.Get(spec.results, error);
  if (!doc) {
    out.unavailable = error;
    return out;
  }
  const Json* rows_json = ResolvePointer(*doc, spec, spec.rows, "rows", out.unavailable);
  if (!rows_json) return out;
  const Json* paper_json = nullptr;
  if (!spec.paper.empty()) {
    paper_json = ResolvePointer(*doc, spec, spec.paper, "paper values", out.unavailable);
    if (!paper_json) return out;
  }
  if (!rows_json->is_array() && !rows_json->is_object()) {
    out.unavailable = fmt::format("{} in {} is neither an array nor an object", spec.rows, spec.results);
    return out;
  }
  std::vector<Row> rows = ReadRows(spec, *rows_json);
  if (paper_json) {
    out.unavailable = AttachPaper(spec, *paper_json, rows);
    if (!out.unavailable.empty()) return out;
  }
  AssignLabels(spec, rows);
  out.unavailable = AssignKinds(spec, rows);
  if (!out.unavailable.empty()) return out;
  const bool kind_column = std::any_of(rows.begin(), rows.end(), [](const Row& r) { return r.kind.has_value(); });
  for (const auto& r : rows) out.fitted_rows += r.data && r.kind == ValueKind::kFitted ? 1 : 0;
  const std::vector<SubColumn> subs = LayoutColumns(spec, paper_json != nullptr, kind_column, out);
  FillCells(spec, rows, subs, kind_column, out);
  EvaluateTrends(spec, rows, out);
  return out;
}

namespace {

// An HTML comment must not contain "--"; only JSON strings can (numbers never do).
std::string CommentSafe(std::string s) {
  for (size_t pos = 0; (pos = s.find("--", pos)) != std::string::npos;) s.replace(pos + 1, 1, "\\u002d");
  return s;
}

}  // namespace

std::string TableMarkdown(const RenderedTable& t) {
  std::string md = fmt::format("### {}\n\n", t.title);
  Json head = Json::object();
  head["table"] = t.title;
  if (!t.unavailable.empty()) {
    md += fmt::format("*Not available: {}.*\n\n", t.unavailable);
    head["unavailable"] = t.unavailable;
    md += "<!-- spm-report-values\n" + CommentSafe(head.dump()) + "\n-->\n\n";
    return md;
  }
  std::vector<std::string> escaped;
  for (const auto& h : t.headers) escaped.push_back(Escape(h));
  md += "| " + fmt::format("{}", fmt::join(escaped, " | ")) + " |\n";
  md += "|:--";
  for (size_t c = 1; c < t.headers.size(); ++c) md += "|--:";
  md += "|\n";
  for (size_t r = 0; r < t.row_labels.size(); ++r) {
    md += "| " + Escape(t.row_labels[r]);
    for (const auto& cell : t.cells[r]) md += " | " + Escape(cell.text);
    md += " |\n";
  }
  md += "\n";
  if (!t.verdict.empty()) md += fmt::format("**Verdict:** {}\n\n", t.verdict);
  if (!t.note.empty()) md += t.note + "\n\n";
  head["columns"] = t.column_names;
  md += "<!-- spm-report-values (full precision, read by spm-report --check)\n" + CommentSafe(head.dump()) + "\n";
  for (size_t r = 0; r < t.row_labels.size(); ++r) {
    Json line = Json::array();
    line.push_back(t.row_labels[r]);
    for (const auto& cell : t.cells[r]) {
      if (cell.value) line.push_back(*cell.value);
      else line.push_back(nullptr);
    }
    md += CommentSafe(line.dump()) + "\n";
  }
  md += "-->\n\n";
  return md;
}

}  // namespace spm::report
