// spm-lqr run end to end on the afm_clqr study (Braker & Pao): the results keys of the issue, the
// placement and observer checked independently of the stage (Eigen eigenvalues, a Riccati
// difference iteration), settling read back from the CSV, and the bad inputs (exit code, one
// line, nothing written).
#include <gtest/gtest.h>

#include <cstdio>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <complex>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "compare_matrices.h"
#include "csv_columns.h"
#include "json_matrix.h"
#include "run_command.h"

namespace spm::test {
namespace {

const std::string kToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_clqr/lqr.toml";
// Issue: achieved closed-loop eigenvalues match the requested ones to 1e-6 relative.
constexpr double kPlacementTol = 1e-6;
// The Riccati difference iteration converges linearly; 1e-7 relative on L_1 is far above its
// stopping point (1e-14 change) and far below any design-relevant difference.
constexpr double kObserverTol = 1e-7;
// Issue: KKT residual and constraint satisfaction to 1e-8.
constexpr double kClqrTol = 1e-8;
// Issue: the two QP paths agree to 1e-6 (both solved to a 1e-8 KKT residual).
constexpr double kAgreementTol = 1e-6;
// Issue: delay-structured and full estimator equal to 1e-12.
constexpr double kEstimatorTol = 1e-12;
constexpr double kTs = 4e-5;

Eigen::MatrixXd M(const nlohmann::json& j) { return MatrixFromJson(j); }
Eigen::VectorXd V(const nlohmann::json& j) { return VectorFromJson(j); }
std::vector<std::complex<double>> Cs(const nlohmann::json& j) { return ComplexListFromJson(j); }

class SpmLqr : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new std::filesystem::path(FreshTempDir("lqr_study"));
    const auto t0 = std::chrono::steady_clock::now();
    result_ = new CommandResult(RunCommand(StageBinary("spm-lqr") + " run --config " + kToml +
                                               " --quiet --set estimator_check.samples=5000 --set sweep.step_inc_um=0.5 --out " +
                                               (*scratch_ / "out").string(),
                                           *scratch_));
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (result_->exit_code == 0) {
      results_ = new nlohmann::json(nlohmann::json::parse(ReadText(*scratch_ / "out" / "results.json")));
    }
  }
  static void TearDownTestSuite() {
    delete scratch_;
    delete result_;
    delete results_;
  }
  void SetUp() override {
    ASSERT_EQ(result_->exit_code, 0) << result_->err;
    ASSERT_NE(results_, nullptr);
  }
  static const nlohmann::json& J() { return *results_; }
  static std::filesystem::path* scratch_;
  static CommandResult* result_;
  static nlohmann::json* results_;
  static double seconds_;
};
std::filesystem::path* SpmLqr::scratch_ = nullptr;
CommandResult* SpmLqr::result_ = nullptr;
nlohmann::json* SpmLqr::results_ = nullptr;
double SpmLqr::seconds_ = 0.0;

