// spm-lqr as stages (issue 15, part 4): `spm-lqr experiment` -> spm-ident on its frf.csv ->
// `spm-lqr design` gives every number of the one-shot `spm-lqr run`, bit for bit; and the design
// stage takes a model spm-ident identified from a measured FRF (the real z-axis one) as it is. Both paths run
// here on the afm_clqr study shortened by --set (fewer excitation frequencies, a shorter
// estimator record, a coarser sweep); the expectation is the other path's output, not a stored
// number. Also: the experiment's files are what run measured and simulated on (its FRF against
// run's frf_measured.csv, its truth model against run's poles_truth, both recomputed here).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "compare_matrices.h"
#include "csv_columns.h"
#include "json_matrix.h"
#include "run_command.h"
#include "stage_runs.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;

const std::string kStudy = std::string(SPM_SOURCE_DIR) + "/studies/afm_clqr/";
// The shortening of the study for a test (each stage gets the same; about 10 s for both paths).
const std::string kFast =
    " --quiet --threads 1 --set ident.points=120 --set estimator_check.samples=2000 --set sweep.step_inc_um=1.0";
// Numbers recomputed here from a file (dB and phase from re/im; eigenvalues of A): the file holds
// 17 digits, the recomputation rounds in a different order: 1e-9 relative.
constexpr double kRecomputedTol = 1e-9;

// The input delay spm-ident finds in the real z-axis FRF (studies/afm_z_frf/README.md: 3 samples
// at 25 kHz); the design stage is told it (surrogate.delay_samples) and the recipe puts that many
// delay poles on its circle.
constexpr int kZDelaySamples = 3;
// The real z-axis FRF that z_ident identifies from (studies/afm_z_frf/ident.toml's frf.file).
const std::string kZFrf = std::string(SPM_SOURCE_DIR) + "/data/real/afm_z_axis_frf_long.csv";
// Steady state of the integral loop at the end of a setpoint's window (800 samples, the slowest
// closed-loop pole well inside the unit circle): y = y_ref and u = y_ref / G_1(1) to 1e-6.
constexpr double kSteadyStateTol = 1e-6;

// The keys of results.json that are not the design's numbers, each with its reason. Paths as
// JSON pointers; a listed path is skipped with everything below it.
const std::set<std::string> kNotCompared = {
    "/stage",               // the subcommand: "spm-lqr run" / "spm-lqr design"
    "/config",              // design's has ident.model_file and [truth] (the stage inputs)
    "/version",             // the build, not the run
    "/files",               // the manifest: run also writes frf_measured.csv (its measurement),
                            // design has none; the shared files are compared by content below
    "/ident/source",        // "identified" inside run, "model_file" in design
    "/ident/era_order",     // identification provenance: spm-ident's results have it (checked below)
    "/ident/refine_status", // ditto (spm-ident: refine.optimizer_message)
    "/ident/model_file",    // design only: where G_1 came from
    "/ident/model_key",     // design only
    "/ident/conversion",    // design only: how the given G_1 came to the design's sample time
    "/truth",               // design only: the given truth (truth.model_file) and how it was simulated
    "/margins/measured_source",  // run: its own estimate ("estimated ..."); design: the path of frf.csv
};

// Keys skipped wherever they occur: wall-clock times of a solver (differ between any two runs).
const std::set<std::string> kTimings = {"solve_time_ms"};

/// Every difference between `a` (design) and `b` (run) below `path`, except kNotCompared and kTimings:
/// keys present on one side only, and leaves that are not exactly equal (doubles by ==).
void Diff(const nlohmann::json& a, const nlohmann::json& b, const std::string& path, std::vector<std::string>& out) {
  if (kNotCompared.count(path)) return;
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (kTimings.count(key)) continue;
      if (!b.contains(key)) {
        if (!kNotCompared.count(path + "/" + key)) out.push_back(path + "/" + key + " only in design");
        continue;
      }
      Diff(value, b[key], path + "/" + key, out);
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key) && !kNotCompared.count(path + "/" + key)) out.push_back(path + "/" + key + " only in run");
    }
    return;
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i) Diff(a[i], b[i], path + "/" + std::to_string(i), out);
    return;
  }
  if (a != b) out.push_back(path + ": design " + a.dump() + ", run " + b.dump());
}

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadText(path)); }

Eigen::MatrixXd Matrix(const nlohmann::json& j) { return MatrixFromJson(j); }

