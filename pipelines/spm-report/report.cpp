// The run of spm-report: every study with a report.toml, its report, figures and the index.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <set>
#include <sstream>

#include "report.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/run_manifest.h"

namespace spm::report {

namespace fs = std::filesystem;

namespace {

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Note(const std::string& text) { std::fprintf(stderr, "spm-report: %s\n", text.c_str()); }

// A study has results when results/<study>/results.json or results/<study>/<run>/results.json exists.
bool HasResults(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_regular_file(dir / "results.json", ec)) return true;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_directory(ec) && fs::is_regular_file(e.path() / "results.json", ec)) return true;
  }
  return false;
}

// Every run folder of a study (results/<study> and results/<study>/<run>) must hold the files its
// results.json lists, unchanged (issue 16): a stale or missing file is bad input, named.
void VerifyStudyRuns(const fs::path& dir) {
  pipeline::VerifyRunFolder(dir.string());
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_directory(ec) && fs::is_regular_file(e.path() / "results.json", ec)) pipeline::VerifyRunFolder(e.path().string());
  }
}

std::string CommentSafe(std::string s) {
  for (size_t pos = 0; (pos = s.find("--", pos)) != std::string::npos;) s.replace(pos + 1, 1, "\\u002d");
  return s;
}

std::string VersionText(const Json& v) {
  if (!v.is_object()) return "unknown";
  return fmt::format("project {}, git `{}`", v.value("project", std::string("?")), v.value("git", std::string("?")));
}

// JSON indented by objects, with arrays of scalars or of short arrays on one line (poles stay readable).
void CompactJson(const Json& j, int indent, std::string& out) {
  auto flat = [](const Json& a) {
    for (const auto& e : a) {
      if (e.is_object()) return false;
      if (e.is_array()) {
        for (const auto& x : e) {
          if (x.is_structured()) return false;
        }
      }
    }
    return true;
  };
  const std::string pad(static_cast<size_t>(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    out += "{\n";
    size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
      out += pad + Json(it.key()).dump() + ": ";
      CompactJson(it.value(), indent + 2, out);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<size_t>(indent), ' ') + "}";
  } else if (j.is_array() && !j.empty() && !flat(j)) {
    out += "[\n";
    for (size_t i = 0; i < j.size(); ++i) {
      out += pad;
      CompactJson(j[i], indent + 2, out);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<size_t>(indent), ' ') + "]";
  } else {
    std::string s = j.dump();
    // ",": one space after each comma between elements for legibility.
    std::string spaced;
    bool in_string = false;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '"' && (i == 0 || s[i - 1] != '\\')) in_string = !in_string;
      spaced += s[i];
      if (!in_string && s[i] == ',') spaced += ' ';
    }
    out += spaced;
  }
}

std::string SettingsMarkdown(const ReportSpec& spec, ResultsCache& results) {
  std::string md = "## Settings\n\n";
  for (const auto& s : spec.settings) {
    std::string error;
    const Json* doc = results.Get(s.results, error);
    md += fmt::format("### results/{}/{}\n\n", spec.study, s.results);
    if (!doc) {
      md += fmt::format("*Not available: {}.*\n\n", error);
      continue;
    }
    md += fmt::format("- stage: `{}`\n", doc->value("stage", std::string("?")));
    md += fmt::format("- version: {}\n", VersionText(doc->contains("version") ? (*doc)["version"] : Json()));
    for (const auto& key : s.keys) {
      std::string value = "(absent)";
      try {
        const Json::json_pointer ptr(key);
        if (doc->contains(ptr)) value = doc->at(ptr).dump();
      } catch (const Json::exception&) {
        value = "(bad pointer)";
      }
      md += fmt::format("- `{}` = `{}`\n", key, value);
    }
    md += "\n";
    if (s.full_config && doc->contains("config")) {
      md += "<details><summary>Resolved config (results.json \"config\")</summary>\n\n```json\n";
      std::string text;
      CompactJson((*doc)["config"], 0, text);
      md += text + "\n```\n\n</details>\n\n";
    }
  }
  return md;
}

