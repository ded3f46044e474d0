// spm-report (pipelines/spm-report/README.md): tables beside the paper's values with deviations
// and trend verdicts, --check against a committed report, figures via gnuplot, bad input.
// A fixture study is written into a temporary folder; the expected cells are computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>

#include "run_command.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// Computed values differ from the paper's by amounts chosen to give round deviations.
const char* kResultsJson = R"({
  "stage": "fixture",
  "config": {"paper": {
    "table_1": {"optimal_inverse": {"delta_max_ratio": 1.0, "e_max_pct": 2.0},
                "preview_4ms": {"delta_max_ratio": 2.0, "e_max_pct": 1.0},
                "preview_0.26ms": {"delta_max_ratio": 4.0, "e_max_pct": 0.5}},
    "poles": [[-1.0, 2.0], [-1.0, -2.0], [-3.0, 0.0]]}},
  "version": {"project": "0.1.0", "git": "fixture"},
  "table_1": [{"method": "optimal_inverse", "kind": "predicted", "delta_max_ratio": 1.1, "e_max_pct": 2.0},
              {"method": "preview_4ms", "kind": "derived", "delta_max_ratio": 2.5, "e_max_pct": 0.9},
              {"method": "preview_0.26ms", "kind": "predicted", "delta_max_ratio": 2.2, "e_max_pct": 0.5}],
  "poles": [[-3.0, 0.0], [-1.0, -2.0], [-1.0, 2.000001]],
  "calibration": [{"fact": "gain", "kind": "fitted", "fitted_key": "calibration.targets.gain", "achieved": 10.05},
                  {"fact": "round_trip", "kind": "check", "achieved": 1e-12},
                  {"fact": "spring", "kind": "assumed", "achieved": 3.0}],
  "calibration_targets": {"gain": 10.0}
}
)";

const char* kReportToml = R"toml([report]
title = "Fixture study"
paper = "A. Author, Some Paper, 2004"
summary = "A fixture."

[[table]]
title = "Table 1: preview"
rows = "/table_1"
key = "method"
key_header = "method"
paper = "/config/paper/table_1"
columns = [
  { field = "delta_max_ratio", header = "ratio" },
  { field = "e_max_pct", header = "e_max (%)", format = "%.2f" },
]
trends = [
  { field = "delta_max_ratio", order = ["optimal_inverse", "preview_4ms", "preview_0.26ms"], relation = "increasing" },
  { field = "e_max_pct", order = ["optimal_inverse", "preview_4ms", "preview_0.26ms"], relation = "decreasing" },
  { field = "e_max_pct", row = "preview_4ms", relation = "within", target = 1.0, tolerance = 0.2 },
  { field = "delta_max_ratio", row = "optimal_inverse", relation = "less", target = 3.0 },
]

[[table]]
title = "Poles"
rows = "/poles"
paper = "/config/paper/poles"
match = "nearest"
label_prefix = "p"
kind = "predicted"
columns = [
  { field = "re", header = "Re (rad/ms)" },
  { field = "im", header = "Im (rad/ms)" },
]
trends = [
  { field = "value", relation = "within", paper = true, tolerance_rel = 1e-5 },
  { field = "value", relation = "within", paper = true, tolerance_rel = 1e-9 },
]

[[table]]
title = "Calibration"
rows = "/calibration"
key = "fact"
paper = "/calibration_targets"
columns = [ { field = "achieved", header = "achieved", deviation = "none" } ]
trends = [
  { field = "achieved", row = "gain", relation = "within", target = 10.0, tolerance_rel = 0.01 },
  { field = "achieved", row = "round_trip", relation = "less", target = 1e-9 },
  { field = "achieved", row = "spring", relation = "greater", target = 1.0 },
]

[[figure]]
name = "step"
title = "Step response"
csv = "step.csv"
xlabel = "time (ms)"
ylabel = "position (um)"
[[figure.series]]
x = "t_ms"
y = "y_um"
title = "computed"
[[figure.series]]
x = "t_ms"
y = "r_um"
title = "reference"
style = "points"
)toml";

