// spm-preview on a model file (issue 15, parts 1 and 3): model.<axis>.model_file / model_key for
// any axis name, continuous files in seconds converted to the study's ms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <tuple>
#include <complex>
#include <fstream>
#include <vector>
#include <nlohmann/json.hpp>

#include "c_loop.h"
#include "csv_columns.h"
#include "run_command.h"
#include "spm/pipeline/json_io.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"

namespace spm::test {
namespace {

// The x model of the stm_preview study (studies/stm_preview/preview.toml [model.x], eq. (26) of
// Zou & Devasia 2004), s in rad/ms.
const char* const kModelX = R"([model.x]
gain = 29.28
zeros = [[9.274, 41.659], [9.274, -41.659], [-2.484, 30.434], [-2.484, -30.434]]
poles = [[-0.188, 31.326], [-0.188, -31.326], [-0.857, 24.570], [-0.857, -24.570], [-7.263, 0.0], [-3.198, 0.0]]
)";
// The rest of a small analyze run: the study's weights and raster, a short root locus and sweep.
const char* const kRest = R"(
[weights]
rho = 0.0025
r_zero_rad_per_ms = 4.0
r_pole_rad_per_ms = 80.0
[trajectory]
scan_rate_hz = 250.0
scan_size_angstrom = 20.0
lines = 32
samples_per_period = 4000
[preview]
tp_ms = [0.24, 0.26, 1.0, 4.0]
cases_ms = [4.0]
[root_locus]
num_rho = 4
max_refine_depth = 0
)";
// Scaling time by 1000 (s <-> ms) is exact in the model but rounds A, B once each way: results
// of the ZPK axis and of the file axis agree to rounding of a 6-state eigenproblem.
constexpr double kSameModelTol = 1e-9;
// Sec. IV-B prints the poles to 3 decimals from a model printed to 3-4 decimals (as test_spm_preview).
constexpr double kPaperPoleTol = 1e-3;

// Issue 15 part 2: the STM models discretized by ZOH at a fine rate give E_i(T_p) within 0.01 of
// the continuous path at the T_p that are whole numbers of samples.
constexpr double kDiscreteCrossCheckTol = 0.01;
// The raster's own sample time: 1 / (250 Hz * 4000 samples) = 1 us (kRest [trajectory]).
constexpr double kRasterSampleTimeS = 1e-6;
// A model at 2 us converted to 1 us (ZOH inverse by the matrix logarithm, ZOH at 1 us) against
// the same continuous model sampled at 1 us directly. In exact arithmetic they are equal: every
// pole has |Im s| ts = 0.06 rad << pi, so the principal logarithm is the ZOH inverse, and the
// delay of 1 sample at 2 us is 2 whole samples at 1 us. What remains is the rounding of logm and
// expm of a 7 x 7 matrix (about 1e-12 relative) amplified by the inverse's conditioning (its
// unstable poles lie about 2e-4 outside the unit circle at 1 us): far below 1e-6.
constexpr double kResampledTol = 1e-6;
// Issue 15 part 6: the exported preview inverse, run by the test's own loop, reproduces the
// stage's u~ to 1e-9 of its peak (the CSV and the controller file keep 17 digits).
constexpr double kExportedInputTol = 1e-9;
// The C loop of the exported header (c_loop/preview_loop.c) in float: 24 bits (6e-8 relative per
// operation) over 261 taps and the 7-state causal part whose poles sit near z = 1 at 1 us (seen:
// 3.5e-6 of the peak); 1e-3 leaves a factor of 300 and still says the float variant is usable.
constexpr double kFloatRelBound = 1e-3;
const std::string kPreviewLoopSource = std::string(SPM_SOURCE_DIR) + "/tests/pipelines/c_loop/preview_loop.c";

/// The x model realized from its ZPK with the time in seconds (A, B times 1000: s in rad/s),
/// continuous (ts_s = 0), as a model object of the conventions.
sim::StateSpace GxInSeconds() {
  const std::vector<std::complex<double>> zeros = {{9.274, 41.659}, {9.274, -41.659}, {-2.484, 30.434}, {-2.484, -30.434}};
  const std::vector<std::complex<double>> poles = {{-0.188, 31.326}, {-0.188, -31.326}, {-0.857, 24.570},
                                                   {-0.857, -24.570}, {-7.263, 0.0},    {-3.198, 0.0}};
  sim::StateSpace g = sim::ZpkToStateSpace(sim::Zpk{zeros, poles, 29.28, 0.0});
  g.A *= 1000.0;
  g.B *= 1000.0;
  return g;
}