// The five runs, each made on first use within this process (ctest runs every test in a process
// of its own, so a test makes only the runs it reads): run, experiment, ident (spm-ident on the
// experiment's frf.csv), design (on ident's model_g1 and the experiment's truth), design_no_truth.
class SpmLqrStages : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { runs_ = new StageRuns("lqr_stages"); }
  static void TearDownTestSuite() { delete runs_; }
  /// The folder of run `name`, running it (and the runs it reads) first if this process has not.
  static fs::path Out(const std::string& name) {
    if (runs_->Done(name)) return runs_->Folder(name);
    const std::string lqr = StageBinary("spm-lqr") + " ";
    const std::string config = " --config " + kStudy + "lqr.toml" + kFast;
    std::string command;
    if (name == "run" || name == "experiment") {
      command = lqr + name + config;
    } else if (name == "z_ident") {  // the real z-axis FRF of data/real (studies/afm_z_frf)
      command = StageBinary("spm-ident") + " --config " + std::string(SPM_SOURCE_DIR) +
                "/studies/afm_z_frf/ident.toml --quiet --threads 1";
    } else if (name == "z_design") {  // its model as is; only the recipe's delay keys follow its n_d
      command = lqr + "design" + config + " --set ident.model_file=" + (Out("z_ident") / "results.json").string() +
                " --set surrogate.delay_samples=" + std::to_string(kZDelaySamples) +
                " --set place.num_delay_on_circle=" + std::to_string(kZDelaySamples) +
                // K_lqr of this model is no LQR gain: the inverse LQR would search to its limits
                // (about 45 s), and the test reads the linear loop only.
                " --set inverse_lqr.ipopt_max_iterations=20 --set inverse_lqr.nlopt_max_evaluations=100"
                " --set clqr.cross_check=false"
                // The margins against the measurement the model was identified from (as ident.toml reads it).
                " --set ident.frf_file=" + kZFrf + " --set ident.frf.duplicates=average";
    } else if (name == "ident") {
      command = StageBinary("spm-ident") + " --config " + kStudy + "ident.toml --quiet --threads 1 --set frf.file=" +
                (Out("experiment") / "frf.csv").string();
    } else {
      command = lqr + "design" + config + " --set ident.model_file=" + (Out("ident") / "results.json").string();
      if (name == "design") {
        command += " --set truth.model_file=" + (Out("experiment") / "results.json").string() +
                   " --set ident.frf_file=" + (Out("experiment") / "frf.csv").string();
      }
    }
    return runs_->Make(name, command);
  }
  static StageRuns* runs_;
};
StageRuns* SpmLqrStages::runs_ = nullptr;

TEST_F(SpmLqrStages, TheDesignStageGivesEveryNumberAndEveryFileOfRunBitForBit) {
  const nlohmann::json design = ReadJson(Out("design") / "results.json");
  const nlohmann::json run = ReadJson(Out("run") / "results.json");
  std::vector<std::string> diffs;
  Diff(design, run, "", diffs);
  std::string text;
  for (size_t i = 0; i < diffs.size() && i < 20; ++i) text += diffs[i] + "\n";
  EXPECT_TRUE(diffs.empty()) << diffs.size() << " differences, the first:\n" << text;
  // The sections that carry the design's numbers are there on both sides (not compared vacuously).
  for (const char* key : {"model_g1", "place", "observer", "inverse_lqr", "clqr", "settling", "surrogate",
                          "written_parameters"}) {
    EXPECT_TRUE(design.contains(key)) << key;
  }
  EXPECT_EQ(design["ident"]["source"], "model_file");
  EXPECT_EQ(run["ident"]["source"], "identified");

  // Every file of the design stage has the content of run's file of that name.
  std::map<std::string, std::string> run_sha;
  for (const auto& f : run["files"]) run_sha[f["name"].get<std::string>()] = f["sha256"].get<std::string>();
  ASSERT_FALSE(design["files"].empty());
  for (const auto& f : design["files"]) {
    const std::string name = f["name"].get<std::string>();
    ASSERT_TRUE(run_sha.count(name)) << name << " not written by run";
    if (name == "controllers.h") {  // its first line names the run ("spm-lqr design" / "spm-lqr run")
      const std::string d = ReadText(Out("design") / name), r = ReadText(Out("run") / name);
      EXPECT_EQ(d.substr(d.find('\n')), r.substr(r.find('\n'))) << name;
      continue;
    }
    EXPECT_EQ(f["sha256"].get<std::string>(), run_sha[name]) << name;
  }
  // Only the measurement is run's alone (design has G_1 from a file, no FRF of its own).
  EXPECT_EQ(run_sha.size(), design["files"].size() + 1);
  EXPECT_TRUE(run_sha.count("frf_measured.csv"));
}