class SpmReport : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = FreshTempDir(std::string("report_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    WriteText(root_ / "studies/fixture/report.toml", kReportToml);
    WriteText(root_ / "results/fixture/results.json", kResultsJson);
    std::string csv = "t_ms,y_um,r_um\n";
    for (int i = 0; i <= 50; ++i) {
      const double t = 0.1 * i;
      csv += std::to_string(t) + "," + std::to_string(1.0 - std::exp(-t)) + ",1\n";
    }
    WriteText(root_ / "results/fixture/step.csv", csv);
  }
  CommandResult Report(const std::string& extra = "") {
    // --allow-dirty: these tests are about the tables, in whatever state the developer's tree is
    // (ResultsOfADirtyTreeAreRefusedUnlessAllowedAndThenMarked runs without it).
    return RunCommand(StageBinary("spm-report") + " --allow-dirty --results " + (root_ / "results").string() +
                          " --studies " + (root_ / "studies").string() + " --out " + (root_ / "reports").string() +
                          " " + extra,
                      root_);
  }
  std::string Markdown() { return ReadText(root_ / "reports/fixture.md"); }
  fs::path root_;
};

TEST_F(SpmReport, TheReportPrintsEachRowBesideThePaperWithDeviationsAndAVerdict) {
  const auto r = Report("--no-figures");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = Markdown();
  // Headers: value, paper, Δ, Δ % per column.
  EXPECT_NE(md.find("| method | kind | ratio | paper | Δ | Δ % | e_max (%) | paper | Δ | Δ % |"), std::string::npos) << md;
  // By hand: 1.1 - 1 = 0.1 (10 %); 2.5 - 2 = 0.5 (25 %); 2.2 - 4 = -1.8 (-45 %);
  // e_max: 2 - 2 = 0; 0.9 - 1 = -0.1 (-10 %); 0.5 - 0.5 = 0.
  EXPECT_NE(md.find("| optimal_inverse | predicted | 1.1 | 1 | 0.1 | 10 | 2.00 | 2.00 | 0 | 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| preview_4ms | derived | 2.5 | 2 | 0.5 | 25 | 0.90 | 1.00 | -0.1 | -10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| preview_0.26ms | predicted | 2.2 | 4 | -1.8 | -45 | 0.50 | 0.50 | 0 | 0 |"), std::string::npos) << md;
  // 1.1 < 2.5 but 2.5 > 2.2: the increasing trend fails, the other three hold; all four are on
  // predicted and derived rows, so all four are predictions.
  EXPECT_NE(md.find("**Verdict:** predictions: 3 of 4 hold: ✗ delta_max_ratio increasing over optimal_inverse < "
                    "preview_4ms < preview_0.26ms (fails: values 1.1, 2.5, 2.2); ✓ e_max_pct decreasing"),
            std::string::npos)
      << md;
  // Poles paired with the nearest paper pole: p1 = -3 (Im paper 0: no Δ %), p3 has Im 2.000001 vs 2:
  // Δ = 1e-6, Δ % = 100 * 1e-6 / 2 = 5e-5; within 1e-5 relative, not within 1e-9.
  // The poles take the table's kind (value rows carry none of their own).
  EXPECT_NE(md.find("| p1 | predicted | -3 | -3 | 0 | 0 | 0 | 0 | 0 | — |"), std::string::npos) << md;
  EXPECT_NE(md.find("| p3 | predicted | -1 | -1 | 0 | 0 | 2 | 2 | 1e-06 | 5e-05 |"), std::string::npos) << md;
  EXPECT_NE(md.find("**Verdict:** predictions: 1 of 2 hold: ✓ every value within 1e-05 relative of the paper; ✗ "
                    "every value within 1e-09 relative of the paper (fails: p3:"),
            std::string::npos)
      << md;
  // A fitted value says how close it was fitted (|10.05 - 10| / 10 = 0.5 %) and to which key; its
  // trend is not counted, the check is counted apart, the assumption not at all.
  EXPECT_NE(md.find("| gain | fitted to 0.5 % (calibration.targets.gain) | 10.05 | 10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| round_trip | check | 1e-12 | — |"), std::string::npos) << md;
  EXPECT_NE(md.find("**Verdict:** checks: 1 of 1 hold: ✓ achieved of round_trip < 1e-09. fitted, not counted: ◦ "
                    "achieved of gain within 0.01 relative of 10 (met by the fit). assumed, not counted: ◦ achieved "
                    "of spring > 1\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- Calibration: checks 1 of 1 hold; 1 fitted value\n"), std::string::npos) << md;
  // Settings and version.
  EXPECT_NE(md.find("- version: project 0.1.0, git `fixture`"), std::string::npos) << md;
  const std::string index = ReadText(root_ / "reports/index.md");
  EXPECT_NE(index.find("| fixture | [Fixture study](fixture.md) | A. Author, Some Paper, 2004 | 4 of 6 | 1 of 1 | 1 | "
                       "Table 1: preview; Poles |"),
            std::string::npos)
      << index;
}

