// Issue 15 part 6: the controllers.h a real spm-lqr run writes compiles as C99 and as C++17
// (cc -std=c99 -Wall -Werror, c++ -std=c++17 -Wall -Werror), and a small C program
// (c_loop/lqr_loop.c) that runs the exported law on the exported plant reproduces the stage's
// own predicted tracking (step_response_linear.csv, and step_response_clqr.csv with the
// feedforward tables) to 1e-9 in double. Likewise spm-rc's pid_rc controllers (c_loop/rc_loop.c:
// the PID of eq. (14) with the plug-in RC of docs/CONTROLLERS.md) reproduce its linear tracking to
// 1e-9 of the peak. The float variant's deviation is printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "c_loop.h"
#include "csv_columns.h"
#include "run_command.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;

const std::string kToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_clqr/lqr.toml";
const std::string kLoopSource = std::string(SPM_SOURCE_DIR) + "/tests/pipelines/c_loop/lqr_loop.c";
// Issue 15 part 6: the exported double controller matches the stage's prediction to 1e-9 (um, V).
constexpr double kDoubleTol = 1e-9;
// Loose bound on the float variant, relative to the peak of the signal: float carries 24 bits
// (6e-8 relative per operation); the 22-state plant with poles near z = 1 and the integrator
// amplify rounding over the 1600 samples (seen: 4e-7 of the peak in y, 1e-7 in u on the
// afm_clqr design); 1e-4 leaves a factor of 250 and still says the float variant is usable.
constexpr double kFloatRelBound = 1e-4;

/// Compiles `source` with `compiler` and `flags` (-Wall -Werror) against the controllers.h of
/// scratch/out (CompileAndRunC), feeds it `input` (one sample per line) and returns its (y, u) per
/// sample; empty on failure.
std::vector<std::pair<double, double>> RunCLoop(const std::string& source, const fs::path& scratch,
                                                const std::string& compiler, const std::string& flags,
                                                const std::string& input, const std::string& tag) {
  std::vector<std::pair<double, double>> yu;
  std::istringstream os(CompileAndRunC(source, scratch / "out", scratch, compiler, flags, input, tag));
  for (double y, u; os >> y >> u;) yu.emplace_back(y, u);
  return yu;
}

/// One spm-lqr run shared by the tests (the afm_clqr study, lighter checks that do not touch the
/// design: no calibration re-run, fewer estimator-check samples and sweep points).
class ControllersCLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new fs::path(FreshTempDir("controllers_c_loop"));
    run_ = new CommandResult(RunCommand(StageBinary("spm-lqr") + " run --config " + kToml +
                                            " --quiet --set estimator_check.samples=1000 --set sweep.step_inc_um=3.0"
                                            " --set surrogate.calibration.enabled=false --out " +
                                            (*scratch_ / "out").string(),
                                        *scratch_));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*scratch_);
    delete run_;
    delete scratch_;
  }

  /// RunCLoop of lqr_loop.c against the run's controllers.h.
  static std::vector<std::pair<double, double>> RunLoop(const std::string& compiler, const std::string& flags,
                                                        const std::string& input, const std::string& tag) {
    return RunCLoop(kLoopSource, *scratch_, compiler, flags, input, tag);
  }

  static inline fs::path* scratch_ = nullptr;
  static inline CommandResult* run_ = nullptr;
};

/// max |a_k - b_k| over the shorter of the two.
double MaxDiff(const std::vector<std::pair<double, double>>& yu, const std::vector<double>& ref, bool second) {
  double d = 0.0;
  for (size_t k = 0; k < std::min(yu.size(), ref.size()); ++k) {
    d = std::max(d, std::abs((second ? yu[k].second : yu[k].first) - ref[k]));
  }
  return d;
}

double Peak(const std::vector<double>& v) {
  double p = 0.0;
  for (double x : v) p = std::max(p, std::abs(x));
  return p;
}