// The images of an `images` figure: each PNG a stage wrote under results/<study>/ is copied to
// reports/<study>/<name>_<k>.png (not with --check or --no-figures) and embedded on one line,
// so that they render side by side. A missing PNG is reported in place, not an error.
std::string ImagesMarkdown(const FigureSpec& f, const std::string& study, const fs::path& results_dir,
                           const RunOptions& options) {
  std::string md;
  for (size_t k = 0; k < f.images.size(); ++k) {
    const fs::path src = results_dir / f.images[k];
    const std::string file = f.images.size() == 1 ? f.name + ".png" : fmt::format("{}_{}.png", f.name, k + 1);
    const fs::path dst = fs::path(options.out_dir) / study / file;
    if (!options.check && options.figures && fs::exists(src)) {
      std::ifstream in(src, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      fs::create_directories(dst.parent_path());
      pipeline::WriteFileAtomically(dst.string(), bytes);
    }
    if (fs::exists(src) || fs::exists(dst)) {
      md += fmt::format("![{}]({}/{}) ", fs::path(f.images[k]).stem().string(), study, file);
    } else {
      md += fmt::format("*Image not available: {}.* ", src.string());
      Note(fmt::format("{}: figure {}: image not available: {}", study, f.name, src.string()));
    }
  }
  return md + "\n\n";
}

// The counts of one table in the list at the top of a report: "predictions 3 of 4 hold; checks
// 2 of 2 hold; 5 fitted values" (only the parts that are there).
std::string TableCountsText(const RenderedTable& t) {
  std::vector<std::string> parts;
  if (t.predictions_total > 0) parts.push_back(fmt::format("predictions {} of {} hold", t.predictions_hold, t.predictions_total));
  if (t.checks_total > 0) parts.push_back(fmt::format("checks {} of {} hold", t.checks_hold, t.checks_total));
  if (t.fitted_rows > 0) parts.push_back(fmt::format("{} fitted value{}", t.fitted_rows, t.fitted_rows == 1 ? "" : "s"));
  return parts.empty() ? "no trend rules" : fmt::format("{}", fmt::join(parts, "; "));
}

// A study's totals, written into the report's summary comment and read back for the index.
struct StudyCounts {
  int predictions_hold = 0, predictions_total = 0, checks_hold = 0, checks_total = 0, fitted = 0;
  void Add(const RenderedTable& t) {
    predictions_hold += t.predictions_hold;
    predictions_total += t.predictions_total;
    checks_hold += t.checks_hold;
    checks_total += t.checks_total;
    fitted += t.fitted_rows;
  }
  void ToJson(Json& j) const {
    j["predictions_hold"] = predictions_hold;
    j["predictions_total"] = predictions_total;
    j["checks_hold"] = checks_hold;
    j["checks_total"] = checks_total;
    j["fitted"] = fitted;
  }
  static StudyCounts FromJson(const Json& j) {
    return {j.value("predictions_hold", 0), j.value("predictions_total", 0), j.value("checks_hold", 0),
            j.value("checks_total", 0), j.value("fitted", 0)};
  }
};

// The results files a report reads (its tables' and settings' `results`), each with the git
// revision it was made from when that revision names a tree with uncommitted changes.
std::vector<std::pair<std::string, std::string>> DirtyResults(const ReportSpec& spec, const fs::path& results_dir) {
  std::set<std::string> files;
  for (const auto& t : spec.tables) files.insert(t.results);
  for (const auto& s : spec.settings) files.insert(s.results);
  ResultsCache cache(results_dir);
  std::vector<std::pair<std::string, std::string>> dirty;
  for (const auto& f : files) {
    std::string error;
    const Json* doc = cache.Get(f, error);
    if (!doc || !doc->contains("version") || !(*doc)["version"].is_object()) continue;
    const std::string git = (*doc)["version"].value("git", std::string());
    if (pipeline::IsDirtyRevision(git)) dirty.emplace_back((results_dir / f).string(), git);
  }
  return dirty;
}

// Committed reports must name a clean revision (issue 13, part 7): a report of results made from
// uncommitted changes, or by an spm-report built from them, is refused unless --allow-dirty, and
// then says so at its top. Returns the warning text for each study ("" when clean).
std::map<std::string, std::string> CheckCleanTree(const std::vector<ReportSpec>& specs, const RunOptions& options,
                                                  const std::function<bool(const ReportSpec&)>& selected) {
  std::map<std::string, std::string> warnings;
  const std::string own = pipeline::GitRevision();
  const bool own_dirty = pipeline::IsDirtyRevision(own);
  if (own_dirty && !options.allow_dirty) {
    throw InputError("spm-report runs from a tree with uncommitted changes to code or studies (commit first, "
                     "or --allow-dirty)", "the source tree's git status", own);
  }
  for (const auto& spec : specs) {
    if (!selected(spec)) continue;
    std::vector<std::string> items;
    if (own_dirty) items.push_back(fmt::format("spm-report itself (git `{}`)", own));
    for (const auto& [file, git] : DirtyResults(spec, fs::path(options.results_dir) / spec.study)) {
      if (!options.allow_dirty) {
        throw InputError("results made from a tree with uncommitted changes (commit, rerun the study: "
                         "make clean-results reproduce; or --allow-dirty)",
                         file + " version.git", git);
      }
      items.push_back(fmt::format("{} (git `{}`)", file, git));
    }
    if (!items.empty()) {
      warnings[spec.study] = fmt::format(
          "> **Warning: not a committed state.** Made with `--allow-dirty` from a tree with uncommitted changes: "
          "{}. Regenerate from a clean tree before committing this report.\n\n", fmt::join(items, "; "));
    }
  }
  return warnings;
}

struct StudyOutcome {
  std::string markdown;
  std::vector<RenderedTable> tables;
  int figures_drawn = 0;
};

StudyOutcome BuildStudy(const ReportSpec& spec, const RunOptions& options, const Gnuplot* gnuplot,
                        const std::string& warning = "") {
  StudyOutcome out;
  const fs::path results_dir = fs::path(options.results_dir) / spec.study;
  VerifyStudyRuns(results_dir);
  ResultsCache results(results_dir);
  for (const auto& t : spec.tables) {
    out.tables.push_back(BuildTable(t, results));
    if (!out.tables.back().unavailable.empty()) {
      Note(fmt::format("{}: table \"{}\" not available: {}", spec.study, t.title, out.tables.back().unavailable));
    }
  }
  if (!gnuplot) return out;  // --check: tables only

  std::string md = fmt::format("# {}\n\n", spec.title);
  md += fmt::format("<!-- Generated by spm-report from results/{0}/ and studies/{0}/report.toml; do not edit, "
                    "run `make reports`. -->\n\n", spec.study);
  md += warning;
  if (!spec.paper.empty()) md += fmt::format("**Paper:** {}\n\n", spec.paper);
  if (!spec.summary.empty()) md += spec.summary + "\n\n";
  StudyCounts counts;
  Json failing = Json::array();
  if (!out.tables.empty()) {
    md += "**Verdicts** (predictions: trends on predicted or derived values; checks: internal consistency; "
          "fitted values are calibration targets and never count as predictions)\n\n";
    for (const auto& t : out.tables) {
      counts.Add(t);
      const bool fails = t.predictions_hold < t.predictions_total || t.checks_hold < t.checks_total;
      if (fails || !t.unavailable.empty()) failing.push_back(t.title);
      md += fmt::format("- {}: {}\n", t.title, !t.unavailable.empty() ? "not available" : TableCountsText(t));
    }
    md += "\n## Tables\n\n";
    md += "Paper values are printed beside the computed ones; Δ = computed − paper, Δ % = 100 Δ / |paper|. "
          "The kind column says what each value is: predicted (by the method from a published model or inputs), "
          "fitted (a calibration target, with its key), derived (computed on a fitted surrogate, not itself "
          "fitted), assumed (a modelling choice), check (internal consistency).\n\n";
    for (const auto& t : out.tables) md += TableMarkdown(t);
  }
  if (!spec.figures.empty()) {
    md += "## Figures\n\n";
    for (const auto& f : spec.figures) {
      md += fmt::format("### {}\n\n", f.title.empty() ? f.name : f.title);
      if (!f.images.empty()) {
        md += ImagesMarkdown(f, spec.study, results_dir, options);
        ++out.figures_drawn;
        if (!f.caption.empty()) md += f.caption + "\n\n";
        continue;
      }
      const fs::path png = fs::path(options.out_dir) / spec.study / (f.name + ".png");
      FigureResult r;
      if (!options.figures) {
        r.ok = fs::exists(png);
        if (!r.ok) r.message = "figures disabled (--no-figures) and no earlier PNG";
      } else {
        r = DrawFigure(f, results_dir, png, *gnuplot);
      }
      if (r.ok) {
        ++out.figures_drawn;
        md += fmt::format("![{}]({}/{}.png)\n\n", f.title.empty() ? f.name : f.title, spec.study, f.name);
        if (!r.message.empty()) Note(fmt::format("{}: figure {}: {}", spec.study, f.name, r.message));
      } else {
        md += fmt::format("*Figure not drawn: {}.*\n\n", r.message);
        Note(fmt::format("{}: figure {} not drawn: {}", spec.study, f.name, r.message));
      }
      if (!f.caption.empty()) md += f.caption + "\n\n";
    }
  }
  md += SettingsMarkdown(spec, results);
  md += "## Version\n\n";
  md += fmt::format("Report generated by spm-report, {}.\n\n", VersionText(pipeline::VersionJson()));
  Json summary = Json::object();
  summary["study"] = spec.study;
  summary["title"] = spec.title;
  summary["paper"] = spec.paper;
  counts.ToJson(summary);
  summary["failing_tables"] = failing;
  summary["tables"] = static_cast<int>(out.tables.size());
  summary["figures"] = static_cast<int>(spec.figures.size());
  md += "<!-- spm-report-summary " + CommentSafe(summary.dump()) + " -->\n";
  out.markdown = md;
  return out;
}

// The summary comment of a written report, or null.
Json ReadSummary(const fs::path& md_path) {
  const std::string text = ReadText(md_path);
  const std::string tag = "<!-- spm-report-summary ";
  const auto pos = text.rfind(tag);
  if (pos == std::string::npos) return nullptr;
  const auto end = text.find(" -->", pos);
  if (end == std::string::npos) return nullptr;
  try {
    return Json::parse(text.substr(pos + tag.size(), end - pos - tag.size()));
  } catch (const Json::exception&) {
    return nullptr;
  }
}

std::string IndexMarkdown(const std::vector<ReportSpec>& specs, const fs::path& out_dir) {
  std::string md = "# Reports\n\n";
  md += "<!-- Generated by spm-report; do not edit, run `make reports`. -->\n\n";
  md += "One report per study: the tables it mirrors beside the paper's values with the deviations, the "
        "trend verdicts, the figures, the settings and the version. `make check-reports` regenerates the "
        "tables from `results/` and compares every number with these files (1e-9 relative).\n\n";
  md += "Predictions are trends on values the method computed from published models or inputs, or on a "
        "calibrated surrogate's values that were not fitted (held out); checks are internal consistency "
        "checks; fitted values are the calibration targets of a surrogate and are never counted as "
        "predictions that hold.\n\n";
  md += "| study | report | paper | predictions hold | checks hold | fitted values | tables not holding |\n"
        "|:--|:--|:--|--:|--:|--:|:--|\n";
  auto of = [](int hold, int total) { return total ? fmt::format("{} of {}", hold, total) : std::string("—"); };
  for (const auto& s : specs) {
    const fs::path md_path = out_dir / (s.study + ".md");
    const Json summary = fs::exists(md_path) ? ReadSummary(md_path) : Json();
    if (summary.is_null()) {
      md += fmt::format("| {} | not generated (no results: `make study-{}`) | {} | — | — | — | — |\n", s.study, s.study,
                        s.paper);
      continue;
    }
    std::vector<std::string> failing;
    for (const auto& f : summary["failing_tables"]) failing.push_back(f.get<std::string>());
    const StudyCounts c = StudyCounts::FromJson(summary);
    md += fmt::format("| {} | [{}]({}.md) | {} | {} | {} | {} | {} |\n", s.study, summary.value("title", s.study),
                      s.study, summary.value("paper", std::string()), of(c.predictions_hold, c.predictions_total),
                      of(c.checks_hold, c.checks_total), c.fitted ? std::to_string(c.fitted) : std::string("—"),
                      failing.empty() ? std::string("—") : fmt::format("{}", fmt::join(failing, "; ")));
  }
  return md + "\n";
}

}  // namespace