TEST_F(SpmReport, ARowOfNoKindOrOfAnUnknownKindInATableWithPaperValuesMakesTheTableUnavailable) {
  std::string j = kResultsJson;
  const std::string kind = "\"kind\": \"derived\", ";
  j.erase(j.find(kind), kind.size());
  WriteText(root_ / "results/fixture/results.json", j);
  auto r = Report("--no-figures");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(Markdown().find("*Not available: row preview_4ms has no kind"), std::string::npos) << Markdown();
  std::string k = kResultsJson;
  k.replace(k.find("\"derived\""), std::string("\"derived\"").size(), "\"reproduced\"");
  WriteText(root_ / "results/fixture/results.json", k);
  r = Report("--no-figures");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(Markdown().find("*Not available: row preview_4ms has kind \"reproduced\" (expected predicted, fitted, "
                            "derived, assumed or check)"),
            std::string::npos)
      << Markdown();
}

// Committed reports name a clean revision: results made from uncommitted changes are refused
// (exit 2, one line naming the file and the revision, nothing written) unless --allow-dirty, and
// then the report says so at its top.
TEST_F(SpmReport, ResultsOfADirtyTreeAreRefusedUnlessAllowedAndThenMarked) {
  std::string j = kResultsJson;
  j.replace(j.find("\"git\": \"fixture\""), std::string("\"git\": \"fixture\"").size(), "\"git\": \"abc123-dirty\"");
  WriteText(root_ / "results/fixture/results.json", j);
  const auto refused = RunCommand(StageBinary("spm-report") + " --no-figures --results " + (root_ / "results").string() +
                                      " --studies " + (root_ / "studies").string() + " --out " +
                                      (root_ / "reports").string(),
                                  root_);
  ExpectStageError(refused, "spm-report", 2, "uncommitted changes", root_ / "reports");
  const auto allowed = Report("--no-figures");
  ASSERT_EQ(allowed.exit_code, 0) << allowed.err;
  const std::string md = Markdown();
  EXPECT_NE(md.find("> **Warning: not a committed state.**"), std::string::npos) << md;
  EXPECT_NE(md.find("results.json (git `abc123-dirty`)"), std::string::npos) << md;
}

TEST_F(SpmReport, RerunsWriteIdenticalMarkdown) {
  ASSERT_EQ(Report("--no-figures").exit_code, 0);
  const std::string first = Markdown();
  ASSERT_EQ(Report("--no-figures").exit_code, 0);
  EXPECT_EQ(Markdown(), first);
}

TEST_F(SpmReport, CheckPassesOnAnUnchangedReportAndWritesNothing) {
  ASSERT_EQ(Report("--no-figures").exit_code, 0);
  const auto before = fs::last_write_time(root_ / "reports/fixture.md");
  const auto r = Report("--check");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(fs::last_write_time(root_ / "reports/fixture.md"), before);
}

TEST_F(SpmReport, CheckFailsOnAModifiedPrintedNumberNamingTableRowColumnAndBothValues) {
  ASSERT_EQ(Report("--no-figures").exit_code, 0);
  std::string md = Markdown();
  const std::string row = "| preview_4ms | derived | 2.5 |";
  ASSERT_NE(md.find(row), std::string::npos);
  md.replace(md.find(row), row.size(), "| preview_4ms | derived | 2.6 |");
  WriteText(root_ / "reports/fixture.md", md);
  const auto r = Report("--check --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("fixture.md, table \"Table 1: preview\", row \"preview_4ms\", column \"ratio\": committed "
                       "2.6, regenerated 2.5"),
            std::string::npos)
      << r.err;
  ASSERT_FALSE(r.ErrLines().empty());
  EXPECT_EQ(r.ErrLines().back().rfind("spm-report: error: committed reports differ from the results", 0), 0u) << r.err;
}