TEST_F(SpmLqrStages, TheExperimentWritesTheFrfThatRunMeasuresAndTheTruthThatRunSimulates) {
  const auto frf = ReadCsv(Out("experiment") / "frf.csv");
  const auto measured = ReadCsv(Out("run") / "frf_measured.csv");
  ASSERT_EQ(frf.size(), 4u);  // freq_hz, re, im, coherence
  ASSERT_EQ(frf.at("freq_hz").size(), measured.at("freq_hz").size());
  ASSERT_EQ(frf.at("freq_hz").size(), 120u);  // ident.points of kFast
  double max_mag_err_db = 0.0;
  for (size_t i = 0; i < frf.at("freq_hz").size(); ++i) {
    EXPECT_EQ(frf.at("freq_hz")[i], measured.at("freq_hz")[i]);
    const std::complex<double> g(frf.at("re")[i], frf.at("im")[i]);
    max_mag_err_db = std::max(max_mag_err_db, std::abs(20.0 * std::log10(std::abs(g)) - measured.at("mag_db")[i]));
    EXPECT_GE(frf.at("coherence")[i], 0.0);
    EXPECT_LE(frf.at("coherence")[i], 1.0);
  }
  EXPECT_LE(max_mag_err_db, kRecomputedTol);
  // spm-ident read every point, and identified with the order and refinement that run reports.
  const nlohmann::json ident = ReadJson(Out("ident") / "results.json");
  const nlohmann::json run = ReadJson(Out("run") / "results.json");
  EXPECT_EQ(ident["ident"]["data_points"], 120);
  EXPECT_EQ(ident["ident"]["era_order"], run["ident"]["era_order"]);
  EXPECT_EQ(ident["refine"]["optimizer_message"], run["ident"]["refine_status"]);

  // truth_model.json has the poles of run's truth.
  const nlohmann::json truth = ReadJson(Out("experiment") / "truth_model.json");
  EXPECT_EQ(truth["ts_s"].get<double>(), 4e-5);
  EXPECT_EQ(truth["input_delay_samples"].get<int>(), 9);
  const Eigen::VectorXcd eig = Matrix(truth["a"]).eigenvalues();
  std::vector<std::complex<double>> poles(eig.data(), eig.data() + eig.size());
  // run's poles_truth are those of A (the delay is input_delay_samples, not states).
  std::vector<std::complex<double>> run_poles;
  for (const auto& z : run["ident"]["poles_truth"]) run_poles.emplace_back(z[0].get<double>(), z[1].get<double>());
  EXPECT_TRUE(CompareComplexSets(poles, run_poles, kRecomputedTol));
  // The experiment's results.json holds the same model (the design stage reads it there).
  const nlohmann::json experiment = ReadJson(Out("experiment") / "results.json");
  EXPECT_EQ(experiment["truth_model"], truth);
}

TEST_F(SpmLqrStages, WithoutATruthTheExperimentColumnsRunOnTheIdentifiedModelAndTheSimColumnsStay) {
  const nlohmann::json alone = ReadJson(Out("design_no_truth") / "results.json");
  const nlohmann::json design = ReadJson(Out("design") / "results.json");
  // The truth is G_1 itself: its poles are G_2's (G_1 with the delay states), as the design computes them.
  EXPECT_EQ(alone["ident"]["poles_truth"].size(), design["ident"]["poles_truth"].size());
  EXPECT_EQ(alone["ident"]["max_rel_frf_error"].get<double>(), 0.0);
  // No calibration came with it: no surrogate table, and linear_sim_1 is not a fitted value.
  EXPECT_FALSE(alone.contains("surrogate"));
  EXPECT_TRUE(alone.contains("written_parameters"));
  const auto& rows = alone["settling"]["table"];
  const auto& with_truth = design["settling"]["table"];
  ASSERT_EQ(rows.size(), with_truth.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["kind"], "derived") << rows[i]["label"];
    // The "sim" rows simulate G_1 only: the same numbers with or without a truth.
    if (rows[i]["mode"] == "sim") {
      EXPECT_EQ(rows[i]["settling_time_s"], with_truth[i]["settling_time_s"]) << rows[i]["label"];
    }
  }
  EXPECT_EQ(design["settling"]["table"][0]["kind"], "fitted");  // linear_sim_1, carried calibration
}

