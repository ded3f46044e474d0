// spm-image end to end: a generated trajectory CSV (perfect tracking, a pure delay, a pure x gain
// error, each with a closed-form expected distortion) gives results.json with the eq. (31) table
// and the PNGs; bad CSVs exit 2 with one stderr line and write nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.h"

namespace spm::test {
namespace {

constexpr double kD = 2.46;  // HOPG atom spacing, paper Sec. IV-C
const double kRowHeight = kD * std::sqrt(3.0) / 2.0;
// 30 A scan over 121 pixels (0.25 A): atom centres to ~0.03 A (tests/sim/test_stm_image.cpp),
// so the mean spacing of ~400 pairs is within 0.02 A and any spacing within 0.06 A.
constexpr double kMeanTol = 0.02;
constexpr double kSpacingTol = 0.06;
constexpr double kGain = 1.1;   // x_actual = 1.1 x_desired for method dc_gain
constexpr int kDelay = 2;       // samples of pure delay for method preview_4ms

std::string Num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// Raster over [0, 30]^2: `lines` lines from the top down, `samples` forward samples from x = 0
// to 30, a turnaround sample and 30 return samples (y steps halfway), 1 us per sample. The
// default (121 lines, 3 samples per pixel of 0.25 A) is the image of the table test; the bad-input
// tests use a small raster (their error comes while reading).
struct Traj {
  std::vector<double> t, x, y;
};
Traj MakeRaster(int lines, int samples) {
  const double size = 30.0;
  const int back = 30;
  const double dx = size / (samples - 1), dy = size / (lines - 1);
  Traj r;
  for (int l = 0; l < lines; ++l) {
    const double y = size - l * dy;
    for (int s = 0; s < samples; ++s) { r.x.push_back(s * dx); r.y.push_back(y); }
    r.x.push_back(size + dx); r.y.push_back(y);  // turnaround
    if (l + 1 == lines) {  // one return sample, so that the turnaround is not a forward sample
      r.x.push_back(size); r.y.push_back(y);
      break;
    }
    for (int b = 1; b <= back; ++b) {
      r.x.push_back((size + dx) * (1.0 - static_cast<double>(b) / (back + 1)));
      r.y.push_back(b <= back / 2 ? y : y - dy);
    }
  }
  for (size_t k = 0; k < r.x.size(); ++k) r.t.push_back(1e-3 * static_cast<double>(k));
  return r;
}

// Writes the CSV with methods optimal_inverse (perfect), preview_4ms (delayed by kDelay
// samples), dc_gain (x scaled by kGain). `drop_column` leaves one header column and its values
// out; `nan_row` puts a "nan" into x_des at that data row; `swap_row` swaps t of two rows.
void WriteCsv(const std::filesystem::path& path, const std::string& drop_column = "", int nan_row = -1,
              int swap_row = -1, bool small = false) {
  const Traj r = small ? MakeRaster(11, 31) : MakeRaster(121, 361);
  std::vector<std::string> names = {"t_ms", "x_des_angstrom", "y_des_angstrom",
                                    "x_optimal_inverse_angstrom", "y_optimal_inverse_angstrom",
                                    "x_preview_4ms_angstrom", "y_preview_4ms_angstrom",
                                    "x_dc_gain_angstrom", "y_dc_gain_angstrom"};
  std::ofstream out(path);
  out.precision(17);
  bool first = true;
  for (const auto& n : names) {
    if (n == drop_column) continue;
    out << (first ? "" : ",") << n;
    first = false;
  }
  out << "\n";
  for (size_t k = 0; k < r.x.size(); ++k) {
    const size_t kd = k >= kDelay ? k - kDelay : 0;
    double t = r.t[k];
    if (swap_row >= 0 && k == static_cast<size_t>(swap_row)) t = r.t[k - 1];
    const std::vector<std::string> cells = {
        Num(t), nan_row == static_cast<int>(k) ? "nan" : Num(r.x[k]), Num(r.y[k]),
        Num(r.x[k]), Num(r.y[k]), Num(r.x[kd]), Num(r.y[kd]), Num(kGain * r.x[k]), Num(r.y[k])};
    first = true;
    for (size_t c = 0; c < names.size(); ++c) {
      if (names[c] == drop_column) continue;
      out << (first ? "" : ",") << cells[c];
      first = false;
    }
    out << "\n";
  }
}

class SpmImage : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("spm_image_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    toml_ = scratch_ / "study.toml";
    std::ofstream(toml_) << "[image]\ntrajectories = \"traj.csv\"\n\n[image.grid]\npixels_x = 121\n"
                            "pixels_y = 121\n\n[image.png]\noverlay = true\nscale = 2\n\n"
                            "[paper]   # Table I, not used by the stage\nmu_d_dc_gain = 2.66\n";
  }
  CommandResult Run(const std::string& args) {
    return RunCommand(StageBinary("spm-image") + " --config " + toml_.string() + " " + args, scratch_);
  }
  void ExpectBadInput(const std::string& what) {
    const auto out = scratch_ / "out";
    SCOPED_TRACE(what);
    ExpectStageError(Run("--out " + out.string() + " --quiet"), "spm-image", 2, what, out);
  }
  std::filesystem::path scratch_, toml_;
};

TEST_F(SpmImage, HelpExitsZeroAndNamesTheCommonOptions) {
  const auto r = RunCommand(StageBinary("spm-image") + " --help", scratch_);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--config"), std::string::npos);
  EXPECT_NE(r.out.find("--out"), std::string::npos);
}

TEST_F(SpmImage, AGeneratedCsvGivesTheTableWithClosedFormSpacingsAndThePngs) {
  WriteCsv(scratch_ / "traj.csv");
  const auto out = scratch_ / "out";
  const auto r = Run("--out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto j = nlohmann::ordered_json::parse(ReadText(out / "results.json"));
  EXPECT_EQ(j["stage"], "spm-image");
  EXPECT_EQ(j["config"]["image"]["grid"]["pixels_x"], 121);
  const auto& table = j["image"]["table"];
  ASSERT_EQ(table.size(), 3u);
  const std::vector<std::string> keys = {"method", "mu_d_angstrom", "sigma_d_angstrom",
                                         "delta_max_angstrom", "delta_max_ratio", "atoms", "pairs"};
  std::map<std::string, nlohmann::ordered_json> by_method;
  for (const auto& row : table) {
    std::vector<std::string> row_keys;
    for (auto it = row.begin(); it != row.end(); ++it) row_keys.push_back(it.key());
    EXPECT_EQ(row_keys, keys);
    by_method[row["method"]] = row;
    const std::string m = row["method"];
    EXPECT_TRUE(std::filesystem::exists(out / ("image_" + m + ".png"))) << m;
    EXPECT_TRUE(std::filesystem::exists(out / ("image_" + m + "_overlay.png"))) << m;
    EXPECT_EQ(ReadText(out / ("image_" + m + ".png")).substr(1, 3), "PNG");
    EXPECT_GT(row["pairs"].get<int>(), 300) << m;
  }
  // Perfect tracking and a pure delay (the image shifts by v tau, spacings unchanged): d.
  for (const char* m : {"optimal_inverse", "preview_4ms"}) {
    EXPECT_NEAR(by_method[m]["mu_d_angstrom"].get<double>(), kD, kMeanTol) << m;
    EXPECT_LT(by_method[m]["delta_max_angstrom"].get<double>(), kSpacingTol) << m;
  }
  // x gain g: spacings d/g (along x) and hypot(d/(2g), d sqrt(3)/2) (the two slanted
  // families, twice as many), delta_max = d - d/g.
  const double l1 = kD / kGain, l2 = std::hypot(kD / (2.0 * kGain), kRowHeight);
  const auto& g = by_method["dc_gain"];
  EXPECT_NEAR(g["mu_d_angstrom"].get<double>(), (l1 + 2.0 * l2) / 3.0, 2.0 * kMeanTol);
  EXPECT_NEAR(g["delta_max_angstrom"].get<double>(), kD - l1, kSpacingTol);
  EXPECT_NEAR(g["delta_max_ratio"].get<double>(), g["delta_max_angstrom"].get<double>() / kD, 1e-12);
  // With the gain the tip sweeps 1.1 x more surface, compressed into the same image: more atoms.
  EXPECT_GT(g["atoms"].get<int>(), by_method["optimal_inverse"]["atoms"].get<int>());
  const std::string atoms_csv = ReadText(out / "atoms_dc_gain.csv");
  EXPECT_EQ(atoms_csv.substr(0, atoms_csv.find('\n')), "x_angstrom,y_angstrom");
}

TEST_F(SpmImage, MethodsAndTheTrajectoryPathCanBeChosenByOverrides) {
  std::filesystem::create_directories(scratch_ / "elsewhere");
  WriteCsv(scratch_ / "elsewhere" / "t.csv");
  const auto out = scratch_ / "out";
  const auto r = Run("--set image.trajectories=" + (scratch_ / "elsewhere" / "t.csv").string() +
                     " --set 'image.methods=[\"dc_gain\"]' --set image.png.overlay=false --out " +
                     out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(out / "results.json"));
  ASSERT_EQ(j["image"]["table"].size(), 1u);
  EXPECT_EQ(j["image"]["table"][0]["method"], "dc_gain");
  EXPECT_TRUE(std::filesystem::exists(out / "image_dc_gain.png"));
  EXPECT_FALSE(std::filesystem::exists(out / "image_dc_gain_overlay.png"));
  EXPECT_FALSE(std::filesystem::exists(out / "image_optimal_inverse.png"));
}

TEST_F(SpmImage, AMissingColumnExitsTwoWithOneLineAndWritesNothing) {
  WriteCsv(scratch_ / "traj.csv", "y_preview_4ms_angstrom", -1, -1, true);
  ExpectBadInput("missing column");
  WriteCsv(scratch_ / "traj.csv", "t_ms", -1, -1, true);
  ExpectBadInput("missing column");
}

TEST_F(SpmImage, AMissingFileANaNAndNonIncreasingTimeExitTwo) {
  ExpectBadInput("cannot read trajectory file");
  WriteCsv(scratch_ / "traj.csv", "", 100, -1, true);
  ExpectBadInput("not a finite number");
  WriteCsv(scratch_ / "traj.csv", "", -1, 50, true);
  ExpectBadInput("t_ms strictly increasing");
}

TEST_F(SpmImage, AnUnknownMethodOrKeyExitsTwo) {
  WriteCsv(scratch_ / "traj.csv", "", -1, -1, true);
  const auto out = scratch_ / "out";
  auto r = Run("--set 'image.methods=[\"preview_0.24ms\"]' --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("x_preview_0.24ms_angstrom"), std::string::npos) << r.err;
  r = Run("--set image.grid.pixelz=10 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace spm::test
