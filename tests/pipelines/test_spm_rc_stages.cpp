// spm-rc as stages (issue 15, part 4; studies/afm_rc/study.mk): `spm-rc experiment` -> spm-ident
// on its frf.csv -> spm-rc designing on the identified model_g1 with the truth on the surrogate
// (truth.surrogate). Checked against numbers computed here, not the stage's own: the noise-free
// frf.csv read back by spm-ident's reader is the surrogate's G_p(e^{jwT}) by a dense solve per
// frequency; the identified design model has the surrogate's lightly damped modes; the truth rows
// of Table 2 and the calibration table (both of the surrogate, not of the design model) are those
// of a plain run on the surrogate, bit for bit; the design rows are the identified model's.
// The study is shortened by --set (fewer frequencies, a small Hankel matrix, a small RC run).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "json_matrix.h"
#include "rc_study_plant.h"
#include "run_command.h"
#include "stage_runs.h"
#include "spm/ident/frf_csv.h"
#include "spm/plants/picoplus_tube.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;
using Complex = std::complex<double>;

const std::string kStudy = std::string(SPM_SOURCE_DIR) + "/studies/afm_rc/";
// The experiment noise-free (snr_db = inf) on 12 frequencies 20 Hz .. 4.9 kHz, settled for 0.1 s:
// the slowest surrogate mode (561 Hz, zeta 0.245) decays by exp(-0.1 s * 864 /s) = 3e-38.
const std::string kNoiseFree =
    " --set experiment.sine.snr_db=inf --set experiment.points=12 --set experiment.freq_min_hz=20.0"
    " --set experiment.sine.settle_time_s=0.1";
// The noise-free estimate against the closed form: the Fourier sums of ~1e4 samples round at
// ~1e-13 relative; the CSV holds 17 digits (exact round trip).
constexpr double kNoiseFreeTol = 1e-12;
// The chain's experiment: the study's (40 dB SNR, 4 blocks) on 120 frequencies from 10 Hz.
const std::string kChainExperiment = " --set experiment.points=120 --set experiment.freq_min_hz=10.0";
// spm-ident of the chain: ident.toml with a 60 x 60 Hankel matrix (the study: 200 x 200).
const std::string kChainIdent = " --set ident.hankel_rows=60 --set ident.hankel_cols=60";
// A small RC run: 50 Hz scans (N = 200) of 3 periods, no offset scan and no sweep, Table 1 and the
// margins at N = 100 on one cell and 100 frequencies, coarse grids (about 0.6 s of CPU).
const std::string kSmallRc =
    " --set 'tracking.scan_hz=[50.0]' --set tracking.trajectory_scan_hz=50.0 --set tracking.periods=3"
    " --set tracking.trajectory_periods=2 --set tracking.offset_um=0.0 --set m1_sweep.scan_hz=50.0"
    " --set m1_sweep.periods=3 --set m1_sweep.m1_max=2 --set fig9.scan_hz=50.0 --set fig9.periods=3"
    " --set analysis.grid_points=1000 --set analysis.scan_hz=100.0 --set sweep.enabled=false"
    " --set margins.grid_points=100 --set calibration.grid_points=1000 --set 'calibration.targets.table1_m2=[0]'"
    " --set 'calibration.targets.table1_cutoff_hz=[250.0]' --set 'calibration.targets.table1_stable=[1]'";
// The identified model's lightly damped modes against the surrogate's (561 Hz / 0.245, 2200 Hz /
// 0.1; discrete poles z = exp(s T)): the study identifies them to 0.1 % from 300 points at 40 dB
// (studies/afm_rc/README.md); 120 points and a 60 x 60 Hankel matrix here: 1 % of |z - 1|.
constexpr double kModeTolRel = 1e-2;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadText(path)); }