nlohmann::ordered_json ModelXInSeconds() { return pipeline::ModelToJson(GxInSeconds()); }

/// max_k |a_k - b_k| over the shorter of the two.
double MaxAbsDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

std::vector<double> Numbers(const std::string& text) {
  std::vector<double> v;
  std::istringstream in(text);
  for (double x; in >> x;) v.push_back(x);
  return v;
}

class SpmPreviewModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("preview_mf_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void Write(const std::string& name, const std::string& text) { std::ofstream(scratch_ / name) << text; }
  /// analyze on the x model ZOH-sampled at the raster's 1 us with 2 samples of input delay (a
  /// discrete axis z), one preview case and the inverse exported at 260 samples (0.26 ms).
  CommandResult AnalyzeExported() {
    sim::StateSpace g = sim::C2dZoh(GxInSeconds(), kRasterSampleTimeS);
    g.input_delay_samples = 2;  // folded into the taps: the causal part runs on r(k) itself
    Write("g.json", pipeline::ModelToJson(g).dump());
    return Analyze(std::string("[model.z]\nmodel_file = \"g.json\"\nmodel_key = \"\"\n") + kRest,
                   " --set 'preview.cases_ms=[0.26]' --set export.tp_samples=260");
  }
  CommandResult Analyze(const std::string& toml_text, const std::string& extra_args = "") {
    Write("preview.toml", toml_text);
    return RunCommand(StageBinary("spm-preview") + " analyze --config " + (scratch_ / "preview.toml").string() +
                          " --quiet --out " + (scratch_ / "out").string() + extra_args,
                      scratch_);
  }
  nlohmann::json Results() const { return nlohmann::json::parse(ReadText(scratch_ / "out" / "results.json")); }
  std::filesystem::path scratch_;
};

double MaxRelativeDifference(const nlohmann::json& a, const nlohmann::json& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    const std::complex<double> za{a[i][0].get<double>(), a[i][1].get<double>()};
    const std::complex<double> zb{b[i][0].get<double>(), b[i][1].get<double>()};
    worst = std::max(worst, std::abs(za - zb) / std::max(1.0, std::abs(zb)));
  }
  return worst;
}

TEST_F(SpmPreviewModelFile, AContinuousModelFileInSecondsGivesTheInverseOfItsZpkInMilliseconds) {
  Write("gx_s.json", ModelXInSeconds().dump());
  const auto r = Analyze(std::string(kModelX) + "[model.z]\nmodel_file = \"gx_s.json\"\nmodel_key = \"\"\n" + kRest);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = Results();
  EXPECT_LT(MaxRelativeDifference(j["optinv"]["z"]["poles_rad_per_ms"], j["optinv"]["x"]["poles_rad_per_ms"]),
            kSameModelTol);
  const auto& sx = j["preview"]["x"]["sweep"];
  const auto& sz = j["preview"]["z"]["sweep"];
  ASSERT_EQ(sz.size(), 4u);
  for (size_t k = 0; k < sz.size(); ++k) {
    EXPECT_EQ(sz[k]["tp_ms"], sx[k]["tp_ms"]);
    EXPECT_NEAR(sz[k]["e_i"].get<double>(), sx[k]["e_i"].get<double>(), kSameModelTol);
  }
  EXPECT_EQ(j["model_source"]["z"]["ts_s"], 0.0);
  EXPECT_NE(j["model_source"]["z"]["time_scaling"].get<std::string>().find("A / 1000"), std::string::npos);
  EXPECT_FALSE(j["model_source"].contains("x"));  // the ZPK axis is as before
  EXPECT_FALSE(j.contains("trajectories"));       // no y axis
}

