// spm-image zscan end to end on a 32 x 32 crop of the real grating image (data/real, read
// through SPM_DATA_DIR) with a stand-in z plant (first-order lag at 500 Hz and 3 samples of
// delay at 25 kHz, written by the test) and the integral controller designed by the 6 dB rule:
// at 1 Hz a line takes 0.5 s per stroke, 16 ms per pixel, far beyond the loop's settling
// (~1 ms), so the scan holds the 5 % budget; at 1250 Hz a line has 20 samples for 62 pixels
// (trace and retrace), below the 3-sample delay plus lag per wall, so it does not. The files
// listed in results.json exist, the exported controller read back gives the same errors, and
// a line rate whose period is no whole number of samples is bad input. On an image whose lines
// repeat exactly (a raised cosine along the line, written by the test), the two methods that
// learn from the previous line hold the budget at a line rate where feedback alone does not.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "run_command.h"

namespace spm::test {
namespace {

constexpr double kBudgetPct = 5.0;  // [comparison] of the test's TOML (and of the study)

class SpmImageZScan : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("spm_image_zscan_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    // G(z) = (1 - a) z^-1 z^-3, a = exp(-2 pi 500 Hz 4e-5 s): unit DC gain, 500 Hz lag, delay 3.
    const double a = std::exp(-2.0 * M_PI * 500.0 * 4e-5);
    std::ofstream(scratch_ / "g.json") << "{\"a\": [[" << a << "]], \"b\": [[" << 1.0 - a
                                       << "]], \"c\": [[1.0]], \"d\": [[0.0]], \"ts_s\": 4e-05, "
                                          "\"input_delay_samples\": 3}";
    toml_ = scratch_ / "zscan.toml";
    std::ofstream(toml_) << "[zscan]\nimage = \"" << SPM_DATA_DIR << "/real/afm_grating_256.csv\"\n"
                         << "model_file = \"g.json\"\nmodel_key = \"\"\ncrop = [100, 100, 32, 32]\n"
                         << "[zscan.topography]\nheight_nm_per_count = 3.0518e-4\nscan_size_um = 5.0\n"
                         << "[scan]\nline_rate_hz = [1.0, 1250.0]\n"
                         << "[comparison]\nerror_budget_pct = " << kBudgetPct << "\nerror_budget_reason = \"test\"\n";
  }
  CommandResult Run(const std::string& args) {
    return RunCommand(StageBinary("spm-image") + " zscan --config " + toml_.string() + " " + args, scratch_);
  }
  std::filesystem::path scratch_, toml_;
};

TEST_F(SpmImageZScan, ASlowLineRateHoldsTheBudgetAndAVeryFastOneDoesNot) {
  const auto out = scratch_ / "out";
  const auto r = Run("--out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(ReadText(out / "results.json"));
  const auto& table = j["comparison"]["table"];
  ASSERT_EQ(table.size(), 2u);
  EXPECT_EQ(table[0]["method"], "feedback");
  EXPECT_TRUE(table[0]["stable"].get<bool>());
  EXPECT_LT(table[0]["e_rms_pct"].get<double>(), kBudgetPct);
  EXPECT_GT(table[1]["e_rms_pct"].get<double>(), kBudgetPct);
  EXPECT_EQ(j["comparison"]["max_line_rate_hz"]["feedback"].get<double>(), 1.0);
  EXPECT_EQ(j["comparison"]["error_budget_pct"].get<double>(), kBudgetPct);
  // The designed gain keeps the asked margin against the stability limit.
  EXPECT_NEAR(j["zscan"]["feedback"]["gain_margin_db"].get<double>(), 6.0, 1e-9);
  EXPECT_EQ(j["zscan"]["image"]["rows"].get<int>(), 32);
  for (const std::string f : {"zscan_measured.png", "zscan_missing.png", "zscan_feedback_1hz_trace.png",
                              "zscan_feedback_1hz_error.png", "zscan_error_vs_line_rate.csv", "feedback.json",
                              "controllers.h"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  EXPECT_EQ(ReadText(out / "zscan_measured.png").substr(1, 3), "PNG");

  // The exported controller, read back as the feedback of a second run, gives the same errors.
  const auto out2 = scratch_ / "out2";
  const auto r2 = Run("--out " + out2.string() + " --quiet --set zscan.controller_file=" + (out / "feedback.json").string());
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const auto j2 = nlohmann::ordered_json::parse(ReadText(out2 / "results.json"));
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(j2["comparison"]["table"][k]["e_rms_pct"].get<double>(), table[k]["e_rms_pct"].get<double>(),
                1e-9 * table[k]["e_rms_pct"].get<double>());
  }
}

TEST_F(SpmImageZScan, RcAndPreviewHoldTheBudgetOnRepeatingLinesWhereFeedbackAloneDoesNot) {
  // 64 lines of 32 pixels, each 1000 + 1000 cos(2 pi j / 31) counts (no saturated pixel). Line 0
  // has no previous line (feedback alone): the other 63 carry the methods' rms below budget.
  {
    std::ofstream img(scratch_ / "lines.csv");
    for (int l = 0; l < 64; ++l) {
      for (int j = 0; j < 32; ++j) img << (j ? "," : "") << std::lround(1000.0 + 1000.0 * std::cos(2.0 * M_PI * j / 31.0));
      img << "\n";
    }
  }
  const auto out = scratch_ / "out";
  const auto r = Run("--out " + out.string() + " --quiet --set zscan.image=lines.csv --set zscan.image_rows=64 "
                     "--set zscan.image_cols=32 --set 'zscan.crop=[]' --set 'scan.line_rate_hz=[50.0]' "
                     "--set 'scan.methods=[\"feedback\", \"feedback+preview\", \"feedback+rc\"]' "
                     "--set zscan.rc.krc=0.4 --set zscan.rc.q_cutoff_hz=250 --set zscan.preview.rho=1e-8 "
                     "--set zscan.preview.preview_samples=40");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(ReadText(out / "results.json"));
  const auto& table = j["comparison"]["table"];
  ASSERT_EQ(table.size(), 3u);
  EXPECT_EQ(table[0]["method"], "feedback");
  EXPECT_EQ(table[1]["method"], "feedback+preview");
  EXPECT_EQ(table[2]["method"], "feedback+rc");
  const double fb = table[0]["e_rms_pct"].get<double>();
  EXPECT_GT(fb, kBudgetPct);
  EXPECT_LT(table[1]["e_rms_pct"].get<double>(), kBudgetPct);
  ASSERT_TRUE(table[2]["stable"].get<bool>());
  EXPECT_LT(table[2]["e_rms_pct"].get<double>(), kBudgetPct);
  EXPECT_EQ(j["comparison"]["max_line_rate_hz"]["feedback"], nullptr);
  ASSERT_TRUE(j["comparison"]["max_line_rate_hz"]["feedback+rc"].is_number());
  EXPECT_EQ(j["comparison"]["max_line_rate_hz"]["feedback+rc"].get<double>(), 50.0);
  for (const std::string f : {"zscan_feedback_rc_50hz_trace.png", "zscan_feedback_preview_50hz_error.png"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
}

TEST_F(SpmImageZScan, ALinePeriodThatIsNoWholeNumberOfSamplesIsBadInput) {
  const auto out = scratch_ / "out";
  ExpectStageError(Run("--out " + out.string() + " --quiet --set 'scan.line_rate_hz=[30.0]'"), "spm-image", 2,
                   "line period not a whole number of samples", out);
}

}  // namespace
}  // namespace spm::test
