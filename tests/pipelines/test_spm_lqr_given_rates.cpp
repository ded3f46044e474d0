// spm-lqr design on models at another sample time (issue 15, part 1): a G_1 given at 50 kHz is
// converted to the 25 kHz design (sim::ResampleZoh, results ident.conversion) and gives the numbers
// of the same continuous model sampled at 25 kHz and given as is; a continuous truth runs the
// experiment columns through CVODE and gives the tracking of its exact ZOH sampling given as a
// discrete truth. The models: the study's surrogate (BuildStageSurrogate, continuous 12-state,
// its ZOH at 25 kHz) made continuous by d2c, its delay dropped, sampled again here by C2dZoh.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "csv_columns.h"
#include "json_matrix.h"
#include "run_command.h"
#include "spm/pipeline/json_io.h"
#include "spm/plants/npxy100a_stage.h"
#include "spm/sim/discretize.h"
#include "spm/sim/resample.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;

const std::string kToml = std::string(SPM_SOURCE_DIR) + "/studies/afm_clqr/lqr.toml";
constexpr double kDesignTs = 4e-5;  // surrogate.sample_time_s of the study (25 kHz)
constexpr int kDelay = 9;           // surrogate.delay_samples of the study
// The shortening of the study for a test: a short estimator record, two sweep steps, one
// setpoint window of 400 samples, the inverse LQR cut short (these runs compare two designs
// made alike, not the paper's numbers), no QP cross check.
const std::string kFast =
    " --quiet --threads 1 --set estimator_check.samples=500 --set sweep.step_min_um=7.0 --set sweep.step_max_um=8.0"
    " --set sweep.step_inc_um=1.0 --set clqr.samples_per_setpoint=400 --set clqr.horizon=200"
    " --set inverse_lqr.ipopt_max_iterations=20 --set inverse_lqr.nlopt_max_evaluations=100 --set clqr.cross_check=false";

// ResampleOptions::grid_points (the stage's default [ident.resample]).
constexpr int kGridPoints = 512;
// Numbers recomputed here from a file of 17 digits, in a different order of rounding.
constexpr double kRecomputedTol = 1e-9;

/// G(e^{j 2 pi f ts}) of a discrete SISO model with its input delay: C (zI - A)^-1 B + D, times z^-n_d.
std::complex<double> Frf(const sim::StateSpace& g, double f_hz) {
  const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f_hz * g.ts_s);
  const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(g.NumStates(), g.NumStates()) - g.A.cast<std::complex<double>>();
  const Eigen::VectorXcd x = m.partialPivLu().solve(g.B.col(0).cast<std::complex<double>>());
  return ((g.C.row(0).cast<std::complex<double>>() * x)(0) + g.D(0, 0)) * std::pow(z, -g.input_delay_samples);
}

/// The continuous surrogate (s in rad/s), no delay.
sim::StateSpace ContinuousSurrogate() {
  sim::StateSpace g = plants::BuildStageSurrogate(plants::StageSurrogateParams{});
  g.input_delay_samples = 0;
  return sim::D2cZoh(g);
}

/// Its ZOH sampling at ts_s with `delay` samples of input delay.
sim::StateSpace Sampled(double ts_s, int delay) {
  sim::StateSpace g = sim::C2dZoh(ContinuousSurrogate(), ts_s);
  g.input_delay_samples = delay;
  return g;
}

void WriteModel(const fs::path& path, const sim::StateSpace& g) {
  std::ofstream(path) << pipeline::ModelToJson(g).dump() << "\n";
}

nlohmann::json RunDesign(const fs::path& dir, const std::string& name, const std::string& sets) {
  const fs::path out = dir / name;
  const CommandResult r = RunCommand(StageBinary("spm-lqr") + " design --config " + kToml + kFast +
                                         " --set 'ident.model_key=\"\"' --set 'truth.model_key=\"\"'" + sets +
                                         " --out " + out.string(),
                                     dir);
  EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
  return r.exit_code == 0 ? nlohmann::json::parse(ReadText(out / "results.json")) : nlohmann::json();
}

double MaxRelDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

