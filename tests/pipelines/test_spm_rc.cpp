// spm-rc end to end on the afm_rc study with a shrunken grid (--set), the crossover recomputed
// from plant_model by the formula of eq. (14) and T = G_o / (1 + G_o) without the libraries,
// --shard / merge equality, and the bad inputs of the brief (exit 2, one line, nothing written).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "json_matrix.h"
#include "run_command.h"

namespace spm::test {
namespace {

const std::string kToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_rc/rc.toml";
// A small run: one scan rate, few periods, a 4-point sweep, 2 trajectory periods.
const std::string kSmall =
    " --set 'tracking.scan_hz=[25.0]' --set tracking.periods=4 --set tracking.trajectory_periods=2"
    " --set m1_sweep.periods=4 --set m1_sweep.m1_max=8 --set analysis.grid_points=2000"
    " --set 'sweep.m1=[0,6]' --set 'sweep.m2=[0]' --set 'sweep.krc=[0.4]' --set 'sweep.q_cutoff_hz=[250.0,500.0]'"
    " --set 'sweep.scan_hz=[25.0]' --set sweep.periods=4";

class SpmRc : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("rc_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  CommandResult Run(const std::string& args, const std::string& out = "out") {
    return RunCommand(StageBinary("spm-rc") + " --config " + kToml + " --quiet --threads 2 " + args + " --out " +
                          (scratch_ / out).string(),
                      scratch_);
  }
  std::filesystem::path scratch_;
};

Eigen::MatrixXd M(const nlohmann::json& j) { return spm::test::MatrixFromJson(j); }

// Phase of T(e^{jw}) = G_o / (1 + G_o), G_o = G_c G_p, G_c of eq. (14) with T_s explicit:
// Kp + Ki Ts z/(z-1) + Kd (z-1)/(Ts z); G_p = C (zI - A)^-1 B + D by a dense LU solve.
struct TPhase {
  Eigen::MatrixXd A, B, C, D;
  double ts, kp, ki, kd;
  std::complex<double> T(double f_hz) const {
    const std::complex<double> z = std::polar(1.0, 2 * std::numbers::pi * f_hz * ts);
    const Eigen::MatrixXcd zi = z * Eigen::MatrixXcd::Identity(A.rows(), A.cols()) - A.cast<std::complex<double>>();
    const std::complex<double> g =
        (C.cast<std::complex<double>>() * zi.partialPivLu().solve(B.cast<std::complex<double>>()))(0, 0) + D(0, 0);
    const std::complex<double> gc = kp + ki * ts * z / (z - 1.0) + kd * (z - 1.0) / (ts * z);
    return gc * g / (1.0 + gc * g);
  }
};

TEST_F(SpmRc, SmallRunWritesEveryKeyAndItsCrossoverMatchesAnIndependentFormula) {
  const auto r = Run(kSmall);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto out = scratch_ / "out";
  const auto j = nlohmann::json::parse(ReadText(out / "results.json"));
  for (const char* k : {"stage", "config", "version", "plant_model", "pid", "crossover_hz", "krc_bound", "stability",
                        "tracking", "m1_sweep", "m1_best", "sweep", "calibration"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  for (const char* k : {"a", "b", "c", "d", "ts_s", "input_delay_samples"}) EXPECT_TRUE(j["plant_model"].contains(k));
  EXPECT_EQ(j["plant_model"]["ts_s"].get<double>(), 1e-4);
  EXPECT_EQ(j["pid"]["kp"].get<double>(), 1.0);
  EXPECT_EQ(j["pid"]["ki"].get<double>(), 1450.0);
  EXPECT_EQ(j["pid"]["kd"].get<double>(), 0.0002);
  EXPECT_TRUE(j["pid"]["formula"].is_string());

  // Crossover at m2 = 0 recomputed: bisection on arg T = -90 deg along the continuous phase.
  TPhase tp{M(j["plant_model"]["a"]), M(j["plant_model"]["b"]), M(j["plant_model"]["c"]), M(j["plant_model"]["d"]),
            1e-4, 1.0, 1450.0, 0.0002};
  double f_lo = 1.0, f_hi = 0.0, phase = std::arg(tp.T(1.0));
  for (double f = 1.0; f < 5000.0; f += 0.5) {  // unwrap on a 0.5 Hz grid up to the first -90 deg
    const double p2 = phase + std::remainder(std::arg(tp.T(f + 0.5)) - phase, 2 * std::numbers::pi);
    if (p2 <= -std::numbers::pi / 2) {
      f_lo = f;
      f_hi = f + 0.5;
      break;
    }
    phase = p2;
  }
  ASSERT_GT(f_hi, 0.0);
  for (int it = 0; it < 60; ++it) {
    const double fm = 0.5 * (f_lo + f_hi);
    const double pm = phase + std::remainder(std::arg(tp.T(fm)) - phase, 2 * std::numbers::pi);
    (pm <= -std::numbers::pi / 2 ? f_hi : f_lo) = fm;
  }
  const auto& c0 = j["crossover_hz"][0];
  EXPECT_EQ(c0["m2"].get<int>(), 0);
  // Both are bisections to ~1e-13 on the same model: agreement to 1e-8 relative.
  EXPECT_NEAR(c0["hz"].get<double>(), f_lo, 1e-8 * f_lo);
  // The paper's 486 Hz (Sec. 4.4) within the calibration's 2 %.
  EXPECT_NEAR(f_lo, 486.0, 0.02 * 486.0);

  // Table 1 grid and fields.
  const auto& st = j["stability"]["table"];
  ASSERT_EQ(st.size(), 25u);
  for (const auto& row : st) {
    for (const char* k : {"m2", "cutoff_hz", "small_gain_stable", "exact_stable", "spectral_radius"}) {
      EXPECT_TRUE(row.contains(k)) << k;
    }
    // The small-gain condition (5) is sufficient: small-gain stable implies exactly stable.
    if (row["small_gain_stable"].get<bool>()) {
      EXPECT_TRUE(row["exact_stable"].get<bool>());
    }
    EXPECT_EQ(row["exact_stable"].get<bool>(), row["spectral_radius"].get<double>() < 1.0);
  }
  // Tracking rows: 3 controllers x 1 scan rate x 2 plants.
  const auto& tt = j["tracking"]["table"];
  ASSERT_EQ(tt.size(), 6u);
  for (const auto& row : tt) {
    for (const char* k : {"controller", "scan_hz", "plant", "e_max_pct", "e_rms_pct"}) EXPECT_TRUE(row.contains(k));
    EXPECT_LE(row["e_rms_pct"].get<double>(), row["e_max_pct"].get<double>());  // rms <= max
  }
  // m1_best is the argmin of m1_sweep.
  const auto& ms = j["m1_sweep"];
  ASSERT_EQ(ms.size(), 9u);
  int best = 0;
  for (int m = 0; m < 9; ++m) {
    if (ms[m]["e_max_pct"].get<double>() < ms[best]["e_max_pct"].get<double>()) best = m;
  }
  EXPECT_EQ(j["m1_best"].get<int>(), best);
  EXPECT_EQ(j["sweep"]["points"].get<int>(), 4);
  EXPECT_EQ(j["sweep"]["csv"], "sweep.csv");
  // The trajectory file for spm-image: exact header, 2 periods of 400 samples.
  const std::string traj = ReadText(out / "tracking_trajectories_25hz.csv");
  std::istringstream is(traj);
  std::string header;
  std::getline(is, header);
  EXPECT_EQ(header, "t_s,x_ref_um,x_pid_um,x_rc_um,x_rc_leads_um");
  int rows = 0;
  for (std::string line; std::getline(is, line);) rows += line.empty() ? 0 : 1;
  EXPECT_EQ(rows, 800);
  EXPECT_TRUE(std::filesystem::exists(out / "tracking_error_per_cycle.csv"));
  // Fig. 13: the offset scan, one row per controller, the reference centred at the offset.
  ASSERT_TRUE(j.contains("offset_scan"));
  EXPECT_EQ(j["offset_scan"]["table"].size(), 3u);
  EXPECT_EQ(j["offset_scan"]["offset_um"].get<double>(), 10.0);
  EXPECT_TRUE(std::filesystem::exists(out / "tracking_offset_25hz.csv"));
  // Kinds with the study's weights (the crossovers and PID errors fitted, Table 1 held out): the
  // facts the calibration is fitted on are fitted with their keys, Table 1 and the tracking rows
  // derived.
  EXPECT_EQ(j["crossover_hz"][0]["kind"], "fitted");
  EXPECT_EQ(j["crossover_hz"][0]["fitted_key"], "calibration.targets.crossover_m2_0_hz");
  EXPECT_EQ(j["crossover_hz"][3]["kind"], "derived");
  for (const auto& row : st) EXPECT_EQ(row["kind"], "derived");
  for (const auto& row : tt) EXPECT_EQ(row["kind"], "derived");
}

// Fit on part, predict the rest: a fact is fitted exactly when its calibration weight is above 0;
// with Table 1's weight raised, every row that speaks of it is fitted. The Fig. 9 case (a1) is the RC of Table 2 (m1 = m2 = 0, k_rc 0.4,
// Q at 250 Hz) at 25 Hz, simulated here by the sweep kernel instead of the tracking loop; the
// reductions are recomputed from the Table 2 rows.
TEST_F(SpmRc, AWeightedFactIsFittedAndFigureNineAndTheReductionsAgreeWithTableTwo) {
  const auto r = Run(kSmall + " --set calibration.weight_table1=1 --set calibration.weight_pid_1hz=0"
                              " --set fig9.periods=4 --set tracking.truth=false");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(scratch_ / "out" / "results.json"));
  for (const auto& row : j["stability"]["table"]) {
    EXPECT_EQ(row["kind"], "fitted");
    EXPECT_EQ(row["fitted_key"], "calibration.targets.table1_stable");
  }
  for (const auto& row : j["calibration"]["table"]) {
    const bool held_out = row["id"] == "pid_emax_1hz_pct";
    EXPECT_EQ(row["kind"], held_out ? "derived" : "fitted") << row["id"];
    EXPECT_EQ(row["calibrated"], !held_out) << row["id"];
    EXPECT_DOUBLE_EQ(j["calibration"]["targets"][row["id"].get<std::string>()].get<double>(),
                     row["target"].get<double>());
  }
  auto e_max = [&](const std::string& label) {
    for (const auto& row : j["tracking"]["table"])
      if (row["case"] == label) return row["e_max_pct"].get<double>();
    ADD_FAILURE() << "no row " << label;
    return 0.0;
  };
  const auto& fig9 = j["fig9"]["table"];
  ASSERT_EQ(fig9.size(), 3u);
  EXPECT_EQ(fig9[0]["case"], "a1");
  EXPECT_EQ(fig9[0]["kind"], "derived");
  // Two implementations of the same loop (RcLoop sweep kernel, SimulateRcLoop): 1e-9 relative.
  EXPECT_NEAR(fig9[0]["e_max_pct"].get<double>(), e_max("RC 25 Hz linear"), 1e-9 * e_max("RC 25 Hz linear"));
  // (a1) has the [rc] lead m2 = 0 and Q at 250 Hz: the bound of krc_bound.
  EXPECT_DOUBLE_EQ(fig9[0]["krc_max_eq9"].get<double>(), j["krc_bound"]["eq9"]["krc_max"].get<double>());
  const auto& red = j["tracking"]["reductions"];
  EXPECT_EQ(red["plant"], "linear");
  ASSERT_EQ(red["table"].size(), 3u);
  const double pid = e_max("PID 25 Hz linear"), rc = e_max("RC 25 Hz linear"), leads = e_max("RC+leads 25 Hz linear");
  const double expected[] = {100.0 * (pid - rc) / pid, 100.0 * (rc - leads) / rc, 100.0 * (pid - leads) / pid};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(red["table"][i]["reduction_pct"].get<double>(), expected[i], 1e-12) << red["table"][i]["pair"];
  }
  EXPECT_EQ(red["table"][0]["pair"], "RC vs PID 25 Hz");
}

TEST_F(SpmRc, FourShardsMergedEqualOneRunBitForBit) {
  const std::string grid =
      " --set tracking.truth=false --set tracking.trajectory_periods=0 --set 'tracking.scan_hz=[25.0]'"
      " --set tracking.periods=3 --set m1_sweep.periods=3 --set m1_sweep.m1_max=2 --set analysis.grid_points=1000"
      " --set 'sweep.m1=[0,3,6]' --set 'sweep.m2=[0,5]' --set 'sweep.krc=[0.4]' --set 'sweep.q_cutoff_hz=[250.0]'"
      " --set 'sweep.scan_hz=[25.0,50.0]' --set sweep.periods=4";
  const auto full = Run(grid, "full");
  ASSERT_EQ(full.exit_code, 0) << full.err;
  std::string dirs;
  for (int i = 0; i < 4; ++i) {
    const std::string name = "shard" + std::to_string(i);
    const auto r = Run(grid + " --shard " + std::to_string(i) + "/4", name);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    dirs = (scratch_ / name).string() + " " + dirs;  // reverse order: merge sorts by index
  }
  const auto m = RunCommand(StageBinary("spm-rc") + " merge --quiet --out " + (scratch_ / "merged").string() + " " +
                                dirs,
                            scratch_);
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const std::string a = ReadText(scratch_ / "full" / "sweep.csv"), b = ReadText(scratch_ / "merged" / "sweep.csv");
  EXPECT_EQ(a, b);
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 13);  // header + 12 points
  const auto ja = nlohmann::json::parse(ReadText(scratch_ / "full" / "results.json"));
  const auto jb = nlohmann::json::parse(ReadText(scratch_ / "merged" / "results.json"));
  EXPECT_EQ(ja["sweep"].dump(), jb["sweep"].dump());
  // An incomplete set of shards is bad input.
  const auto bad = RunCommand(StageBinary("spm-rc") + " merge --quiet --out " + (scratch_ / "m2").string() + " " +
                                  (scratch_ / "shard0").string(),
                              scratch_);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(scratch_ / "m2"));
}

}  // namespace
}  // namespace spm::test