TEST_F(SpmLqr, TheStudyRunsQuietlyAndFastAndWritesEveryKeyOfTheIssue) {
  EXPECT_TRUE(result_->err.empty()) << result_->err;
  // The study's speed (< 60 s) is a benchmark target, not asserted here (sanitizer builds are slower).
  std::printf("spm-lqr run took %.1f s\n", seconds_);
  const auto& j = J();
  EXPECT_EQ(j["stage"], "spm-lqr run");
  for (const char* p : {"/model_g1", "/model_g2", "/place/k", "/place/requested_poles", "/place/achieved_poles",
                        "/observer/l1", "/observer/dare_residual", "/inverse_lqr/q", "/inverse_lqr/r",
                        "/inverse_lqr/k_residual_rel", "/clqr/moves", "/settling/table", "/slew_threshold_um",
                        "/surrogate/table"}) {
    EXPECT_TRUE(j.contains(nlohmann::json::json_pointer(p))) << p;
  }
  EXPECT_EQ(j["model_g1"]["a"].size(), 12u);
  EXPECT_EQ(j["model_g2"]["a"].size(), 21u);
  EXPECT_EQ(j["place"]["k"].size(), 1u);
  EXPECT_EQ(j["place"]["k"][0].size(), 22u);
  // settling.table: 2 controllers x 2 modes x 2 moves, null only where never settled.
  ASSERT_EQ(j["settling"]["table"].size(), 8u);
  for (const auto& row : j["settling"]["table"]) {
    EXPECT_TRUE(row["controller"] == "linear" || row["controller"] == "clqr");
    EXPECT_TRUE(row["mode"] == "sim" || row["mode"] == "experiment");
    EXPECT_TRUE(row["move"] == 1 || row["move"] == 2);
    EXPECT_TRUE(row["settling_time_s"].is_null() || row["settling_time_s"].is_number());
  }
  for (const char* f : {"step_response_linear.csv", "step_response_clqr.csv", "pole_zero_g3.csv",
                        "bode_ident_vs_truth.csv", "slew_sweep.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(*scratch_ / "out" / f)) << f;
  }
}

// Eigenvalues of Phi_aug - Gamma_aug K_aug with G_3 of eqs. (11)-(12) built here from a results'
// model_g2 and place.k (Eigen), independently of the stage's placement code.
std::vector<std::complex<double>> ClosedLoopPolesOfG3(const nlohmann::json& j) {
  const Eigen::MatrixXd Phi = M(j["model_g2"]["a"]), Gamma = M(j["model_g2"]["b"]), H = M(j["model_g2"]["c"]);
  const int n = Phi.rows();
  Eigen::MatrixXd Pa = Eigen::MatrixXd::Zero(n + 1, n + 1), Ga = Eigen::MatrixXd::Zero(n + 1, 1);
  Pa(0, 0) = 1.0;
  Pa.block(0, 1, 1, n) = H;
  Pa.block(1, 1, n, n) = Phi;
  Ga.block(1, 0, n, 1) = Gamma;
  const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(Pa - Ga * M(j["place"]["k"])).eigenvalues();
  return {eig.data(), eig.data() + eig.size()};
}

TEST_F(SpmLqr, PlacedGainGivesTheRequestedPolesOnTheIdentifiedG3) {
  EXPECT_TRUE(CompareComplexSets(ClosedLoopPolesOfG3(J()), Cs(J()["place"]["requested_poles"]), kPlacementTol));
  EXPECT_TRUE(J()["place"]["eigenvector_condition"].get<double>() > 1.0);
  // The recipe: 8 delay poles on |z| = 0.5 and one at the origin.
  int on_circle = 0, at_origin = 0;
  for (const auto& z : Cs(J()["place"]["requested_poles"])) {
    on_circle += std::abs(std::abs(z) - 0.5) < 1e-12;
    at_origin += std::abs(z) < 1e-12;
  }
  EXPECT_EQ(on_circle, 8);
  EXPECT_EQ(at_origin, 1);
}

TEST_F(SpmLqr, ObserverGainEqualsTheRiccatiDifferenceIterationOfTheDualProblem) {
  // Dual LQR of Sec. III-B: Q = 55.5 C^T C, R = 1 on (A^T, C^T). P_{k+1} = A P A^T - A P C^T
  // (1 + C P C^T)^-1 C P A^T + Q from P_0 = Q converges to the stabilizing solution.
  const Eigen::MatrixXd A = M(J()["model_g1"]["a"]), C = M(J()["model_g1"]["c"]);
  const Eigen::MatrixXd Q = 55.5 * C.transpose() * C;
  Eigen::MatrixXd P = Q;
  for (int it = 0; it < 200000; ++it) {
    const double s = 1.0 + (C * P * C.transpose())(0, 0);
    const Eigen::MatrixXd next = A * P * A.transpose() - (A * P * C.transpose()) * (C * P * A.transpose()) / s + Q;
    const double change = (next - P).norm() / next.norm();
    P = next;
    if (change < 1e-14) break;
  }
  const Eigen::VectorXd L1 = (A * P * C.transpose()) / (1.0 + (C * P * C.transpose())(0, 0));
  EXPECT_TRUE(CompareMatrices(V(J()["observer"]["l1"]), L1, kObserverTol));
  EXPECT_LT(J()["observer"]["dare_residual"].get<double>(), 1e-10);
  EXPECT_LT(J()["observer"]["structured_vs_full_max_rel_diff"].get<double>(), kEstimatorTol);
  // Multiply counts of Sec. III-A: (13) n^2 + 2n with n = 21; (19)-(20) n_s^2 + 2 n_s with n_s = 12.
  EXPECT_EQ(J()["observer"]["multiplies_full"], 21 * 21 + 2 * 21);
  EXPECT_EQ(J()["observer"]["multiplies_structured"], 12 * 12 + 2 * 12);
}

TEST_F(SpmLqr, SettlingTimesReadBackFromTheStepResponseCsv) {
  const auto cols = ReadCsv(*scratch_ / "out" / "step_response_linear.csv");
  const auto& t = cols.at("t_s");
  const auto& y = cols.at("y_sim_um");
  const auto& lo = cols.at("band_lo_um");
  const auto& hi = cols.at("band_hi_um");
  ASSERT_EQ(t.size(), 1600u);
  // First move: samples 0..799; settled after the last sample outside the band.
  int last_out = -1;
  for (int k = 0; k < 800; ++k)
    if (y[k] < lo[k] || y[k] > hi[k]) last_out = k;
  double table = -1.0;
  for (const auto& row : J()["settling"]["table"])
    if (row["controller"] == "linear" && row["mode"] == "sim" && row["move"] == 1) table = row["settling_time_s"];
  // The stage interpolates the crossing between samples last_out and last_out + 1.
  EXPECT_GE(table, t[last_out] - 1e-12);
  EXPECT_LE(table, t[last_out] + kTs + 1e-12);
}

// Table I, the fitted row against the paper's value in the TOML [paper.table1]: the linear
// settling is the calibration target of real_pole_hz (2 %). The other rows are predictions of the
// surrogate (README: calibration and prediction sets): reported, not asserted.
TEST_F(SpmLqr, TableOneFittedRowIsThePapersValue) {
  const auto& paper = J()["config"]["paper"]["table1"];
  for (const auto& row : J()["settling"]["table"]) {
    if (row["label"] != "linear_sim_1") continue;
    ASSERT_TRUE(row["settling_time_s"].is_number());
    EXPECT_NEAR(row["settling_time_s"].get<double>(), paper["linear_sim_1"].get<double>(),
                0.02 * paper["linear_sim_1"].get<double>());
  }
}

// What each Table I row is (issue 13): the calibration target of real_pole_hz (linear_sim_1) is
// fitted, with the key it was tuned to; with no [fitted_offline] rows (real_zero_hz assumed) every
// other row is derived from the fitted surrogate. The targets of the constrained-LQR facts are the
// study's [paper.table1] values, not numbers in the code.
TEST_F(SpmLqr, TableOneRowsSayWhichAreFittedAndTheTargetsComeFromThePaperSection) {
  const auto& paper = J()["config"]["paper"]["table1"];
  for (const auto& row : J()["settling"]["table"]) {
    const std::string label = row["label"];
    if (label == "linear_sim_1") {
      EXPECT_EQ(row["kind"], "fitted");
      EXPECT_EQ(row["fitted_key"], "surrogate.calibration.target_settling_s");
    } else {
      EXPECT_EQ(row["kind"], "derived") << label;
    }
  }
  std::map<std::string, const nlohmann::json*> facts;
  for (const auto& row : J()["surrogate"]["table"]) facts[row["id"]] = &row;
  EXPECT_EQ((*facts.at("fact_1"))["kind"], "fitted");
  EXPECT_EQ((*facts.at("fact_2"))["kind"], "derived");  // D(z) of eq. (1): checked, not fitted
  EXPECT_EQ((*facts.at("fact_3"))["fitted_key"], "surrogate.calibration.target_threshold_um");
  EXPECT_EQ((*facts.at("fact_6"))["target"].get<double>(), paper["clqr_sim_1"].get<double>());
  EXPECT_EQ((*facts.at("fact_7"))["target"].get<double>(), paper["clqr_sim_2"].get<double>());
}

// The overshoot of the linear design's first move, recomputed from the step-response figure data:
// the largest excursion beyond 7 um in % of the move.
TEST_F(SpmLqr, TheLinearOvershootIsTheLargestExcursionOfTheStepResponse) {
  const auto cols = ReadCsv(*scratch_ / "out" / "step_response_linear.csv");
  const auto& y = cols.at("y_sim_um");
  const double to = J()["config"]["clqr"]["setpoints_um"][0].get<double>();
  double worst = 0.0;
  for (int k = 0; k < 800; ++k) worst = std::max(worst, 100.0 * (y[k] - to) / to);
  for (const auto& row : J()["settling"]["table"]) {
    // The CSV holds the values to 17 significant digits: 1e-9 relative.
    if (row["label"] == "linear_sim_1") {
      EXPECT_NEAR(row["overshoot_pct"].get<double>(), worst, 1e-9 * worst);
    }
  }
}

// The per-kind pole-zero CSVs of the report: every stable pole of G_1 (12, |z| < 1) is in kind 0,
// nothing beyond |z| = 1.5 anywhere.
TEST_F(SpmLqr, PoleZeroKindCsvsHoldThePolesAndNoFarValues) {
  for (int k = 0; k < 4; ++k) {
    const auto cols = ReadCsv(*scratch_ / "out" / ("pole_zero_lqr_k" + std::to_string(k) + ".csv"));
    const auto& re = cols.at("re");
    const auto& im = cols.at("im");
    if (k == 0) {
      EXPECT_EQ(re.size(), 12u);
    }
    for (size_t i = 0; i < re.size(); ++i) EXPECT_LE(std::hypot(re[i], im[i]), 1.5);
  }
}

TEST_F(SpmLqr, ConstrainedLqrMovesSatisfyTheKktAndBoxChecks) {
  const auto& moves = J()["clqr"]["moves"];
  ASSERT_EQ(moves.size(), 2u);
  EXPECT_EQ(moves[0]["from_um"], 0.0);
  EXPECT_EQ(moves[0]["to_um"], 7.0);
  EXPECT_EQ(moves[1]["from_um"], 7.0);
  EXPECT_EQ(moves[1]["to_um"], -7.0);
  const double u_max = J()["config"]["actuator"]["u_max_v"];
  for (const auto& m : moves) {
    for (const char* k : {"from_um", "to_um", "iterations", "solve_time_ms", "kkt_residual", "max_abs_u_v", "max_abs_du_v",
                          "first_step_v"}) {
      EXPECT_TRUE(m.contains(k)) << k;
    }
    // max_abs_du_v runs over k = 0..N-1 (from the input before the move), the first step included.
    EXPECT_LE(m["first_step_v"].get<double>(), m["max_abs_du_v"].get<double>());
    EXPECT_LE(m["kkt_residual"].get<double>(), kClqrTol);
    EXPECT_LE(m["max_abs_u_v"].get<double>(), u_max + kClqrTol);
    EXPECT_LE(m["max_slew_violation_v"].get<double>(), kClqrTol);
    EXPECT_LE(m["dynamics_residual"].get<double>(), kClqrTol);
    // The second path (structured Riccati interior point) finds the same optimum.
    EXPECT_EQ(m["cross_check"]["status"], "success");
    EXPECT_LE(m["cross_check"]["max_abs_u_diff_v"].get<double>(), kAgreementTol);
  }
}

TEST_F(SpmLqr, InverseLqrResidualMatchesItsGains) {
  const auto& inv = J()["inverse_lqr"];
  const Eigen::MatrixXd K = M(inv["k_closest"]), K_lqr = M(inv["k_lqr"]);
  EXPECT_NEAR(inv["k_residual_rel"].get<double>(), (K - K_lqr).norm() / K_lqr.norm(), 1e-12);
  const Eigen::MatrixXd Q = M(inv["q"]);
  EXPECT_TRUE(CompareMatrices(Q, Q.transpose(), 1e-12));
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (Q + Q.transpose())).eigenvalues().minCoeff(),
            -1e-9 * Q.norm());
  EXPECT_GT(inv["r"].get<double>(), 0.0);
  EXPECT_EQ(inv["reachable"].get<bool>(), inv["k_residual_rel"].get<double>() <= 1e-6);
}