TEST_F(ControllersCLoop, TheStageListsItsControllersAndTheHeaderInTheManifest) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  std::ifstream in(*scratch_ / "out" / "results.json");
  const nlohmann::json results = nlohmann::json::parse(in);
  ASSERT_TRUE(results.contains("controllers"));
  std::vector<std::string> files;
  for (const auto& f : results["files"]) files.push_back(f["name"]);
  for (const auto& c : results["controllers"]) {
    EXPECT_TRUE(std::find(files.begin(), files.end(), c["file"].get<std::string>()) != files.end()) << c.dump();
  }
  EXPECT_TRUE(std::find(files.begin(), files.end(), "controllers.h") != files.end());
  EXPECT_EQ(results["controllers"][0]["kind"], "state_space");
}

TEST_F(ControllersCLoop, TheExportedLinearLawOnTheExportedPlantReproducesTheStagesLinearTracking) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  const std::string cc = FindProgram({"cc", "gcc", "clang"}, *scratch_);
  const std::string cxx = FindProgram({"c++", "g++", "clang++"}, *scratch_);
  if (cc.empty() && cxx.empty()) GTEST_SKIP() << "no C or C++ compiler on PATH (cc, gcc, clang, c++, g++)";
  auto csv = ReadCsv(*scratch_ / "out" / "step_response_linear.csv");
  ASSERT_GT(csv["y_ref_um"].size(), 100u);
  std::string input;
  char buf[64];
  for (double r : csv["y_ref_um"]) {
    std::snprintf(buf, sizeof buf, "%.17g\n", r);
    input += buf;
  }
  const double y_peak = Peak(csv["y_sim_um"]), u_peak = Peak(csv["u_sim_v"]);
  for (const auto& [compiler, flags, tag] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {cc, "-std=c99", "c99"}, {cxx, "-x c++ -std=c++17", "cxx17"}}) {
    if (compiler.empty()) continue;
    const auto yu = RunLoop(compiler, flags, input, tag);
    ASSERT_EQ(yu.size(), csv["y_sim_um"].size()) << tag;
    EXPECT_LE(MaxDiff(yu, csv["y_sim_um"], false), kDoubleTol) << tag;
    EXPECT_LE(MaxDiff(yu, csv["u_sim_v"], true), kDoubleTol) << tag;
  }
  const std::string any = cc.empty() ? cxx : cc;
  const auto yf = RunLoop(any, (cc.empty() ? "-x c++ -std=c++17" : "-std=c99") + std::string(" -DSPM_CONTROLLERS_FLOAT"),
                          input, "float");
  ASSERT_EQ(yf.size(), csv["y_sim_um"].size());
  const double dy = MaxDiff(yf, csv["y_sim_um"], false), du = MaxDiff(yf, csv["u_sim_v"], true);
  std::printf("single precision (SPM_CONTROLLERS_FLOAT): max |y - y_sim| = %.3g um (%.3g of the peak), "
              "max |u - u_sim| = %.3g V (%.3g of the peak); stated bound %.0e of the peak\n",
              dy, dy / y_peak, du, du / u_peak, kFloatRelBound);
  EXPECT_LE(dy, kFloatRelBound * y_peak);
  EXPECT_LE(du, kFloatRelBound * u_peak);
}

TEST_F(ControllersCLoop, TheTrackingLawFedTheFeedforwardTablesReproducesTheStagesClqrTracking) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  const std::string cc = FindProgram({"cc", "gcc", "clang"}, *scratch_);
  if (cc.empty()) GTEST_SKIP() << "no C compiler on PATH (cc, gcc, clang)";
  std::ifstream in(*scratch_ / "out" / "results.json");
  const nlohmann::json results = nlohmann::json::parse(in);
  std::string input;
  char buf[96];
  for (const auto& c : results["controllers"]) {
    if (c["kind"] != "feedforward") continue;
    auto ff = ReadCsv(*scratch_ / "out" / c["file"].get<std::string>());
    for (size_t k = 0; k < ff["k"].size(); ++k) {
      std::snprintf(buf, sizeof buf, "%.17g %.17g\n", ff["y_star"][k], ff["u_ff"][k]);
      input += buf;
    }
  }
  auto csv = ReadCsv(*scratch_ / "out" / "step_response_clqr.csv");
  const auto yu = RunLoop(cc, "-std=c99 -DSPM_LAW_TRACKING", input, "tracking");
  ASSERT_EQ(yu.size(), csv["y_sim_um"].size());
  EXPECT_LE(MaxDiff(yu, csv["y_sim_um"], false), kDoubleTol);
  EXPECT_LE(MaxDiff(yu, csv["u_sim_v"], true), kDoubleTol);
}