// G(e^{jwT}) = C (zI - A)^-1 B + D by a dense LU solve (no library FRF).
Complex Frf(const sim::StateSpace& g, double f_hz) {
  const Complex z = std::polar(1.0, 2.0 * std::numbers::pi * f_hz * g.ts_s);
  const Eigen::MatrixXcd zi = z * Eigen::MatrixXcd::Identity(g.A.rows(), g.A.cols()) - g.A.cast<Complex>();
  return (g.C.cast<Complex>() * zi.partialPivLu().solve(g.B.cast<Complex>()))(0, 0) + g.D(0, 0);
}

// The runs (stage_runs.h): noise_free, experiment, ident (on its frf.csv), design (on ident's
// model_g1, truth.surrogate), surrogate (the plain run).
class SpmRcStages : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { runs_ = new StageRuns("rc_stages"); }
  static void TearDownTestSuite() { delete runs_; }
  /// The folder of run `name`, running it (and the runs it reads) first if this process has not.
  static fs::path Out(const std::string& name) {
    if (runs_->Done(name)) return runs_->Folder(name);
    const std::string rc = StageBinary("spm-rc");
    const std::string config = " --config " + kStudy + "rc.toml --quiet --threads 1";
    std::string command;
    if (name == "noise_free") {
      command = rc + " experiment" + config + kNoiseFree;
    } else if (name == "experiment") {
      command = rc + " experiment" + config + kChainExperiment;
    } else if (name == "ident") {
      command = StageBinary("spm-ident") + " --config " + kStudy + "ident.toml --quiet --threads 1" + kChainIdent +
                " --set frf.file=" + (Out("experiment") / "frf.csv").string();
    } else if (name == "design") {  // as study.mk's rc stage
      command = rc + config + kSmallRc + " --set plant.model_file=" + (Out("ident") / "results.json").string() +
                " --set truth.surrogate=true --set plant.frf_file=" + (Out("experiment") / "frf.csv").string();
    } else {  // "surrogate": the plain run, designed on the surrogate itself
      command = rc + config + kSmallRc;
    }
    return runs_->Make(name, command);
  }
  static StageRuns* runs_;
};
StageRuns* SpmRcStages::runs_ = nullptr;

TEST_F(SpmRcStages, TheNoiseFreeExperimentWritesTheSurrogatesFrequencyResponseForSpmIdent) {
  const fs::path out = Out("noise_free");
  const sim::StateSpace g = plants::RcPlantDiscrete(AfmRcStudyPlant());
  const ident::FrfData frf = ident::ReadFrfCsv((out / "frf.csv").string());
  ASSERT_EQ(frf.freq_hz.size(), 12);
  ASSERT_EQ(frf.coherence.size(), 12);
  for (Eigen::Index k = 0; k < frf.freq_hz.size(); ++k) {
    const Complex expected = Frf(g, frf.freq_hz(k));
    EXPECT_LE(std::abs(frf.response(k) - expected) / std::abs(expected), kNoiseFreeTol) << frf.freq_hz(k) << " Hz";
    EXPECT_NEAR(frf.coherence(k), 1.0, kNoiseFreeTol) << frf.freq_hz(k) << " Hz";
  }
  EXPECT_GE(frf.freq_hz(0), 19.0);    // the grid asked for, up to the snap to whole periods
  EXPECT_LE(frf.freq_hz(11), 4950.0);

  // truth_model.json is that G_p(z) (the study's [plant], tests/common/rc_study_plant.h).
  const nlohmann::json truth = ReadJson(out / "truth_model.json");
  EXPECT_EQ(truth["ts_s"].get<double>(), 1e-4);
  EXPECT_LE((MatrixFromJson(truth["a"]) - g.A).norm(), 1e-14 * g.A.norm());
  EXPECT_LE((MatrixFromJson(truth["b"]) - g.B).norm(), 1e-14 * g.B.norm());
  EXPECT_LE((MatrixFromJson(truth["c"]) - g.C).norm(), 1e-14 * g.C.norm());
  const nlohmann::json results = ReadJson(out / "results.json");
  EXPECT_EQ(results["stage"], "spm-rc experiment");
  EXPECT_EQ(results["experiment"]["points"], 12);
  EXPECT_EQ(results["experiment"]["delay_samples"], 0);  // the delay is the Pade all-pass of G_p(z)
  std::vector<std::string> files;
  for (const auto& f : results["files"]) files.push_back(f["name"].get<std::string>());
  EXPECT_NE(std::find(files.begin(), files.end(), "frf.csv"), files.end());
  EXPECT_NE(std::find(files.begin(), files.end(), "truth_model.json"), files.end());
}

