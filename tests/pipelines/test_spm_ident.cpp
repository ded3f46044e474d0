// spm-ident end to end: the real measured FRF (CSV and .mat give the same model). Its bad
// inputs are rows of tests/pipelines/test_bad_input_catalogue.cpp.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "run_command.h"

namespace spm::test {
namespace {

const std::string kRealToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_z_frf/ident.toml";
const std::string kRealCsv = std::string(SPM_DATA_DIR) + "/real/afm_z_axis_frf_long.csv";
const std::string kRealMat = std::string(SPM_DATA_DIR) + "/real/afm_z_axis_frf_long.mat";

class SpmIdent : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("ident_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  std::filesystem::path scratch_;
};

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

}  // namespace
}  // namespace spm::test