TEST_F(SpmLqrStages, TheDesignStageDesignsOnTheModelSpmIdentIdentifiedFromTheRealZAxisFrf) {
  const nlohmann::json ident = ReadJson(Out("z_ident") / "results.json");
  const nlohmann::json design = ReadJson(Out("z_design") / "results.json");
  ASSERT_EQ(ident["ident"]["delay_samples"], kZDelaySamples);
  // The model is used as identified: the same matrices, the delay spm-ident found.
  for (const char* m : {"a", "b", "c", "d"}) EXPECT_EQ(design["model_g1"][m], ident["model_g1"][m]) << m;
  EXPECT_EQ(design["model_g1"]["input_delay_samples"], kZDelaySamples);
  // Steady state of the linear loop in simulation at the end of each setpoint's window: the
  // integrator gives y = y_ref, and u = y_ref / G_1(1) with G_1(1) = C (I - A)^-1 B (Eigen here).
  const Eigen::MatrixXd A = Matrix(ident["model_g1"]["a"]), B = Matrix(ident["model_g1"]["b"]);
  const Eigen::MatrixXd C = Matrix(ident["model_g1"]["c"]);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(A.rows(), A.cols());
  const double dc_gain = (C * (I - A).partialPivLu().solve(B))(0, 0);
  const auto step = ReadCsv(Out("z_design") / "step_response_linear.csv");
  const int window = design["settling"]["samples_per_setpoint"].get<int>();
  const auto& setpoints = design["config"]["clqr"]["setpoints_um"];
  ASSERT_EQ(step.at("t_s").size(), setpoints.size() * window);
  for (size_t j = 0; j < setpoints.size(); ++j) {
    const size_t last = (j + 1) * window - 1;
    const double y_ref = setpoints[j].get<double>();
    EXPECT_NEAR(step.at("y_sim_um")[last], y_ref, kSteadyStateTol * std::abs(y_ref)) << "move " << j + 1;
    EXPECT_NEAR(step.at("u_sim_v")[last], y_ref / dc_gain, kSteadyStateTol * std::abs(y_ref / dc_gain)) << "move " << j + 1;
  }
}

/// C (zI - A)^-1 B(:, input) + D(0, input), times z^-input_delay_samples, of a model object.
std::complex<double> TransferAt(const nlohmann::json& model, int input, std::complex<double> z) {
  const Eigen::MatrixXcd A = Matrix(model["a"]).cast<std::complex<double>>();
  const Eigen::VectorXcd b = Matrix(model["b"]).col(input).cast<std::complex<double>>();
  const Eigen::RowVectorXcd c = Matrix(model["c"]).row(0).cast<std::complex<double>>();
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(A.rows(), A.cols());
  const std::complex<double> g = (c * (z * I - A).partialPivLu().solve(b))(0) + Matrix(model["d"])(0, input);
  return g * std::pow(z, -model.value("input_delay_samples", 0));
}

/// The loop of the margins recomputed from the files: L = K G, K = -(transfer y -> u) of the
/// exported law linear.json (inputs [r; y]), G the design model G_1 z^-n_d at z = e^{j 2 pi f ts}.
std::complex<double> LoopFromFiles(const fs::path& out, const nlohmann::json& results, double f_hz) {
  const nlohmann::json law = ReadJson(out / "linear.json");
  const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f_hz * law["ts_s"].get<double>());
  return -TransferAt(law, /*y=*/1, z) * TransferAt(results["model_g1"], 0, z);
}

// The units of the margins (conventions: a number's unit in its key's suffix); counts and flags bare.
void ExpectMarginKeysWithUnits(const nlohmann::json& margins) {
  for (const char* key : {"gain_margin_db", "phase_crossover_hz", "phase_margin_deg", "gain_crossover_hz",
                          "delay_margin_s", "peak_sensitivity_db", "peak_sensitivity_hz"}) {
    EXPECT_TRUE(margins.contains(key)) << key;
  }
  for (const auto& [key, value] : margins.items()) {
    const bool bare = key == "gain_crossovers" || key == "phase_crossovers" || key == "excluded_points" || key == "violated";
    const bool unit = key.ends_with("_db") || key.ends_with("_hz") || key.ends_with("_deg") || key.ends_with("_s");
    EXPECT_TRUE(bare || unit) << key;
  }
}

// A crossing located on the model to 1e-12 relative in f (loop_margins.h); |L| there is 1 to 1e-9.
constexpr double kCrossingTol = 1e-9;

