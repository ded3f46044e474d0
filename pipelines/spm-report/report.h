#pragma once
// spm-report: Markdown reports and figures from the results of the studies (README.md).
// tables.cpp builds the mirrored tables (paper values, deviations, trends), check.cpp compares
// them with a committed report, figures.cpp draws the figures with gnuplot, report.cpp runs the
// whole thing per study and writes the index.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "spec.h"

namespace spm::report {

using Json = nlohmann::ordered_json;

/// Relative tolerance of `--check` (the issue: "beyond 1e-9 relative").
inline constexpr double kCheckRelTol = 1e-9;

/// results.json files of one study, parsed once. A file that is missing or malformed has an
/// error text instead of a value.
class ResultsCache {
 public:
  explicit ResultsCache(std::filesystem::path dir) : dir_(std::move(dir)) {}
  /// The parsed file `rel` (relative to the study's results folder), or nullptr with `error` set.
  const Json* Get(const std::string& rel, std::string& error);
  const std::filesystem::path& Dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::map<std::string, std::pair<Json, std::string>> files_;
};

/// One cell of a rendered table: the printed text and, for numbers, the full-precision value
/// and the magnitude its --check tolerance is relative to (besides the value itself: |z| for
/// the parts of a complex number, the computed value for a deviation).
struct Cell {
  std::string text;
  std::optional<double> value;
  double scale = 0.0;
};

/// A table as it appears in the report.
struct RenderedTable {
  std::string title;
  std::vector<std::string> headers;       ///< printed headers, [0] = label column
  std::vector<std::string> column_names;  ///< unique names (messages, --check), [0] = label column
  std::vector<std::string> row_labels;
  std::vector<std::vector<Cell>> cells;   ///< [row][column - 1]
  std::string verdict;                    ///< "predictions: N of M hold: ...; checks: ...; fitted ..." or "" without trends
  /// Trends on predicted or derived rows only (README "Kinds"): what the verdicts count.
  int predictions_hold = 0;
  int predictions_total = 0;
  /// Trends on consistency checks (rows of kind check).
  int checks_hold = 0;
  int checks_total = 0;
  /// Rows of kind fitted (calibration targets): shown, never counted as a prediction.
  int fitted_rows = 0;
  std::string note;
  std::string unavailable;                ///< non-empty: why the table could not be built
};

/// Builds a table from the study's results (never throws for missing or mismatched results:
/// `unavailable` says what is missing).
RenderedTable BuildTable(const TableSpec& spec, ResultsCache& results);

/// printf-formats `x` with a validated conversion (IsNumberFormat); "-0" becomes "0".
std::string FormatNumber(const std::string& format, double x);

/// Markdown of a table: heading, pipe table, verdict, note, and the hidden full-precision values
/// (an HTML comment "spm-report-values" that --check reads).
std::string TableMarkdown(const RenderedTable& table);

/// A table read back from a report's Markdown.
struct ParsedTable {
  std::vector<std::string> headers;
  std::vector<std::string> row_labels;
  std::vector<std::vector<std::string>> cells;           ///< [row][column - 1], printed text
  std::vector<std::vector<std::optional<double>>> full;  ///< hidden full-precision values (may be empty)
  bool unavailable = false;
};

/// The tables of a report (keyed by title) parsed from its Markdown.
std::map<std::string, ParsedTable> ParseReportTables(const std::string& markdown);

/// One difference found by --check.
struct Difference {
  std::string table, row, column, committed, regenerated;
  std::string Text(const std::string& report) const;
};

/// Compares the regenerated tables with the committed ones: every number, printed and hidden,
/// to kCheckRelTol relative (of the larger magnitude or the cell's scale); labels, headers and
/// non-numeric cells exactly.
std::vector<Difference> CompareTables(const std::vector<RenderedTable>& regenerated,
                                      const std::map<std::string, ParsedTable>& committed);

/// gnuplot as found on this machine.
struct Gnuplot {
  std::string command;    ///< shell command (default "gnuplot")
  bool available = false;
  std::string terminal;   ///< "pngcairo" or "png"
  std::string message;    ///< why it is not available
};

/// Runs `<command> -e "set terminal"` once: pngcairo when listed, else png, else not available.
Gnuplot DetectGnuplot(const std::string& command);

/// Result of drawing one figure.
struct FigureResult {
  bool ok = false;
  std::string message;    ///< why not drawn, or gnuplot's warnings
};

/// Draws `spec` from the CSVs in `results_dir` into `png_path` (atomically: temp name + rename).
FigureResult DrawFigure(const FigureSpec& spec, const std::filesystem::path& results_dir,
                        const std::filesystem::path& png_path, const Gnuplot& gnuplot);

/// The gnuplot script of a figure (for tests and --help of the format); `output` is the PNG.
std::string GnuplotScript(const FigureSpec& spec, const std::filesystem::path& results_dir,
                          const std::string& output, const std::string& terminal);

/// Options of one spm-report run (main.cpp).
struct RunOptions {
  std::string results_dir = "results";
  std::string studies_dir = "studies";
  std::string out_dir = "reports";
  std::vector<std::string> only;          ///< --study NAME (repeatable), empty = all
  bool check = false;
  bool quiet = false;
  bool figures = true;                    ///< false with --no-figures
  /// Write reports from results (or by an spm-report) of a tree with uncommitted changes, with a
  /// warning at the top of each report; without it such a run is refused (exit 2).
  bool allow_dirty = false;
  std::string gnuplot = "gnuplot";
};

/// Runs spm-report: returns normally on success, throws InputError for bad input (exit 2) and
/// NumericalError when --check finds a difference or cannot check a study (exit 1).
void RunReports(const RunOptions& options);

}  // namespace spm::report
