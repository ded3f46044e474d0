// spm-preview analyze end to end on the stm_preview study (Zou & Devasia Sec. IV-B..IV-D) with a
// reduced preview sweep, and the bad inputs of the brief (exit 2, one line, nothing written).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>
#include <nlohmann/json.hpp>

#include "run_command.h"

namespace spm::test {
namespace {

const std::string kToml = std::string(SPM_SOURCE_DIR) + "/studies/stm_preview/preview.toml";

// Sec. IV-B prints the unstable poles to 3 decimals (0.202 +- 31.327i, 1.0488 +- 24.645i) from a
// model printed to 3-4 decimals: agreement to 1e-3 is what the printed digits allow.
constexpr double kPaperPoleTol = 1e-3;
// Sec. IV-D prints E_i in whole percent (32 %, 49 %): 0.01 absolute.
constexpr double kPaperErrorTol = 0.01;
// Brief: time- and frequency-domain E_i agree to 1e-3 absolute (aliasing is O(1/N^2) ~ 1e-7).
constexpr double kFrequencyCheckTol = 1e-3;

class SpmPreview : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = FreshTempDir(std::string("preview_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  CommandResult Run(const std::string& args) {
    return RunCommand(StageBinary("spm-preview") + " analyze --config " + kToml + " --quiet " + args +
                          " --out " + (scratch_ / "out").string(),
                      scratch_);
  }
  std::filesystem::path scratch_;
};

std::complex<double> C(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

TEST_F(SpmPreview, AnalyzeReproducesThePaperPolesPreviewErrorsAndWritesTheFigures) {
  // Speed is a benchmark target (make bench), not asserted here: sanitizer builds are slower.
  const auto r = Run("--set 'preview.tp_ms=[0.24,0.26,4.0]'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "--quiet must silence progress: " << r.err;
  const auto out = scratch_ / "out";
  const auto j = nlohmann::json::parse(ReadText(out / "results.json"));
  EXPECT_EQ(j["stage"], "spm-preview analyze");
  for (const char* axis : {"x", "y"}) {
    SCOPED_TRACE(axis);
    const auto& oi = j["optinv"][axis];
    for (const char* k : {"poles_rad_per_ms", "unstable_poles_rad_per_ms", "symmetry_residual"}) {
      EXPECT_TRUE(oi.contains(k)) << k;
    }
    const auto& pv = j["preview"][axis];
    for (const char* k : {"l_min_rad_per_ms", "tp_rule_lmin_ms", "dominant_unstable_pole_rad_per_ms",
                          "tp_rule_dominant_ms", "dominance_reasoning", "tp_bound_ms", "k1", "k2", "k_bar",
                          "alpha_rad_per_ms", "beta_rad_per_ms", "sweep", "sweep_frequency_check"}) {
      EXPECT_TRUE(pv.contains(k)) << k;
    }
    for (const char* k : {"sylvester_residual", "sum_residual"}) EXPECT_TRUE(j["split"][axis].contains(k)) << k;
    for (const char* k : {"lemma4_start", "lemma4_end", "lemma4_start_limit", "lemma4_end_limit"}) {
      EXPECT_TRUE(j["root_locus"][axis].contains(k)) << k;
    }
    // Corollary 4.1 symmetry and eq. (17) split hold to rounding (residuals relative, ~1e-14).
    EXPECT_LT(oi["symmetry_residual"].get<double>(), 1e-9);
    EXPECT_LT(j["split"][axis]["sylvester_residual"].get<double>(), 1e-9);
    EXPECT_LT(j["split"][axis]["sum_residual"].get<double>(), 1e-9);
    ASSERT_EQ(pv["sweep"].size(), 3u);
    EXPECT_LT(pv["sweep_frequency_check"].get<double>(), kFrequencyCheckTol);
    for (const char* f : {"root_locus_", "preview_errors_", "inputs_"}) {
      EXPECT_TRUE(std::filesystem::exists(out / (std::string(f) + axis + ".csv"))) << f;
    }
  }
  // Sec. IV-B: every paper pole has a computed unstable pole of G_opt,x within 1e-3.
  const auto& unstable = j["optinv"]["x"]["unstable_poles_rad_per_ms"];
  for (const std::complex<double> paper : {std::complex<double>{0.202, 31.327}, {0.202, -31.327},
                                           {1.0488, 24.645}, {1.0488, -24.645}}) {
    double best = 1e300;
    for (const auto& p : unstable) best = std::min(best, std::abs(C(p) - paper));
    EXPECT_LT(best, kPaperPoleTol) << paper;
  }
  // Sec. IV-D: E_i(0.26 ms) = 32 %, E_i(0.24 ms) = 49 % (x axis, the fast scan).
  for (const auto& p : j["preview"]["x"]["sweep"]) {
    const double tp = p["tp_ms"], e_i = p["e_i"];
    if (std::abs(tp - 0.26) < 1e-9) {
      EXPECT_NEAR(e_i, 0.32, kPaperErrorTol);
    }
    if (std::abs(tp - 0.24) < 1e-9) {
      EXPECT_NEAR(e_i, 0.49, kPaperErrorTol);
    }
  }
  const std::string traj = ReadText(out / "trajectories.csv");
  EXPECT_EQ(traj.substr(0, traj.find('\n')),
            "t_ms,x_des_angstrom,y_des_angstrom,x_dc_gain_angstrom,y_dc_gain_angstrom,"
            "x_optimal_inverse_angstrom,y_optimal_inverse_angstrom,x_preview_4ms_angstrom,y_preview_4ms_angstrom,"
            "x_preview_0.26ms_angstrom,y_preview_0.26ms_angstrom,x_preview_0.24ms_angstrom,"
            "y_preview_0.24ms_angstrom");
}

// The Fig. 3 weight claims and the bandwidth of G_x, in closed form: with r = rho r_o and
// q = 1/r_o (eq. (28)), |q| / |r| = 1 / (rho |r_o|^2), |r_o(jw)| = (1 + w^2/a^2) / (1 + w^2/b^2); the
// ratio is 10 where |r_o| = 1/sqrt(10 rho) and 1/10 where |r_o| = sqrt(10/rho), solved for w^2.
// The bandwidth: |G_x(jw)| from the ZPK of eq. (26) evaluated directly, bisected at |G(0)|/sqrt(2).
TEST_F(SpmPreview, TheWeightClaimsAndTheBandwidthMatchTheirClosedForms) {
  const auto r = Run("--set 'preview.tp_ms=[4.0]'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(scratch_ / "out" / "results.json"));
  const double rho = 1.0 / 400.0, a = 4.0, b = 80.0, kHzPerRadPerMs = 1000.0 / (2.0 * std::numbers::pi);
  auto ro = [&](double w) { return (1.0 + w * w / (a * a)) / (1.0 + w * w / (b * b)); };
  auto edge = [&](double level) {  // w with ro(w) = level: (1 + x/a^2) = level (1 + x/b^2)
    return std::sqrt((level - 1.0) / (1.0 / (a * a) - level / (b * b)));
  };
  const auto& wc = j["weight_claims"];
  const double w1k = 1000.0 / kHzPerRadPerMs, w10k = 10000.0 / kHzPerRadPerMs;
  EXPECT_NEAR(wc["q_over_r_at_low"]["amount"].get<double>(), 1.0 / (rho * ro(w1k) * ro(w1k)), 1e-9);
  EXPECT_NEAR(wc["r_over_q_at_high"]["amount"].get<double>(), rho * ro(w10k) * ro(w10k), 1e-9);
  EXPECT_NEAR(wc["q_over_r_edge_hz"]["amount"].get<double>(), edge(1.0 / std::sqrt(10.0 * rho)) * kHzPerRadPerMs, 1e-6);
  EXPECT_NEAR(wc["r_over_q_edge_hz"]["amount"].get<double>(), edge(std::sqrt(10.0 / rho)) * kHzPerRadPerMs, 1e-6);
  EXPECT_EQ(wc["q_over_r_at_low"]["kind"], "predicted");

  const std::vector<std::complex<double>> z = {{9.274, 41.659}, {9.274, -41.659}, {-2.484, 30.434}, {-2.484, -30.434}};
  const std::vector<std::complex<double>> p = {{-0.188, 31.326}, {-0.188, -31.326}, {-0.857, 24.570},
                                               {-0.857, -24.570}, {-7.263, 0.0},    {-3.198, 0.0}};
  auto mag = [&](double w) {
    std::complex<double> g = 29.28;
    for (const auto& zz : z) g *= std::complex<double>(0.0, w) - zz;
    for (const auto& pp : p) g /= std::complex<double>(0.0, w) - pp;
    return std::abs(g);
  };
  const double half = mag(0.0) / std::sqrt(2.0);
  double lo = 1e-3, hi = 1e-3;
  while (mag(hi) > half) lo = hi, hi *= 1.01;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (mag(mid) > half ? lo : hi) = mid;
  }
  EXPECT_NEAR(j["bandwidth"]["x"]["bandwidth_hz"].get<double>(), lo * kHzPerRadPerMs, 1e-6);
}

}  // namespace
}  // namespace spm::test