TEST_F(SpmLqr, TheSlewThresholdLiesInTheSweepRange) {
  ASSERT_TRUE(J()["slew_threshold_um"].is_number());
  const double a = J()["slew_threshold_um"];
  EXPECT_GE(a, 1.0);
  EXPECT_LE(a, 10.0);
  // The sweep CSV agrees: the first broken step is the threshold.
  const auto cols = ReadCsv(*scratch_ / "out" / "slew_sweep.csv");
  const double factor = J()["config"]["sweep"]["breakdown_factor"];
  double first = -1.0;
  for (size_t i = 0; i < cols.at("step_um").size(); ++i) {
    const double s = cols.at("settling_time_s")[i], r = cols.at("unlimited_settling_time_s")[i];
    if (std::isnan(s) || s > factor * r) {
      first = cols.at("step_um")[i];
      break;
    }
  }
  EXPECT_DOUBLE_EQ(first, a);
}

// ident.model_file: the model_g1 of the suite's run given back skips the experiment and ERA and
// designs the same controller (a JSON round trip of %.17g numbers is exact; 1e-12 leaves room for
// nothing but the last bits) and the same observer; the model-versus-truth comparison is kept.
TEST_F(SpmLqr, TheModelG1OfAPreviousRunGivenAsModelFileReproducesItsPlacement) {
  constexpr double kSameModelTol = 1e-12;
  const auto out = *scratch_ / "given";
  const auto r = RunCommand(StageBinary("spm-lqr") + " run --config " + kToml +
                                " --quiet --set estimator_check.samples=5000 --set sweep.step_inc_um=0.5"
                                " --set ident.model_file=" + (*scratch_ / "out" / "results.json").string() +
                                " --out " + out.string(),
                            *scratch_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(out / "results.json"));
  EXPECT_EQ(j["ident"]["source"], "model_file");
  EXPECT_EQ(J()["ident"]["source"], "identified");
  EXPECT_EQ(j["ident"]["delay_samples"], 9);
  EXPECT_TRUE(CompareMatrices(M(j["place"]["k"]), M(J()["place"]["k"]), kSameModelTol));
  // And on its own terms: the gain places the recipe's poles on the G_3 of the given model.
  EXPECT_TRUE(CompareComplexSets(ClosedLoopPolesOfG3(j), Cs(j["place"]["requested_poles"]), kPlacementTol));
  EXPECT_TRUE(CompareMatrices(V(j["observer"]["l1"]), V(J()["observer"]["l1"]), kSameModelTol));
  EXPECT_NEAR(j["ident"]["max_rel_frf_error"].get<double>(),
              J()["ident"]["max_rel_frf_error"].get<double>(), kSameModelTol);
  EXPECT_TRUE(std::filesystem::exists(out / "bode_ident_vs_truth.csv"));
  EXPECT_FALSE(std::filesystem::exists(out / "frf_measured.csv")) << "no measurement without the experiment";
}

