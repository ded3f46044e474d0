// spm-image afm end to end: a generated spm-rc-style trajectory CSV (25 Hz +-25 um triangle at
// 10 kHz, 200 periods starting at x = 0) with a perfect controller and two pure delays gives the
// PNGs, the distortion CSV and afm_image.table, where the delays' steady-state errors are the
// slope times the delay and the longer delay distorts more; bad CSVs exit 2 with one stderr line
// and write nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.h"

namespace spm::test {
namespace {

constexpr int kN = 400;                    // samples per period: 25 Hz at 10 kHz
constexpr double kTs = 1e-4;               // s
constexpr double kAmp = 25.0;              // um
constexpr double kStep = 4.0 * kAmp / kN;  // um per sample on a stroke
constexpr int kLagPid = 8;                 // samples of delay of "pid"
constexpr int kLagRc = 2;                  // samples of delay of "rc"; "rc_leads" tracks perfectly
// The CSV carries 17 significant digits; the error is a difference of two such values.
constexpr double kCsvTol = 1e-9;

std::string Num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// x_ref of the paper's scan starting at x = 0 rising (peak at T/4, trough at 3T/4), any k.
double Tri(long k) {
  long m = k % kN;
  if (m < 0) m += kN;
  if (m <= kN / 4) return kStep * m;
  if (m <= 3 * kN / 4) return kAmp - kStep * (m - kN / 4);
  return -kAmp + kStep * (m - 3 * kN / 4);
}

struct CsvFaults {
  std::string header = "t_s,x_ref_um,x_pid_um,x_rc_um,x_rc_leads_um";
  int periods = 200;
  int nan_row = -1;       // "nan" in x_pid_um of this data row
  int garbled_row = -1;   // "1.5abc" in x_rc_um of this data row
  int jitter_row = -1;    // t of this row moved by 0.3 T_s (still increasing)
};

void WriteCsv(const std::filesystem::path& path, const CsvFaults& f = {}) {
  std::ofstream out(path);
  out << f.header << "\n";
  for (long k = 0; k < static_cast<long>(f.periods) * kN; ++k) {
    const double t = kTs * static_cast<double>(k) + (k == f.jitter_row ? 0.3 * kTs : 0.0);
    out << Num(t) << "," << Num(Tri(k)) << "," << (k == f.nan_row ? "nan" : Num(Tri(k - kLagPid))) << ","
        << (k == f.garbled_row ? "1.5abc" : Num(Tri(k - kLagRc))) << "," << Num(Tri(k)) << "\n";
  }
}

class SpmImageAfm : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("spm_image_afm_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    toml_ = scratch_ / "image.toml";
    std::ofstream(toml_) << "[afm_image]\ntrajectories = \"traj.csv\"\n"
                            "controllers = [\"pid\", \"rc\", \"rc_leads\"]\nscan_hz = 25.0\nlines = 200\n"
                            "pixels = 200\n\n[afm_image.grating]\nperiod_um = 10.0\n\n"
                            "[paper]   # not used by the stage\nnote = \"Fig. 14\"\n";
  }
  CommandResult Run(const std::string& args) {
    return RunCommand(StageBinary("spm-image") + " afm --config " + toml_.string() + " " + args, scratch_);
  }
  void ExpectBadInput(const std::string& what, const std::string& extra = "") {
    const auto out = scratch_ / "out";
    SCOPED_TRACE(what);
    ExpectStageError(Run("--out " + out.string() + " --quiet " + extra), "spm-image", 2, what, out);
  }
  std::filesystem::path scratch_, toml_;
};

TEST_F(SpmImageAfm, HelpExitsZeroOnBothSubcommandsAndTheDefault) {
  for (const std::string sub : {"", " afm", " stm"}) {
    const auto r = RunCommand(StageBinary("spm-image") + sub + " --help", scratch_);
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("--config"), std::string::npos) << sub;
    EXPECT_NE(r.out.find("--out"), std::string::npos) << sub;
  }
  const auto top = RunCommand(StageBinary("spm-image") + " --help", scratch_);
  EXPECT_NE(top.out.find("afm"), std::string::npos) << top.out;
}