TEST_F(SpmReport, CheckComparesFullPrecisionToOneBillionth) {
  ASSERT_EQ(Report("--no-figures").exit_code, 0);
  const std::string original = kResultsJson;
  auto with_ratio = [&](const std::string& value) {
    std::string j = original;
    j.replace(j.find("\"delta_max_ratio\": 2.5"), std::string("\"delta_max_ratio\": 2.5").size(),
              "\"delta_max_ratio\": " + value);
    WriteText(root_ / "results/fixture/results.json", j);
  };
  // 2.5 (1 + 4e-8): still "2.5" at %.6g, but beyond 1e-9 relative.
  with_ratio("2.5000001");
  const auto changed = Report("--check --quiet");
  EXPECT_EQ(changed.exit_code, 1) << changed.err;
  EXPECT_NE(changed.err.find("row \"preview_4ms\", column \"ratio (full precision)\": committed 2.5, regenerated "
                             "2.5000000999999998"),
            std::string::npos)
      << changed.err;
  // 2.5 (1 + 4e-13): within 1e-9 relative.
  with_ratio("2.500000000001");
  const auto close = Report("--check --quiet");
  EXPECT_EQ(close.exit_code, 0) << close.err;
}

TEST_F(SpmReport, AStudyWithoutResultsGetsAMessageAndNoCrash) {
  fs::remove_all(root_ / "results/fixture");
  const auto r = Report();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("spm-report: fixture: no results in"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(root_ / "reports/fixture.md"));
  EXPECT_NE(ReadText(root_ / "reports/index.md").find("| fixture | not generated (no results"), std::string::npos);
  // --check cannot check it: exit 1 with the reason.
  const auto c = Report("--check");
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_NE(c.err.find("cannot check, no results"), std::string::npos) << c.err;
}

TEST_F(SpmReport, AMissingResultsEntryIsReportedInPlace) {
  std::string toml = kReportToml;
  toml.replace(toml.find("rows = \"/poles\""), std::string("rows = \"/poles\"").size(), "rows = \"/polez\"");
  WriteText(root_ / "studies/fixture/report.toml", toml);
  const auto r = Report("--no-figures");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(Markdown().find("*Not available: results.json has no /polez (rows).*"), std::string::npos) << Markdown();
  EXPECT_NE(r.err.find("table \"Poles\" not available"), std::string::npos) << r.err;
}

TEST_F(SpmReport, AMalformedReportTomlExitsTwoWithOneLineAndWritesNothing) {
  WriteText(root_ / "studies/fixture/report.toml", "[report]\ntitle = \"x\"\n[[table]\n");
  const auto r = Report();
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_TRUE(std::regex_match(r.ErrLines()[0],
                               std::regex(R"(^spm-report: error: malformed TOML \(.+\), .+/report\.toml line 3, column \d+$)")))
      << r.err;
  EXPECT_FALSE(fs::exists(root_ / "reports"));
}

TEST_F(SpmReport, AnUnknownKeyOrBadValueInTheSpecExitsTwoNamingItsLine) {
  std::string toml = kReportToml;
  toml.replace(toml.find("match = \"nearest\""), std::string("match = \"nearest\"").size(), "match = \"closest\"");
  WriteText(root_ / "studies/fixture/report.toml", toml);
  auto r = Report();
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_TRUE(std::regex_match(r.ErrLines()[0], std::regex(R"(^spm-report: error: unknown value, expected index or nearest, .+/report\.toml line \d+, table\[2\]\.match, closest$)")))
      << r.err;

  WriteText(root_ / "studies/fixture/report.toml", std::string(kReportToml) + "[[settings]]\nkeyz = []\n");
  r = Report();
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_NE(r.ErrLines()[0].find("error: unknown key, "), std::string::npos) << r.err;
  EXPECT_NE(r.ErrLines()[0].find("settings[1].keyz"), std::string::npos) << r.err;
}

bool GnuplotAvailable() { return std::system("gnuplot -e 'set terminal' >/dev/null 2>&1") == 0; }

