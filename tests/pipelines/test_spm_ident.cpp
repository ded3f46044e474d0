// spm-ident end to end: the real measured FRF (CSV and .mat give the same model) and the bad
// inputs the issue lists (exit 2, one line naming file/row/field and value, nothing written).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "run_command.h"

namespace spm::test {
namespace {

const std::string kRealToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_z_frf/ident.toml";
const std::string kRealCsv = std::string(SPM_SHARED_DIR) + "/data/real/afm_z_axis_frf_long.csv";
const std::string kRealMat = std::string(SPM_SHARED_DIR) + "/data/real/afm_z_axis_frf_long.mat";
const std::regex kErrorLine(R"(^spm-ident: error: .+, .+, .*$)");

class SpmIdent : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("ident_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  CommandResult Run(const std::string& args) {
    return RunCommand(StageBinary("spm-ident") + " --config " + kRealToml + " --quiet " + args, scratch_);
  }
  /// Writes a CSV FRF fixture: the first `rows` lines of the real data with `edit` applied.
  std::string WriteCsv(const std::string& name, const std::string& text) {
    const auto path = scratch_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  /// Asserts the bad-input contract: exit 2, one line of the conventions' form containing
  /// `needle`, and no output directory.
  void ExpectBadInput(const CommandResult& r, const std::string& needle) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
    EXPECT_TRUE(std::regex_match(r.ErrLines()[0], kErrorLine)) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(scratch_ / "out"));
  }
  std::string Out() const { return " --out " + (scratch_ / "out").string(); }
  std::filesystem::path scratch_;
};

constexpr char kHeader[] = "freq_hz,re,im,coherence\n";
constexpr char kRows[] =
    "10,-3.08,0.12,0.99\n20,-3.05,0.17,0.99\n40,-3.0,0.3,0.99\n80,-2.9,0.5,0.99\n";

TEST_F(SpmIdent, TheRealCsvAndMatFilesGiveTheSameModel) {
  const auto a = RunCommand(StageBinary("spm-ident") + " --config " + kRealToml + " --quiet --set frf.file=" +
                                kRealCsv + " --out " + (scratch_ / "csv").string(), scratch_);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = RunCommand(StageBinary("spm-ident") + " --config " + kRealToml + " --quiet --set frf.file=" +
                                kRealMat + " --out " + (scratch_ / "mat").string(), scratch_);
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto ja = nlohmann::json::parse(ReadText(scratch_ / "csv" / "results.json"));
  const auto jb = nlohmann::json::parse(ReadText(scratch_ / "mat" / "results.json"));
  // The CSV prints 12 significant digits of the .mat doubles, so both runs see the same data to
  // ~1e-12. The refinement is a nonlinear fit whose closely spaced modes (three near 1.7-1.8 kHz)
  // are ill-determined: a 1e-12 change of the data moves them by ~1e-4 relative, while the fit
  // figures, which are what the model is for, agree to ~1e-5 relative.
  constexpr double kFitFigureAgreement = 1e-4;
  for (const char* key : {"rms_mag_err_db", "max_mag_err_db", "rms_rel_err"}) {
    const double fa = ja["fit"][key], fb = jb["fit"][key];
    EXPECT_NEAR(fa, fb, kFitFigureAgreement * std::abs(fa)) << key;
  }
  EXPECT_EQ(ja["ident"]["data_points"], jb["ident"]["data_points"]);
  EXPECT_EQ(ja["ident"]["hankel_singular_values"].size(), jb["ident"]["hankel_singular_values"].size());
  const double sa = ja["ident"]["hankel_singular_values"][0], sb = jb["ident"]["hankel_singular_values"][0];
  EXPECT_NEAR(sa, sb, 1e-9 * sa);  // the linear part (interpolation, FFT, SVD) is well conditioned
  // The written model has the configured order, and G_2 = G_1 with n_d delay states appended:
  // n_s + n_d states (Braker & Pao eq. (4)).
  const int order = ja["config"]["ident"]["order"], delay = ja["config"]["ident"]["delay_samples"];
  EXPECT_EQ(ja["ident"]["order"], order);
  EXPECT_EQ(ja["ident"]["delay_samples"], delay);
  EXPECT_EQ(ja["model_g2"]["a"].size(), static_cast<size_t>(order + delay));
  EXPECT_TRUE(std::filesystem::exists(scratch_ / "csv" / "bode_overlay.csv"));
  EXPECT_TRUE(std::filesystem::exists(scratch_ / "csv" / "hankel_singular_values.csv"));
}