TEST_F(SpmRcStages, TheDesignModelIdentifiedFromTheExperimentHasTheSurrogatesLightlyDampedModes) {
  const nlohmann::json results = ReadJson(Out("design") / "results.json");
  sim::StateSpace design;
  design.A = MatrixFromJson(results["plant_model"]["a"]);
  ASSERT_EQ(design.A.rows(), 12);  // ERA order 12, no delay states
  const Eigen::VectorXcd z = design.A.eigenvalues();
  const plants::RcPlantOptions p = AfmRcStudyPlant();
  for (size_t i = 0; i < 2; ++i) {  // 561 Hz / 0.245 and 2200 Hz / 0.1
    const double w = 2.0 * std::numbers::pi * p.pole_freq_hz[i], zeta = p.pole_zeta[i];
    const Complex s(-zeta * w, w * std::sqrt(1.0 - zeta * zeta));
    const Complex z_true = std::exp(s * p.sample_time_s);
    double nearest = 1e9;
    for (Eigen::Index k = 0; k < z.size(); ++k) nearest = std::min(nearest, std::abs(z(k) - z_true));
    EXPECT_LE(nearest, kModeTolRel * std::abs(z_true - 1.0)) << p.pole_freq_hz[i] << " Hz";
  }
  EXPECT_EQ(results["plant"]["model_key"], "model_g1");
  EXPECT_NE(results["plant"]["truth"].get<std::string>().find("surrogate"), std::string::npos);
  EXPECT_NE(results["margins"]["measured_file"], nullptr);  // the margins on the measured points too
}

TEST_F(SpmRcStages, TheTruthRowsAndTheCalibrationTableAreTheSurrogatesAndTheDesignRowsTheIdentifiedModels) {
  const nlohmann::json design = ReadJson(Out("design") / "results.json");
  const nlohmann::json plain = ReadJson(Out("surrogate") / "results.json");
  // The calibration table is the surrogate's (the facts of [plant]), as in the plain run.
  ASSERT_TRUE(design.contains("calibration"));
  EXPECT_EQ(design["calibration"], plain["calibration"]);
  // Table 2: the truth rows run the same controllers on the same surrogate: equal; the linear
  // rows run on the design model: the identified model is not the surrogate to the last bit.
  const auto& rows_d = design["tracking"]["table"];
  const auto& rows_p = plain["tracking"]["table"];
  ASSERT_EQ(rows_d.size(), rows_p.size());
  int truth_rows = 0, linear_rows_differing = 0;
  for (size_t i = 0; i < rows_d.size(); ++i) {
    ASSERT_EQ(rows_d[i]["case"], rows_p[i]["case"]);
    if (rows_d[i]["plant"] == "truth") {
      ++truth_rows;
      EXPECT_EQ(rows_d[i]["e_max_pct"], rows_p[i]["e_max_pct"]) << rows_d[i]["case"];
      EXPECT_EQ(rows_d[i]["e_rms_pct"], rows_p[i]["e_rms_pct"]) << rows_d[i]["case"];
    } else if (rows_d[i]["e_max_pct"] != rows_p[i]["e_max_pct"]) {
      ++linear_rows_differing;
    }
  }
  EXPECT_EQ(truth_rows, 3);  // PID, RC, RC+leads at 50 Hz
  EXPECT_GT(linear_rows_differing, 0);
  EXPECT_EQ(design["trajectories"]["plant"], "truth");
}

}  // namespace
}  // namespace spm::test