void RunReports(const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!fs::is_directory(options.studies_dir, ec)) {
    throw InputError("no studies folder", "--studies " + options.studies_dir, "not a directory");
  }
  // Studies with a report spec, sorted by name.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(options.studies_dir, ec)) {
    if (e.is_directory(ec) && fs::is_regular_file(e.path() / "report.toml", ec)) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  for (const auto& o : options.only) {
    if (std::find(names.begin(), names.end(), o) == names.end()) {
      throw InputError("no such study with a report.toml", "--study", o);
    }
  }
  // Every spec first: a malformed one stops the run before anything is written.
  std::vector<ReportSpec> specs;
  for (const auto& n : names) {
    specs.push_back(LoadReportSpec((fs::path(options.studies_dir) / n / "report.toml").string(), n));
  }
  auto selected = [&](const ReportSpec& s) {
    return options.only.empty() || std::find(options.only.begin(), options.only.end(), s.study) != options.only.end();
  };

  if (options.check) {
    std::vector<std::string> diffs;
    int checked = 0;
    for (const auto& spec : specs) {
      if (!selected(spec)) continue;
      const fs::path results_dir = fs::path(options.results_dir) / spec.study;
      const fs::path md_path = fs::path(options.out_dir) / (spec.study + ".md");
      const std::string report = md_path.string();
      if (!HasResults(results_dir)) {
        diffs.push_back(fmt::format("{}: cannot check, no results in {} (run make study-{})", report,
                                    results_dir.string(), spec.study));
        continue;
      }
      if (!fs::is_regular_file(md_path, ec)) {
        diffs.push_back(fmt::format("{}: no committed report (run make reports)", report));
        continue;
      }
      const auto outcome = BuildStudy(spec, options, nullptr);
      const auto committed = ParseReportTables(ReadText(md_path));
      for (const auto& d : CompareTables(outcome.tables, committed)) diffs.push_back(d.Text(report));
      ++checked;
      if (!options.quiet) Note(fmt::format("check {}: {} tables", spec.study, outcome.tables.size()));
    }
    for (const auto& d : diffs) Note("check: " + d);
    if (!diffs.empty()) {
      throw NumericalError("committed reports differ from the results (make reports, then review and commit)",
                           diffs.front(), fmt::format("{} difference{}", diffs.size(), diffs.size() == 1 ? "" : "s"));
    }
    if (!options.quiet) Note(fmt::format("check: the committed reports match ({} stud{} checked)", checked, checked == 1 ? "y" : "ies"));
    return;
  }

  const auto warnings = CheckCleanTree(specs, options, selected);
  const Gnuplot gnuplot = options.figures ? DetectGnuplot(options.gnuplot) : Gnuplot{options.gnuplot, false, "", "figures disabled"};
  if (options.figures && !gnuplot.available) Note("figures not drawn: " + gnuplot.message);
  fs::create_directories(options.out_dir, ec);
  if (!fs::is_directory(options.out_dir, ec)) throw InputError("cannot create output directory", "--out " + options.out_dir, ec.message());
  for (const auto& spec : specs) {
    if (!selected(spec)) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path results_dir = fs::path(options.results_dir) / spec.study;
    if (!HasResults(results_dir)) {
      Note(fmt::format("{}: no results in {} (run make study-{}); report not regenerated", spec.study,
                       results_dir.string(), spec.study));
      continue;
    }
    const auto warning = warnings.find(spec.study);
    const auto outcome = BuildStudy(spec, options, &gnuplot, warning == warnings.end() ? "" : warning->second);
    const fs::path md_path = fs::path(options.out_dir) / (spec.study + ".md");
    pipeline::WriteFileAtomically(md_path.string(), outcome.markdown);
    if (!options.quiet) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      Note(fmt::format("{}: {} table{}, {} of {} figure{} -> {} ({:.2f} s)", spec.study, outcome.tables.size(),
                       outcome.tables.size() == 1 ? "" : "s", outcome.figures_drawn, spec.figures.size(),
                       spec.figures.size() == 1 ? "" : "s", md_path.string(), s));
    }
  }
  pipeline::WriteFileAtomically((fs::path(options.out_dir) / "index.md").string(), IndexMarkdown(specs, options.out_dir));
  if (!options.quiet) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    Note(fmt::format("index -> {} ({:.2f} s)", (fs::path(options.out_dir) / "index.md").string(), s));
  }
}

}  // namespace spm::report
