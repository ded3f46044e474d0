// spm-rc on the model spm-ident identifies from the real z-axis FRF (issue 15 part 3): spm-ident
// (studies/afm_z_frf) -> spm-rc (studies/afm_z_grating/rc.toml, plant.model_file = that
// results.json, plant.frf_file = the measured CSV, pid.design = "phase_margin"), shortened by
// --set. The designed loop's margins are recomputed here from plant_model and the gains by the
// closed form of eq. (14) (dense LU per frequency, no library), Assumption 2 from the reported
// spectral radius, and the margins on the measured points are reported.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <numbers>

#include "json_matrix.h"
#include "run_command.h"

namespace spm::test {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = std::numbers::pi;
// The rule's targets in studies/afm_z_grating/rc.toml.
constexpr double kTargetPmDeg = 45.0;
constexpr double kMinGmDb = 6.0;
// The stage bisects its crossings on the model to 1e-12 in log f and COBYLA stops at 1e-13 in
// log10 of the gain factor; this scan's bisection and the 1e-3 deg design tolerance dominate.
constexpr double kMarginTol = 2e-3;

Eigen::MatrixXd M(const nlohmann::json& j) { return spm::test::MatrixFromJson(j); }

// L(e^{jwT}) = G_c G_p, G_c = Kp + Ki Ts z/(z-1) + Kd (z-1)/(Ts z), G_p = C (zI - A)^-1 B + D.
struct Loop {
  Eigen::MatrixXd A, B, C, D;
  double ts, kp, ki, kd;
  Complex At(double f_hz) const {
    const Complex z = std::polar(1.0, 2 * kPi * f_hz * ts);
    const Eigen::MatrixXcd zi = z * Eigen::MatrixXcd::Identity(A.rows(), A.cols()) - A.cast<Complex>();
    const Complex g = (C.cast<Complex>() * zi.partialPivLu().solve(B.cast<Complex>()))(0, 0) + D(0, 0);
    return (kp + ki * ts * z / (z - 1.0) + kd * (z - 1.0) / (ts * z)) * g;
  }
};

// The worst phase margin (deg) and gain margin (dB) over the crossings of a log scan 1 Hz ..
// Nyquist, each bisected in log f; the phase unwrapped along the scan for the -180 + 360 k test.
struct Margins {
  double pm_deg = 1e9, gm_db = 1e9;
};
Margins ScanMargins(const Loop& l) {
  const int n = 40000;
  const double lo = 0.0, hi = std::log10(0.5 / l.ts);
  auto x_at = [&](int k) { return lo + (hi - lo) * k / n; };
  auto bisect = [&](double a, double b, auto&& sign_of) {
    const bool sa = sign_of(a);
    for (int it = 0; it < 80; ++it) {
      const double m = 0.5 * (a + b);
      (sign_of(m) == sa ? a : b) = m;
    }
    return std::pow(10.0, 0.5 * (a + b));
  };
  Margins out;
  double phase_prev = std::arg(l.At(1.0));
  for (int k = 1; k <= n; ++k) {
    const double f0 = std::pow(10.0, x_at(k - 1)), f1 = std::pow(10.0, x_at(k));
    const Complex l0 = l.At(f0), l1 = l.At(f1);
    if ((std::abs(l0) > 1.0) != (std::abs(l1) > 1.0)) {
      const double fc = bisect(x_at(k - 1), x_at(k), [&](double x) { return std::abs(l.At(std::pow(10.0, x))) > 1.0; });
      out.pm_deg = std::min(out.pm_deg, std::remainder(180.0 + std::arg(l.At(fc)) * 180.0 / kPi, 360.0));
    }
    // Unwrapped phase: a crossing of -180 + 360 k between neighbours (less than 180 deg apart).
    double phase = std::arg(l1);
    while (phase - phase_prev > kPi) phase -= 2 * kPi;
    while (phase - phase_prev < -kPi) phase += 2 * kPi;
    const double s0 = std::floor((phase_prev + kPi) / (2 * kPi)), s1 = std::floor((phase + kPi) / (2 * kPi));
    if (s0 != s1) {
      // Im L changes sign with Re L < 0 at a -180 deg crossing.
      const double fp = bisect(x_at(k - 1), x_at(k), [&](double x) { return l.At(std::pow(10.0, x)).imag() > 0.0; });
      out.gm_db = std::min(out.gm_db, -20.0 * std::log10(std::abs(l.At(fp))));
    }
    phase_prev = phase;
  }
  return out;
}

TEST(SpmRcGivenPlant, ThePidDesignedOnTheRealZAxisModelMeetsItsMarginsAndReportsTheMeasuredOnes) {
  const auto dir = FreshTempDir("rc_given_z");
  const CommandResult ident = RunCommand(StageBinary("spm-ident") + " --config " + std::string(SPM_SOURCE_DIR) +
                                             "/studies/afm_z_frf/ident.toml --quiet --threads 1 --out " +
                                             (dir / "ident").string(),
                                         dir);
  ASSERT_EQ(ident.exit_code, 0) << ident.err;
  const CommandResult rc = RunCommand(
      StageBinary("spm-rc") + " --config " + std::string(SPM_SOURCE_DIR) +
          "/studies/afm_z_grating/rc.toml --quiet --threads 2 --set plant.model_file=" +
          (dir / "ident" / "results.json").string() + " --set plant.frf_file=" + std::string(SPM_DATA_DIR) +
          "/real/afm_z_axis_frf_long.csv --set 'tracking.scan_hz=[50.0]' --set tracking.periods=4"
          " --set m1_sweep.m1_max=1 --set m1_sweep.periods=3 --set analysis.grid_points=1000 --set analysis.m2_max=2"
          " --out " + (dir / "rc").string(),
      dir);
  ASSERT_EQ(rc.exit_code, 0) << rc.err;
  const nlohmann::json r = nlohmann::json::parse(ReadText(dir / "rc" / "results.json"));

  const nlohmann::json& d = r["pid"]["design"];
  EXPECT_EQ(d["method"], "phase_margin");
  EXPECT_TRUE(d["solver"]["ok"].get<bool>()) << d["solver"].dump();
  const double scale = d["scale"].get<double>();
  // The shape of [pid] kept: the designed gains are the given ones times the factor.
  EXPECT_NEAR(r["pid"]["kp"].get<double>(), scale * d["given"]["kp"].get<double>(), 1e-12 * scale);
  EXPECT_NEAR(r["pid"]["ki"].get<double>(), scale * d["given"]["ki"].get<double>(), 1e-9 * scale);

  // Margins recomputed from plant_model (G_p at T_s with its delay states, sign applied).
  const nlohmann::json& pm = r["plant_model"];
  const Loop loop{M(pm["a"]), M(pm["b"]), M(pm["c"]), M(pm["d"]), pm["ts_s"].get<double>(),
                  r["pid"]["kp"].get<double>(), r["pid"]["ki"].get<double>(), r["pid"]["kd"].get<double>()};
  const Margins m = ScanMargins(loop);
  EXPECT_GE(m.pm_deg, kTargetPmDeg - kMarginTol);
  EXPECT_GE(m.gm_db, kMinGmDb - kMarginTol);
  const std::string limit = d["limit"];
  if (limit == "phase_margin") {
    EXPECT_NEAR(m.pm_deg, kTargetPmDeg, kMarginTol);
  }
  if (limit == "gain_margin") {
    EXPECT_NEAR(m.gm_db, kMinGmDb, kMarginTol);
  }
  EXPECT_TRUE(limit == "phase_margin" || limit == "gain_margin") << limit;

  // Assumption 2 holds for the designed PID loop.
  EXPECT_LT(r["pid"]["closed_loop_spectral_radius"].get<double>(), 1.0);
  // Margins on the model and on the measured points (below the 12.5 kHz Nyquist) for both loops.
  EXPECT_GT(r["margins"]["measured_points"].get<long>(), 200);
  ASSERT_EQ(r["margins"]["table"].size(), 2u);
  for (const auto& row : r["margins"]["table"]) {
    EXPECT_TRUE(row["model"]["gain_margin_db"].is_number()) << row.dump();
    EXPECT_TRUE(row["measured"]["gain_margin_db"].is_number()) << row.dump();
    EXPECT_TRUE(row["measured_disagrees"].is_boolean());
  }
  // The same loop realized in the other order (the margins table's plant x controller, the
  // design's controller x plant): equal to rounding (1e-9 dB; seen 5e-12).
  EXPECT_NEAR(r["margins"]["table"][0]["model"]["gain_margin_db"].get<double>(),
              d["margins"]["gain_margin_db"].get<double>(), 1e-9);
}

}  // namespace
}  // namespace spm::test