// spm-rc: the pid_rc controllers (pid.json, rc_leads_<f>hz.json and their rc_* entries in
// controllers.h) run by c_loop/rc_loop.c on the exported G_p (rc_plant_*), against the stage's
// linear tracking (tracking.truth = false: tracking_errors_<f>hz.csv holds e = r - y of the
// linear loop).
const std::string kRcToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_rc/rc.toml";
const std::string kRcLoopSource = std::string(SPM_SOURCE_DIR) + "/tests/pipelines/c_loop/rc_loop.c";
// The kSmall run of test_spm_rc.cpp (one scan rate, 25 Hz: N = 400 at T_s = 1e-4 s, 4 periods),
// linear tracking only, and m2 = 2 (the study has m2 = 0) so that the lead m2 of c(k) = k_rc
// s(k - D + m2) is exercised too.
const std::string kRcSmall =
    " --set 'tracking.scan_hz=[25.0]' --set tracking.periods=4 --set tracking.trajectory_periods=2"
    " --set m1_sweep.periods=4 --set m1_sweep.m1_max=8 --set analysis.grid_points=2000"
    " --set 'sweep.m1=[0,6]' --set 'sweep.m2=[0]' --set 'sweep.krc=[0.4]' --set 'sweep.q_cutoff_hz=[250.0,500.0]'"
    " --set 'sweep.scan_hz=[25.0]' --set sweep.periods=4 --set tracking.truth=false --set rc.m2=2";
// Issue 15 part 6: the exported double controller matches the stage's prediction to 1e-9 of the
// peak of y.
constexpr double kRcDoubleRelTol = 1e-9;
// Loose bound on the float variant relative to the peak of y: 24 bits (6e-8 per operation), the
// 12-state plant, the PID integrator and the RC's periodic memory over 1600 samples (seen: 1e-6
// of the peak for PID, RC and RC + leads); 1e-4 leaves a factor of 100.
constexpr double kRcFloatRelBound = 1e-4;

class RcControllersCLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new fs::path(FreshTempDir("rc_controllers_c_loop"));
    run_ = new CommandResult(RunCommand(StageBinary("spm-rc") + " --config " + kRcToml + " --quiet --threads 2" +
                                            kRcSmall + " --out " + (*scratch_ / "out").string(),
                                        *scratch_));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*scratch_);
    delete run_;
    delete scratch_;
  }

  /// Runs the law `law` (a controllers.h prefix, e.g. rc_pid) in double (C99 and C++17) and in
  /// float on the reference of tracking_errors_25hz.csv and compares y with the stage's
  /// x_ref_um - e_<column>_um.
  static void CheckLaw(const std::string& law, const std::string& column) {
    const std::string cc = FindProgram({"cc", "gcc", "clang"}, *scratch_);
    const std::string cxx = FindProgram({"c++", "g++", "clang++"}, *scratch_);
    if (cc.empty() && cxx.empty()) GTEST_SKIP() << "no C or C++ compiler on PATH (cc, gcc, clang, c++, g++)";
    std::ifstream rin(*scratch_ / "out" / "results.json");
    const double sensor_um_per_v = nlohmann::json::parse(rin)["plant"]["sensor_um_per_v"].get<double>();
    auto csv = ReadCsv(*scratch_ / "out" / "tracking_errors_25hz.csv");
    const std::vector<double>& x_ref_um = csv["x_ref_um"];
    const std::vector<double>& e_um = csv["e_" + column + "_um"];
    ASSERT_GT(x_ref_um.size(), 100u);
    ASSERT_EQ(e_um.size(), x_ref_um.size()) << column;
    std::string input;
    char buf[64];
    std::vector<double> y_stage_v(x_ref_um.size());
    for (size_t k = 0; k < x_ref_um.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%.17g\n", x_ref_um[k] / sensor_um_per_v);
      input += buf;
      y_stage_v[k] = (x_ref_um[k] - e_um[k]) / sensor_um_per_v;
    }
    const double y_peak = Peak(y_stage_v);
    for (const auto& [compiler, flags, tag] : std::vector<std::tuple<std::string, std::string, std::string>>{
             {cc, "-std=c99", "c99"}, {cxx, "-x c++ -std=c++17", "cxx17"}}) {
      if (compiler.empty()) continue;
      const auto yu = RunCLoop(kRcLoopSource, *scratch_, compiler, flags + " -DSPM_LAW=" + law, input, law + tag);
      ASSERT_EQ(yu.size(), y_stage_v.size()) << law << " " << tag;
      EXPECT_LE(MaxDiff(yu, y_stage_v, false), kRcDoubleRelTol * y_peak) << law << " " << tag;
    }
    const std::string any = cc.empty() ? cxx : cc;
    const auto yf = RunCLoop(kRcLoopSource, *scratch_, any,
                             (cc.empty() ? "-x c++ -std=c++17" : "-std=c99") + std::string(" -DSPM_CONTROLLERS_FLOAT") +
                                 " -DSPM_LAW=" + law,
                             input, law + "_float");
    ASSERT_EQ(yf.size(), y_stage_v.size());
    const double dy = MaxDiff(yf, y_stage_v, false);
    std::printf("%s single precision (SPM_CONTROLLERS_FLOAT): max |y - y_stage| = %.3g V (%.3g of the peak); "
                "stated bound %.0e of the peak\n",
                law.c_str(), dy, dy / y_peak, kRcFloatRelBound);
    EXPECT_LE(dy, kRcFloatRelBound * y_peak) << law;
  }

  static inline fs::path* scratch_ = nullptr;
  static inline CommandResult* run_ = nullptr;
};

TEST_F(RcControllersCLoop, TheStageListsItsPidRcControllersAndTheHeaderInTheManifest) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  std::ifstream in(*scratch_ / "out" / "results.json");
  const nlohmann::json results = nlohmann::json::parse(in);
  ASSERT_TRUE(results.contains("controllers"));
  std::vector<std::string> files, names;
  for (const auto& f : results["files"]) files.push_back(f["name"]);
  for (const auto& c : results["controllers"]) {
    EXPECT_EQ(c["kind"], "pid_rc") << c.dump();
    names.push_back(c["name"]);
    EXPECT_TRUE(std::find(files.begin(), files.end(), c["file"].get<std::string>()) != files.end()) << c.dump();
  }
  for (const char* n : {"pid", "rc_25hz", "rc_leads_25hz"}) {
    EXPECT_TRUE(std::find(names.begin(), names.end(), n) != names.end()) << n;
  }
  EXPECT_TRUE(std::find(files.begin(), files.end(), "controllers.h") != files.end());
}

TEST_F(RcControllersCLoop, TheExportedPidOnTheExportedPlantReproducesTheStagesLinearTracking) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  CheckLaw("rc_pid", "pid");
}

TEST_F(RcControllersCLoop, TheExportedPidWithRcAndLeadsOnTheExportedPlantReproducesTheStagesLinearTracking) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  CheckLaw("rc_rc_leads_25hz", "rc_leads");
}

TEST_F(RcControllersCLoop, TheExportedPidWithRcWithoutLeadsOnTheExportedPlantReproducesTheStagesLinearTracking) {
  ASSERT_EQ(run_->exit_code, 0) << run_->err;
  CheckLaw("rc_rc_25hz", "rc");
}

}  // namespace
}  // namespace spm::test