TEST_F(SpmPreviewModelFile, AResultsFileIsReadAtTheDefaultKeyModelG1) {
  Write("ident_results.json", nlohmann::ordered_json{{"stage", "spm-ident"}, {"model_g1", ModelXInSeconds()}}.dump());
  const auto r = Analyze(std::string("[model.z]\nmodel_file = \"ident_results.json\"\n") + kRest);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = Results();
  EXPECT_EQ(j["model_source"]["z"]["model_key"], "model_g1");
  // Sec. IV-B prints the unstable poles of G_opt,x to 3 decimals: 0.202 +- 31.327i, 1.0488 +- 24.645i.
  const auto& unstable = j["optinv"]["z"]["unstable_poles_rad_per_ms"];
  for (const std::complex<double> paper : {std::complex<double>{0.202, 31.327}, {1.0488, 24.645}}) {
    double best = 1e300;
    for (const auto& p : unstable) best = std::min(best, std::abs(std::complex<double>{p[0], p[1]} - paper));
    EXPECT_LT(best, kPaperPoleTol) << paper;
  }
}

TEST_F(SpmPreviewModelFile, AZohDiscretizedStmModelGivesTheContinuousPreviewErrorsAtWholeSamples) {
  // G_x of eq. (26) in seconds, sampled by ZOH at the raster's 1 us, handed over as a model file.
  const sim::StateSpace g_d = sim::C2dZoh(GxInSeconds(), kRasterSampleTimeS);
  Write("gx_d.json", pipeline::ModelToJson(g_d).dump());
  // Lemma 4's rho -> 0 limits in z include the ZOH sampling zero near z = -1 and its mirror, where
  // |G|^2 q ~ 1e-13: they are reached only for rho far below that (1e-16 leaves 0.98 relative).
  const auto r = Analyze(std::string(kModelX) + "[model.z]\nmodel_file = \"gx_d.json\"\nmodel_key = \"\"\n" + kRest,
                         " --set root_locus.lemma4_rho_small=1e-24");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = Results();
  const auto& sx = j["preview"]["x"]["sweep"];
  const auto& sz = j["preview"]["z"]["sweep"];
  ASSERT_EQ(sz.size(), sx.size());
  for (size_t k = 0; k < sz.size(); ++k) {
    const double tp_ms = sx[k]["tp_ms"].get<double>();  // 0.24, 0.26, 1, 4 ms: whole samples of 1 us
    EXPECT_EQ(sz[k]["tp_samples"].get<int>(), std::lround(tp_ms * 1e-3 / kRasterSampleTimeS)) << tp_ms;
    EXPECT_NEAR(sz[k]["tp_ms"].get<double>(), tp_ms, 1e-12) << tp_ms;
    EXPECT_NEAR(sz[k]["e_i"].get<double>(), sx[k]["e_i"].get<double>(), kDiscreteCrossCheckTol) << tp_ms;
  }
  // The unstable poles of G_opt as ln(z) / h are those of the continuous path (Sec. IV-B).
  EXPECT_LT(MaxRelativeDifference(j["optinv"]["z"]["unstable_poles_equivalent_rad_per_ms"],
                                  j["optinv"]["x"]["unstable_poles_rad_per_ms"]),
            kDiscreteCrossCheckTol);
  EXPECT_EQ(j["optinv"]["z"]["delay_samples"], 0);
  // The root locus in z ends at Lemma 4's points (zeros of G_1, G~_1, Q, poles of R_o as rho -> 0;
  // poles of G_1, G~_1, Q, zeros of R_o as rho -> inf), as the continuous one (1e-3, report trend).
  EXPECT_LT(j["root_locus"]["z"]["lemma4_start_limit"]["max_distance"].get<double>(), 1e-3);
  EXPECT_LT(j["root_locus"]["z"]["lemma4_end_limit"]["max_distance"].get<double>(), 1e-3);
}