// clqr.horizon = 900 > samples_per_setpoint = 800: the buffer is cut when the next setpoint comes.
// clqr.slew_from_previous_input bounds each move's first step from the previous u_ss too.
TEST(SpmLqrOverrides, TheIssuesConfigKeysAreSettableAndTheRiccatiPathCanLead) {
  const auto scratch = FreshTempDir("lqr_overrides");
  const auto r = RunCommand(StageBinary("spm-lqr") + " run --config " + kToml +
                                " --quiet --set clqr.horizon=900 --set 'clqr.setpoints_um=[5.0,-3.0]'"
                                " --set 'clqr.formulation=\"riccati\"' --set ident.noise_snr_db=50"
                                " --set observer.q_scale=30 --set actuator.u_max_v=9.0"
                                " --set actuator.slew_max_v_per_sample=0.02 --set estimator_check.samples=1000"
                                " --set sweep.step_inc_um=1.0 --set clqr.slew_from_previous_input=true"
                                " --set 'fitted_offline.parameter=\"surrogate.real_zero_hz\"'"
                                " --set 'fitted_offline.rows=[\"clqr_sim_2\"]'"
                                " --out " + (scratch / "out").string(),
                            scratch);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(scratch / "out" / "results.json"));
  EXPECT_EQ(j["config"]["clqr"]["horizon"], 900);
  EXPECT_EQ(j["config"]["observer"]["q_scale"], 30.0);
  EXPECT_EQ(j["config"]["ident"]["noise_snr_db"], 50.0);
  EXPECT_EQ(j["config"]["clqr"]["slew_from_previous_input"], true);
  // A row listed in [fitted_offline] is fitted, with the parameter named there as its key.
  for (const auto& row : j["settling"]["table"]) {
    if (row["label"] == "clqr_sim_2") {
      EXPECT_EQ(row["kind"], "fitted");
      EXPECT_EQ(row["fitted_key"], "surrogate.real_zero_hz");
    } else if (row["label"] == "clqr_sim_1") {
      EXPECT_EQ(row["kind"], "derived");
    }
  }
  const auto& moves = j["clqr"]["moves"];
  ASSERT_EQ(moves.size(), 2u);
  EXPECT_EQ(moves[0]["to_um"], 5.0);
  EXPECT_EQ(moves[1]["from_um"], 5.0);
  EXPECT_EQ(moves[1]["to_um"], -3.0);
  for (const auto& m : moves) {
    EXPECT_EQ(m["status"], "success");
    EXPECT_EQ(m["cross_check"]["formulation"], "sparse");
    EXPECT_LE(m["kkt_residual"].get<double>(), kClqrTol);
    EXPECT_LE(m["max_slew_violation_v"].get<double>(), kClqrTol);
    EXPECT_LE(m["max_abs_u_v"].get<double>(), 9.0 + kClqrTol);
    EXPECT_LE(m["first_step_v"].get<double>(), 0.02 + kClqrTol);
    EXPECT_LE(m["max_abs_du_v"].get<double>(), 0.02 + kClqrTol);
    EXPECT_LE(m["cross_check"]["max_abs_u_diff_v"].get<double>(), kAgreementTol);
  }
}

// Bad input of spm-lqr: rows of the one catalogue (tests/pipelines/test_bad_input_catalogue.cpp).

}  // namespace
}  // namespace spm::test