TEST_F(SpmLqrStages, TheDesignReportsTheLoopMarginsWithUnitsOnTheModelAndOnTheMeasuredFrf) {
  const fs::path out = Out("design");
  const nlohmann::json design = ReadJson(out / "results.json");
  ASSERT_TRUE(design.contains("margins"));
  const nlohmann::json& m = design["margins"];
  EXPECT_EQ(m["peak_sensitivity_limit_db"].get<double>(), 6.0);  // the [margins] default
  ASSERT_EQ(m["table"].size(), 1u);
  const nlohmann::json& row = m["table"][0];
  EXPECT_EQ(row["loop"], "linear");
  EXPECT_EQ(row["kind"], "derived");
  ExpectMarginKeysWithUnits(row["model"]);
  ExpectMarginKeysWithUnits(row["measured"]);
  EXPECT_TRUE(row["measured_disagrees"].is_boolean());
  // All 120 excitation frequencies of frf.csv lie below the Nyquist 12.5 kHz (freq_max_hz 12 kHz).
  EXPECT_EQ(m["measured_points"], 120);
  // The loop closed at unit feedback has the placed and the observer's poles (separation): its
  // spectral radius is the largest of those the place and observer sections report (the recipe
  // keeps one pole at 1 - 1e-12). 1e-9: eigenvalues of the 2 n + 1 state closed loop.
  double placed = 0.0;
  for (const auto& z : design["place"]["achieved_poles"]) placed = std::max(placed, std::hypot(z[0].get<double>(), z[1].get<double>()));
  for (const auto& z : design["observer"]["estimator_poles"]) placed = std::max(placed, std::hypot(z[0].get<double>(), z[1].get<double>()));
  EXPECT_NEAR(m["model_closed_loop_spectral_radius"].get<double>(), placed, 1e-9);
  // |L| = 1 at the worst gain crossover, recomputed from the exported law and G_1.
  const double fc_hz = row["model"]["gain_crossover_hz"].get<double>();
  EXPECT_NEAR(std::abs(LoopFromFiles(out, design, fc_hz)), 1.0, kCrossingTol);
  // The peak of |S| on the measured points, recomputed from frf.csv and the exported law.
  const auto frf = ReadCsv(Out("experiment") / "frf.csv");
  double peak_db = -1e300, peak_hz = 0.0;
  for (size_t i = 0; i < frf.at("freq_hz").size(); ++i) {
    const double f = frf.at("freq_hz")[i];
    const std::complex<double> l =
        -TransferAt(ReadJson(out / "linear.json"), 1,
                    std::polar(1.0, 2.0 * std::numbers::pi * f * design["model_g1"]["ts_s"].get<double>())) *
        std::complex<double>(frf.at("re")[i], frf.at("im")[i]);
    const double s_db = -20.0 * std::log10(std::abs(1.0 + l));
    if (s_db > peak_db) peak_db = s_db, peak_hz = f;
  }
  EXPECT_NEAR(row["measured"]["peak_sensitivity_db"].get<double>(), peak_db, kRecomputedTol * std::abs(peak_db));
  EXPECT_EQ(row["measured"]["peak_sensitivity_hz"].get<double>(), peak_hz);
}

TEST_F(SpmLqrStages, TheDesignOnTheRealZAxisModelReportsItsMarginsOnTheMeasuredZAxisFrf) {
  const fs::path out = Out("z_design");
  const nlohmann::json design = ReadJson(out / "results.json");
  const nlohmann::json& row = design["margins"]["table"][0];
  ExpectMarginKeysWithUnits(row["model"]);
  ExpectMarginKeysWithUnits(row["measured"]);
  // The measured file's points up to the Nyquist 12.5 kHz (its 230 Hz repeat averaged into one).
  std::ifstream in(kZFrf);
  std::set<double> below;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line.rfind("freq_hz", 0) == 0) continue;  // comments, header
    const double f = std::stod(line.substr(0, line.find(',')));
    if (f > 0.0 && f <= 12500.0) below.insert(f);
  }
  EXPECT_EQ(design["margins"]["measured_points"].get<size_t>(), below.size());
  ASSERT_FALSE(row["model"]["gain_crossover_hz"].is_null());
  EXPECT_NEAR(std::abs(LoopFromFiles(out, design, row["model"]["gain_crossover_hz"].get<double>())), 1.0, kCrossingTol);
  EXPECT_TRUE(row["measured_disagrees"].is_boolean());
}

}  // namespace
}  // namespace spm::test