TEST(SpmLqrGivenRates, AG1GivenAt50kHzIsConvertedAndGivesTheDesignOfTheModelSampledAt25kHz) {
  const fs::path dir = FreshTempDir("lqr_rates");
  const sim::StateSpace g25 = Sampled(kDesignTs, kDelay), g50 = Sampled(kDesignTs / 2.0, 2 * kDelay);  // both 360 us
  WriteModel(dir / "g1_25k.json", g25);
  WriteModel(dir / "g1_50k.json", g50);
  const nlohmann::json a = RunDesign(dir, "a", " --set ident.model_file=" + (dir / "g1_25k.json").string());
  const nlohmann::json b = RunDesign(dir, "b", " --set ident.model_file=" + (dir / "g1_50k.json").string());
  ASSERT_FALSE(a.is_null() || b.is_null());
  const nlohmann::json& conv = b["ident"]["conversion"];
  EXPECT_FALSE(a["ident"]["conversion"]["converted"].get<bool>());
  ASSERT_TRUE(conv["converted"].get<bool>());
  EXPECT_EQ(conv["delay_samples"].get<int>(), kDelay);
  EXPECT_EQ(conv["residual_delay_s"].get<double>(), 0.0);
  const sim::StateSpace converted = pipeline::ModelFromJson(b["model_g1"], "model_g1");
  // The reported FRF error is the converted model against the 50 kHz file (delays included) on
  // the grid f_k = k 12.5 kHz / 512: recomputed here. It is large near Nyquist (1.4 at 12.5 kHz):
  // the ZOH samplings at 50 and 25 kHz of one model differ there (the hold's half-sample lag and
  // its sinc); it measures the rate change, not an error of the conversion.
  double reported_check = 0.0;
  for (int k = 1; k <= kGridPoints; ++k) {
    const double f = k * 0.5 / kDesignTs / kGridPoints;
    reported_check = std::max(reported_check, std::abs(Frf(converted, f) - Frf(g50, f)) / std::abs(Frf(g50, f)));
  }
  EXPECT_NEAR(conv["frf_error_max_rel"].get<double>(), reported_check, kRecomputedTol * reported_check);
  // The conversion's own error: the converted model against the same continuous model sampled at
  // 25 kHz directly (in exact arithmetic equal: the ZOH inverse of an exact ZOH sampling, every
  // pole with |Im s| ts_50k < pi), on the same grid.
  double eps = 0.0;
  for (int k = 1; k <= kGridPoints; ++k) {
    const double f = k * 0.5 / kDesignTs / kGridPoints;
    eps = std::max(eps, std::abs(Frf(converted, f) - Frf(g25, f)) / std::abs(Frf(g25, f)));
  }
  // A model error eps moves the design's numbers by at most about cond * eps: the placement's
  // eigenvector condition (results place.eigenvector_condition) bounds the gain's sensitivity;
  // 100 covers the DARE and the simulations that follow it. Floor 1e-12: the double rounding of
  // two designs of identical models made in a different operation order.
  const double cond = std::max(1.0, a["place"]["eigenvector_condition"].get<double>());
  const double tol = std::max(1e-12, 100.0 * cond * eps);
  std::printf("[ conversion ] FRF error against the 50 kHz file %.3g (rate change), against the 25 kHz sampling "
              "%.3g; eigenvector condition %.3g; tolerance %.3g\n", reported_check, eps, cond, tol);
  // Rounding of logm / expm of a 13 x 13 matrix (log_residual ~1e-15) amplified at the lightly
  // damped resonances (seen: 5e-13).
  EXPECT_LT(eps, 1e-10);
  for (const char* m : {"a", "b", "c"}) {
    EXPECT_LE(MaxRelDiff(MatrixFromJson(b["model_g1"][m]), MatrixFromJson(a["model_g1"][m])), tol) << m;
  }
  EXPECT_LE(MaxRelDiff(MatrixFromJson(b["place"]["k"]), MatrixFromJson(a["place"]["k"])), tol);
  EXPECT_LE(MaxRelDiff(VectorFromJson(b["observer"]["l1"]), VectorFromJson(a["observer"]["l1"])), tol);
  const nlohmann::json& ta = a["settling"]["table"];
  const nlohmann::json& tb = b["settling"]["table"];
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    ASSERT_EQ(ta[i]["settling_time_s"].is_null(), tb[i]["settling_time_s"].is_null()) << i;
    EXPECT_NEAR(tb[i]["max_abs_u_v"].get<double>(), ta[i]["max_abs_u_v"].get<double>(),
                tol * ta[i]["max_abs_u_v"].get<double>()) << i;
    if (ta[i]["settling_time_s"].is_null()) continue;
    // Settling is read where the response crosses the 1 % band (interpolated between samples): a
    // time, moved by the response's change over its slope there; 1e-3 of a sample bounds it.
    EXPECT_NEAR(tb[i]["settling_time_s"].get<double>(), ta[i]["settling_time_s"].get<double>(), 1e-3 * kDesignTs) << i;
  }
}