TEST_F(SpmIdent, NanInTheCsvIsRejectedWithItsLine) {
  const auto f = WriteCsv("nan.csv", std::string(kHeader) + "10,-3.08,0.12,0.99\n20,nan,0.17,0.99\n");
  ExpectBadInput(Run("--set frf.file=" + f + Out()), "line 3");
}

TEST_F(SpmIdent, InfInTheCsvIsRejected) {
  const auto f = WriteCsv("inf.csv", std::string(kHeader) + "10,-3.08,0.12,0.99\n20,-3.0,inf,0.99\n");
  ExpectBadInput(Run("--set frf.file=" + f + Out()), "inf.csv");
}

TEST_F(SpmIdent, NonIncreasingFrequenciesAreRejected) {
  const auto f = WriteCsv("order.csv", std::string(kHeader) + "10,-3.08,0.12,0.99\n40,-3.0,0.3,0.99\n20,-3.05,0.17,0.99\n");
  ExpectBadInput(Run("--set frf.file=" + f + Out()), "order.csv");
}

TEST_F(SpmIdent, DuplicateFrequenciesAreRejectedUnderTheStrictPolicy) {
  const auto f = WriteCsv("dup.csv", std::string(kHeader) + "10,-3.08,0.12,0.99\n10,-3.0,0.3,0.99\n20,-3.05,0.17,0.99\n");
  ExpectBadInput(Run("--set frf.duplicates=error --set frf.file=" + f + Out()), "dup.csv");
}

TEST_F(SpmIdent, AMissingColumnIsRejected) {
  const auto f = WriteCsv("col.csv", "freq_hz,re\n10,-3.08\n20,-3.05\n");
  ExpectBadInput(Run("--set frf.file=" + f + Out()), "im");
}

TEST_F(SpmIdent, AnEmptyCsvIsRejected) {
  const auto f = WriteCsv("empty.csv", "");
  ExpectBadInput(Run("--set frf.file=" + f + Out()), "empty.csv");
}

TEST_F(SpmIdent, AMissingMatFieldIsRejected) {
  ExpectBadInput(Run("--set frf.file=" + kRealMat + " --set frf.frf_field=G_missing" + Out()), "G_missing");
}

TEST_F(SpmIdent, AMissingFileIsRejected) {
  ExpectBadInput(Run("--set frf.file=/nonexistent/frf.csv" + Out()), "/nonexistent/frf.csv");
}

TEST_F(SpmIdent, TooFewPointsForTheOrderAreRejected) {
  const auto f = WriteCsv("few.csv", std::string(kHeader) + kRows);
  ExpectBadInput(Run("--set frf.file=" + f + Out()), "fewer FRF values");
}

TEST_F(SpmIdent, AHankelSizeTheDataCannotFillIsRejected) {
  ExpectBadInput(Run("--set ident.hankel_rows=100000 --set ident.hankel_cols=100000 --set ident.fft_length=4096" + Out()),
                 "ident.");
}

TEST_F(SpmIdent, AnOrderAboveTheNumericalRankIsRejected) {
  ExpectBadInput(Run("--set ident.order=400 --set ident.hankel_rows=100 --set ident.hankel_cols=100" + Out()), "order");
}

TEST_F(SpmIdent, ANegativeDelayIsRejected) {
  ExpectBadInput(Run("--set ident.delay_samples=-1" + Out()), "ident.delay_samples");
}

TEST_F(SpmIdent, ANegativeSampleTimeIsRejected) {
  ExpectBadInput(Run("--set frf.ts_s=-4e-5" + Out()), "frf.ts_s");
}

}  // namespace
}  // namespace spm::test