TEST_F(SpmPreviewModelFile, ADiscreteModelAtTwiceTheReferenceSampleTimeGivesTheErrorsOfTheDirectDiscretization) {
  sim::StateSpace g_2us = sim::C2dZoh(GxInSeconds(), 2.0 * kRasterSampleTimeS);
  g_2us.input_delay_samples = 1;
  sim::StateSpace g_1us = sim::C2dZoh(GxInSeconds(), kRasterSampleTimeS);
  g_1us.input_delay_samples = 2;
  Write("g_2us.json", pipeline::ModelToJson(g_2us).dump());
  Write("g_1us.json", pipeline::ModelToJson(g_1us).dump());
  const auto r = Analyze(std::string("[model.a]\nmodel_file = \"g_2us.json\"\nmodel_key = \"\"\n") +
                         "[model.b]\nmodel_file = \"g_1us.json\"\nmodel_key = \"\"\n" + kRest);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = Results();
  const auto& conv = j["model_source"]["a"]["resample"];
  EXPECT_EQ(conv["from_ts_s"].get<double>(), 2.0 * kRasterSampleTimeS);
  EXPECT_EQ(conv["to_ts_s"].get<double>(), kRasterSampleTimeS);
  EXPECT_EQ(conv["delay_samples"], 2);  // 1 sample of 2 us = 2 samples of 1 us, nothing dropped
  EXPECT_NEAR(conv["residual_delay_s"].get<double>(), 0.0, 1e-18);
  // The FRF error compares the two ZOH models themselves up to the 2 us model's Nyquist (250 kHz),
  // where its sampling zero at z = -1 makes |G_a| small: reported, large in relative terms there,
  // and no measure of the continuous model recovered (the sweep below is).
  EXPECT_TRUE(std::isfinite(conv["frf_error_max_rel"].get<double>()));
  EXPECT_GT(conv["frf_grid_points"].get<int>(), 0);
  EXPECT_FALSE(j["model_source"]["b"].contains("resample"));  // already on the reference's grid
  EXPECT_EQ(j["optinv"]["a"]["delay_samples"], 2);
  EXPECT_EQ(j["optinv"]["a"]["sample_time_ms"].get<double>(), j["optinv"]["b"]["sample_time_ms"].get<double>());
  const auto& sa = j["preview"]["a"]["sweep"];
  const auto& sb = j["preview"]["b"]["sweep"];
  ASSERT_EQ(sa.size(), 4u);
  ASSERT_EQ(sb.size(), 4u);
  for (size_t k = 0; k < sa.size(); ++k) {
    EXPECT_EQ(sa[k]["tp_samples"], sb[k]["tp_samples"]);
    EXPECT_NEAR(sa[k]["e_i"].get<double>(), sb[k]["e_i"].get<double>(), kResampledTol) << k;
  }
}

/// u(k) = sum_i taps[i] r(k + i) + [G_c r](k) of docs/CONTROLLERS.md (kind preview_inverse) on the
/// periodic reference r (indices mod N), from rest, repeated until one period's inputs change by
/// less than 1e-13 of their peak (the causal part's transient died out); returns that period.
Eigen::VectorXd RunPreviewInverse(const std::vector<double>& taps, const sim::StateSpace& gc,
                                  const std::vector<double>& r) {
  const size_t n = r.size();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(gc.NumStates());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  constexpr int kMaxPeriods = 2000;
  for (int period = 0; period < kMaxPeriods; ++period) {
    const Eigen::VectorXd previous = u;
    for (size_t k = 0; k < n; ++k) {
      double uk = (gc.C * x)(0) + gc.D(0, 0) * r[k];
      for (size_t i = 0; i < taps.size(); ++i) uk += taps[i] * r[(k + i) % n];
      x = gc.A * x + gc.B * r[k];
      u(static_cast<Eigen::Index>(k)) = uk;
    }
    if (period > 0 && (u - previous).cwiseAbs().maxCoeff() < 1e-13 * u.cwiseAbs().maxCoeff()) break;
  }
  return u;
}