TEST_F(SpmImageAfm, DelayedControllersGiveLargerDistortionAndSlopeTimesDelayErrors) {
  WriteCsv(scratch_ / "traj.csv");
  const auto out = scratch_ / "out";
  const auto r = Run("--out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const std::string f : {"afm_reference.png", "afm_ideal_pass1.png", "afm_ideal_pass2.png",
                              "afm_pid_pass1.png", "afm_pid_pass2.png", "afm_rc_pass1.png", "afm_rc_pass2.png",
                              "afm_rc_leads_pass1.png", "afm_rc_leads_pass2.png", "afm_distortion.csv",
                              "afm_tracking_error.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  const std::string png = ReadText(out / "afm_pid_pass1.png");
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");

  const auto j = nlohmann::ordered_json::parse(ReadText(out / "results.json"));
  EXPECT_EQ(j["stage"], "spm-image");
  EXPECT_EQ(j["config"]["afm_image"]["lines"], 200);
  EXPECT_EQ(j["afm_image"]["period_samples"], kN);
  EXPECT_DOUBLE_EQ(j["afm_image"]["grid"]["x_min_um"].get<double>(), -kAmp);
  EXPECT_DOUBLE_EQ(j["afm_image"]["grid"]["x_max_um"].get<double>(), kAmp);
  const auto& table = j["afm_image"]["table"];
  ASSERT_EQ(table.size(), 6u);
  const std::vector<std::string> keys = {"controller", "pass", "rms_nm", "ssim", "max_error_um"};
  std::map<std::pair<std::string, int>, nlohmann::ordered_json> row;
  for (const auto& t : table) {
    std::vector<std::string> row_keys;
    for (auto it = t.begin(); it != t.end(); ++it) row_keys.push_back(it.key());
    EXPECT_EQ(row_keys, keys);
    row[{t["controller"].get<std::string>(), t["pass"].get<int>()}] = t;
  }
  for (int p : {1, 2}) {
    const auto& perfect = row.at({"rc_leads", p});
    const auto& small = row.at({"rc", p});
    const auto& large = row.at({"pid", p});
    EXPECT_EQ(perfect["rms_nm"].get<double>(), 0.0) << p;
    EXPECT_EQ(perfect["ssim"].get<double>(), 1.0) << p;
    EXPECT_EQ(perfect["max_error_um"].get<double>(), 0.0) << p;
    // A delay of d samples lags the triangle by its slope times d in mid-stroke.
    EXPECT_NEAR(small["max_error_um"].get<double>(), kLagRc * kStep, kCsvTol) << p;
    EXPECT_NEAR(large["max_error_um"].get<double>(), kLagPid * kStep, kCsvTol) << p;
    EXPECT_GT(small["rms_nm"].get<double>(), 0.0) << p;
    EXPECT_GT(large["rms_nm"].get<double>(), small["rms_nm"].get<double>()) << p;
    EXPECT_LT(small["ssim"].get<double>(), 1.0) << p;
    EXPECT_LT(large["ssim"].get<double>(), small["ssim"].get<double>()) << p;
  }
  const std::string csv = ReadText(out / "afm_distortion.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "pass,rms_nm_pid,ssim_pid,max_error_um_pid,rms_nm_rc,ssim_rc,max_error_um_rc,rms_nm_rc_leads,"
            "ssim_rc_leads,max_error_um_rc_leads");
}

TEST_F(SpmImageAfm, AMissingGarbledOrWrongHeaderedCsvExitsTwoAndWritesNothing) {
  ExpectBadInput("cannot read trajectory file");
  CsvFaults f;
  f.periods = 20;
  f.header = "t_ms,x_ref_um,x_pid_um,x_rc_um,x_rc_leads_um";
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("unexpected header");
  f.header = "t_s,x_ref_um,x_pid_um,x_rc_um,y_rc_leads";
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("unexpected header");
  f.header = "t_s,x_ref_um,x_pid_um,x_rc_um,x_other_um";
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("missing column");
  f = {};
  f.periods = 20;
  f.garbled_row = 77;
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("not a finite number");
  f.garbled_row = -1;
  f.nan_row = 1234;
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("not a finite number");
}

TEST_F(SpmImageAfm, NonUniformTimeOrTooFewRowsForTheLinesExitTwo) {
  CsvFaults f;
  f.periods = 20;
  f.jitter_row = 500;
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("uniform time step");
  f.jitter_row = -1;
  WriteCsv(scratch_ / "traj.csv", f);
  ExpectBadInput("too few rows for the requested lines");  // 20 periods, 200 lines
  // 20 periods suffice for 20 lines, but not for 20 lines in two frames, nor at 30 Hz
  // (333.3 samples per period).
  ExpectBadInput("too few rows for the requested lines", "--set afm_image.lines=20 --set afm_image.passes=frames");
  ExpectBadInput("scan_hz", "--set afm_image.lines=20 --set afm_image.scan_hz=30");
  ExpectBadInput("unknown key", "--set afm_image.colour=1");
  const auto r = Run("--out " + (scratch_ / "ok").string() + " --quiet --set afm_image.lines=20 --set afm_image.pixels=50");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace spm::test