TEST(SpmLqrGivenRates, ADelayOfHalfANewSampleIsRoundedAwayFromZeroAndTheDroppedRestReported) {
  const fs::path dir = FreshTempDir("lqr_rates_delay");
  // 17 samples at 50 kHz = 340 us = 8.5 samples at 25 kHz: rounded to 9 (ResampleZoh's rule,
  // halves away from zero), -20 us dropped.
  WriteModel(dir / "g1_50k.json", Sampled(kDesignTs / 2.0, 17));
  const nlohmann::json b = RunDesign(dir, "b", " --set ident.model_file=" + (dir / "g1_50k.json").string());
  ASSERT_FALSE(b.is_null());
  const nlohmann::json& conv = b["ident"]["conversion"];
  EXPECT_EQ(conv["delay_samples"].get<int>(), kDelay);
  EXPECT_NEAR(conv["delay_s"].get<double>(), 17 * kDesignTs / 2.0, 1e-18);
  EXPECT_NEAR(conv["residual_delay_s"].get<double>(), 17 * kDesignTs / 2.0 - kDelay * kDesignTs, 1e-18);
  EXPECT_EQ(b["model_g1"]["input_delay_samples"].get<int>(), kDelay);
}

TEST(SpmLqrGivenRates, AContinuousTruthThroughCvodeTracksLikeItsZohSamplingAsADiscreteTruth) {
  const fs::path dir = FreshTempDir("lqr_truth_c");
  WriteModel(dir / "g1.json", Sampled(kDesignTs, kDelay));
  WriteModel(dir / "truth_c.json", ContinuousSurrogate());
  WriteModel(dir / "truth_d.json", Sampled(kDesignTs, kDelay));
  // A slew limit that never acts (saturation of a held command is held, so with it alone the ZOH
  // sampling is exact; a slew limit ramps within the interval in continuous time).
  const std::string common = " --set ident.model_file=" + (dir / "g1.json").string() +
                             " --set actuator.slew_max_v_per_sample=100.0";
  const nlohmann::json c = RunDesign(dir, "c", common + " --set truth.model_file=" + (dir / "truth_c.json").string());
  const nlohmann::json d = RunDesign(dir, "d", common + " --set truth.model_file=" + (dir / "truth_d.json").string());
  ASSERT_FALSE(c.is_null() || d.is_null());
  EXPECT_EQ(c["truth"]["kind"], "continuous");
  EXPECT_EQ(c["truth"]["delay_samples"].get<int>(), kDelay);
  EXPECT_EQ(d["truth"]["kind"], "discrete");
  // CVODE at rel 1e-8 / abs 1e-10 per interval, re-initialized at every sample: 1e-6 of the move
  // leaves a factor 100 for the accumulation of the local errors over the run.
  constexpr double kIntegrationTol = 1e-6;
  for (const char* file : {"step_response_linear.csv", "step_response_clqr.csv"}) {
    const auto yc = ReadCsv(dir / "c" / file).at("y_exp_um");
    const auto yd = ReadCsv(dir / "d" / file).at("y_exp_um");
    ASSERT_EQ(yc.size(), yd.size()) << file;
    double diff = 0.0;
    for (size_t k = 0; k < yc.size(); ++k) diff = std::max(diff, std::abs(yc[k] - yd[k]));
    std::printf("[ cvode truth ] %s: max |y_c - y_d| = %.3g um of %.3g um\n", file, diff, MaxAbs(yd));
    EXPECT_LE(diff, kIntegrationTol * MaxAbs(yd)) << file;
  }
  // The estimator check and the model-versus-truth FRF use the ZOH sampling: the same numbers.
  EXPECT_EQ(c["ident"]["max_rel_frf_error"], d["ident"]["max_rel_frf_error"]);
}

}  // namespace
}  // namespace spm::test