TEST_F(SpmPreviewModelFile, TheExportedPreviewInverseRunOnTheReferenceGivesTheStagesFinitePreviewInput) {
  const auto r = AnalyzeExported();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = Results();
  ASSERT_EQ(j["controllers"].size(), 1u);
  EXPECT_EQ(j["controllers"][0]["kind"], "preview_inverse");
  EXPECT_TRUE(std::filesystem::exists(scratch_ / "out" / "controllers.h"));
  const auto file = nlohmann::json::parse(ReadText(scratch_ / "out" / j["controllers"][0]["file"].get<std::string>()));
  EXPECT_EQ(file["preview_samples"], 260);  // 0.26 ms of 1 us
  const std::vector<double> taps = file["fir_taps"].get<std::vector<double>>();
  ASSERT_EQ(taps.size(), 261u);
  const sim::StateSpace gc = pipeline::ModelFromJson(file["causal"], "causal");
  EXPECT_EQ(gc.ts_s, kRasterSampleTimeS);
  const auto csv = ReadCsv(scratch_ / "out" / "inputs_z.csv");
  const Eigen::VectorXd u = RunPreviewInverse(taps, gc, csv.at("y_des_angstrom"));
  const std::vector<double>& u_stage = csv.at("u_tp_0.26ms_v");
  ASSERT_EQ(u_stage.size(), static_cast<size_t>(u.size()));
  double peak = 0.0, worst = 0.0;
  for (size_t k = 0; k < u_stage.size(); ++k) {
    peak = std::max(peak, std::abs(u_stage[k]));
    worst = std::max(worst, std::abs(u(static_cast<Eigen::Index>(k)) - u_stage[k]));
  }
  EXPECT_LT(worst, kExportedInputTol * peak);
  // The export's E_i is the [preview] case's at the same preview.
  EXPECT_EQ(j["preview"]["z"]["export"]["tp_samples"], 260);
  EXPECT_EQ(j["preview"]["z"]["export"]["e_i"], j["preview"]["z"]["cases"]["0.26ms"]["e_i"]);
}

// Issue 15 part 6: the controllers.h of the run compiles as C99 and C++17 (-Wall -Werror), and
// c_loop/preview_loop.c, the FIR taps of the anticausal part plus the causal part run on the
// periodic reference (docs/CONTROLLERS.md, preview_inverse), gives the stage's u~ of the same
// preview (inputs_z.csv u_tp_0.26ms_v) to 1e-9 of its peak in double; the float deviation is printed.
TEST_F(SpmPreviewModelFile, TheExportedPreviewInverseHeaderRunByACLoopGivesTheStagesFinitePreviewInput) {
  const auto r = AnalyzeExported();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string cc = FindProgram({"cc", "gcc", "clang"}, scratch_);
  const std::string cxx = FindProgram({"c++", "g++", "clang++"}, scratch_);
  if (cc.empty() && cxx.empty()) GTEST_SKIP() << "no C or C++ compiler on PATH (cc, gcc, clang, c++, g++)";
  const auto csv = ReadCsv(scratch_ / "out" / "inputs_z.csv");
  std::string input;
  char buf[64];
  for (double y : csv.at("y_des_angstrom")) {
    std::snprintf(buf, sizeof buf, "%.17g\n", y);
    input += buf;
  }
  const std::vector<double>& u_stage = csv.at("u_tp_0.26ms_v");
  double peak = 0.0;
  for (double u : u_stage) peak = std::max(peak, std::abs(u));
  const std::string law = " -DSPM_LAW=preview_preview_inverse_z";
  for (const auto& [compiler, flags, tag] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {cc, "-std=c99", "c99"}, {cxx, "-x c++ -std=c++17", "cxx17"}}) {
    if (compiler.empty()) continue;
    const std::vector<double> u =
        Numbers(CompileAndRunC(kPreviewLoopSource, scratch_ / "out", scratch_, compiler, flags + law, input, tag));
    ASSERT_EQ(u.size(), u_stage.size()) << tag;
    EXPECT_LE(MaxAbsDifference(u, u_stage), kExportedInputTol * peak) << tag;
  }
  const std::string any = cc.empty() ? cxx : cc;
  const std::vector<double> uf = Numbers(CompileAndRunC(
      kPreviewLoopSource, scratch_ / "out", scratch_, any,
      (cc.empty() ? "-x c++ -std=c++17" : "-std=c99") + law + " -DSPM_CONTROLLERS_FLOAT", input, "float"));
  ASSERT_EQ(uf.size(), u_stage.size());
  const double du = MaxAbsDifference(uf, u_stage);
  std::printf("preview_inverse single precision (SPM_CONTROLLERS_FLOAT): max |u - u_stage| = %.3g V (%.3g of the "
              "peak); stated bound %.0e of the peak\n",
              du, du / peak, kFloatRelBound);
  EXPECT_LE(du, kFloatRelBound * peak);
}

}  // namespace
}  // namespace spm::test