TEST_F(SpmReport, AFigureIsAValidPngEmbeddedInTheReport) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  const auto r = Report();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto png = root_ / "reports/fixture/step.png";
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 1024u);
  const std::string bytes = ReadText(png);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_NE(Markdown().find("![Step response](fixture/step.png)"), std::string::npos);
  // No temporary files left next to it.
  for (const auto& e : fs::directory_iterator(root_ / "reports/fixture")) EXPECT_EQ(e.path().filename(), "step.png");
}

TEST_F(SpmReport, AnImagesFigureCopiesTheStagesPngsAndReportsAMissingOneInPlace) {
  // A stage's image (any bytes: spm-report copies, it does not decode) and one that is missing.
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + "fixture image bytes";
  WriteText(root_ / "results/fixture/image/a.png", png);
  std::ofstream(root_ / "studies/fixture/report.toml", std::ios::app)
      << "\n[[figure]]\nname = \"images\"\ntitle = \"Stage images\"\n"
         "images = [\"image/a.png\", \"image/missing.png\"]\ncaption = \"Two images.\"\n";
  const auto r = Report("--quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadText(root_ / "reports/fixture/images_1.png"), png);  // copied byte for byte
  EXPECT_FALSE(fs::exists(root_ / "reports/fixture/images_2.png"));
  const std::string md = Markdown();
  EXPECT_NE(md.find("![a](fixture/images_1.png)"), std::string::npos) << md;
  EXPECT_NE(md.find("*Image not available: "), std::string::npos) << md;
  EXPECT_NE(r.err.find("image not available"), std::string::npos) << r.err;
  // --check neither copies nor fails on images.
  fs::remove(root_ / "reports/fixture/images_1.png");
  WriteText(root_ / "results/fixture/image/missing.png", png);
  EXPECT_EQ(Report("--check --quiet").exit_code, 0);
  EXPECT_FALSE(fs::exists(root_ / "reports/fixture/images_1.png"));
}

TEST_F(SpmReport, AnImagesPathOutsideTheResultsIsBadInput) {
  std::ofstream(root_ / "studies/fixture/report.toml", std::ios::app)
      << "\n[[figure]]\nname = \"images\"\nimages = [\"../secret.png\"]\n";
  const auto r = Report("--quiet");
  ExpectStageError(r, "spm-report", 2, "images are .png paths inside results/<study>/", root_ / "reports");
}

TEST_F(SpmReport, WithoutGnuplotTheReportSaysSoAndStillHasItsTables) {
  const auto r = Report("--gnuplot /nonexistent/gnuplot");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string md = Markdown();
  EXPECT_NE(md.find("*Figure not drawn: gnuplot not found or not working"), std::string::npos) << md;
  EXPECT_NE(md.find("| preview_4ms | derived | 2.5 |"), std::string::npos);
  EXPECT_FALSE(fs::exists(root_ / "reports/fixture/step.png"));
}

TEST_F(SpmReport, AFigureWithAMissingCsvColumnIsReportedNotDrawn) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  std::string toml = kReportToml;
  toml.replace(toml.find("y = \"r_um\""), std::string("y = \"r_um\"").size(), "y = \"ref_um\"");
  WriteText(root_ / "studies/fixture/report.toml", toml);
  const auto r = Report();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(Markdown().find("*Figure not drawn: step.csv has no column ref_um.*"), std::string::npos) << Markdown();
}

// The committed report of the smoke study (reports/stm_model.md) matches a fresh run of it:
// what `make check-reports` does for every study, here for the fast one.
TEST_F(SpmReport, TheCommittedSmokeStudyReportMatchesAFreshRun) {
  const auto results = root_ / "results";
  const auto run = RunCommand(StageBinary("spm-preview") + " model --config " + SPM_SOURCE_DIR +
                                  "/studies/stm_model/model.toml --out " + (results / "stm_model").string() + " --quiet",
                              root_);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto r = RunCommand(StageBinary("spm-report") + " --check --results " + results.string() + " --studies " +
                                SPM_SOURCE_DIR + "/studies --out " + SPM_SOURCE_DIR + "/reports --study stm_model",
                            root_);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace spm::test
