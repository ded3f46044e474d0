// spm-rc analysis sections: the plant and PID, the crossovers of Fig. 8, the k_rc bounds of
// eqs. (9), (12), Table 1, the calibration table, the m1 sweep of Fig. 10 and the Fig. 9 cases.
// The numbers are libdesign's and libplants'; this file lays them out with their kinds.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "rc_results.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/pipeline/calibration_table_json.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/conversions.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

std::vector<double> ToStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// What a value tied to the published fact `target_key` (a key of calibration.targets) is: fitted
// when the calibration is fitted on that fact (its weight > 0), else derived from the fitted
// surrogate, a held-out prediction (value_kind.h).
Json& SetFactKind(Json& row, const plants::RcPlantCalibrationOptions& calibration, const std::string& target_key) {
  return plants::IsFittedRcFact(calibration, target_key)
             ? pipeline::SetKind(row, pipeline::ValueKind::kFitted, "calibration.targets." + target_key)
             : pipeline::SetKind(row, pipeline::ValueKind::kDerived);
}

// The crossover of Fig. 8 at m2 speaks of the fact it was fitted on: m2 = 0 and 7 of the two
// printed crossovers, the peak and its neighbours (where the crossover stops growing) of the peak.
Json& SetCrossoverKind(Json& row, int m2, const plants::RcPlantCalibrationOptions& calibration,
                       const plants::RcPlantTargets& targets) {
  if (m2 == 0) return SetFactKind(row, calibration, "crossover_m2_0_hz");
  if (m2 == 7) return SetFactKind(row, calibration, "crossover_m2_7_hz");
  if (std::abs(m2 - targets.crossover_peak_m2) <= 1) return SetFactKind(row, calibration, "crossover_peak_m2");
  return pipeline::SetKind(row, pipeline::ValueKind::kDerived);
}

Json BoundJson(const design::KrcBound& b) {
  Json j = Json::object();
  j["krc_max"] = b.krc_max;
  j["at_freq_hz"] = b.at_freq_hz;
  j["satisfiable"] = b.satisfiable;
  return j;
}

// The k_rc bounds of eqs. (9) and (12) for a lead m2 over the pass band of Q
// (design::KrcBoundsOverPassBand): {m2, band_hz, eq9, gamma, eq12}.
Json KrcBoundJson(const design::KrcPassBandBounds& b) {
  Json kb = Json::object();
  kb["m2"] = b.m2;
  kb["band_hz"] = b.band_hz;
  kb["eq9"] = BoundJson(b.eq9);
  kb["gamma"] = b.gamma;
  kb["eq12"] = BoundJson(b.eq12);
  return kb;
}

// e_max of each RC point on the linear surrogate over the [tracking] triangle at scan_hz
// (periods periods, errors over the last tracking.error_periods).
std::vector<design::RcSweepResult> SweepOnLinearPlant(const StageInputs& in, const RcModels& m, double scan_hz,
                                                      int periods, int n, const std::vector<design::RcOptions>& points,
                                                      int threads) {
  const Eigen::VectorXd r = design::PrefilteredTriangle(in.tracking.amplitude_um / in.plant.sensor_um_per_v, scan_hz,
                                                        in.plant.sample_time_s, periods, in.tracking.prefilter_cutoff_hz);
  design::RcSweepOptions so;
  so.error_periods = in.tracking.error_periods;
  so.threads = threads;
  return design::SweepRcLoops(m.gp, in.pid, r, n, points, so);
}

}  // namespace

std::string HzLabel(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", f);
  return buf;
}

std::vector<design::RcOptions> Fig9Points(const StageInputs& in) {
  std::vector<design::RcOptions> points;
  for (size_t i = 0; i < in.fig9.cases.size(); ++i) {
    design::RcOptions p = in.rc;
    p.m1 = in.fig9.m1[i];
    p.m2 = in.fig9.m2[i];
    p.krc = in.fig9.krc[i];
    p.q_cutoff_hz = in.fig9.q_cutoff_hz[i];
    points.push_back(p);
  }
  return points;
}

Json PlantResults(const StageInputs& in, const RcModels& m) {
  if (m.given) return GivenPlantResults(in, m);
  Json pl = Json::object();
  pl["order"] = in.plant.Order();
  pl["dc_gain_v_per_v"] = sim::DcGain(m.gp)(0, 0);
  pl["sensor_um_per_v"] = in.plant.sensor_um_per_v;
  pl["continuous_poles_rad_per_s"] = pipeline::ComplexListToJson(sim::Poles(m.gc));
  pl["continuous_model"] = pipeline::ModelToJson(m.gc);
  if (!in.truth_model.file.model_file.empty()) pl["truth_model_file"] = in.truth_model.file.model_file;
  return pl;
}

Json PidResults(const StageInputs& in, const RcModels& m) {
  const double ts = in.plant.sample_time_s;
  Json pid = Json::object();
  pid["kp"] = in.pid.kp;
  pid["ki"] = in.pid.ki_per_s;
  pid["kd"] = in.pid.kd_s;
  pid["sample_time_s"] = ts;
  pid["formula"] = fmt::format(
      "G_c(z) = Kp + Ki Ts z/(z-1) + Kd (z-1)/(Ts z), Ts = {} s (eq. (14) with the sample time explicit: Ki in 1/s, "
      "Kd in s)",
      ts);
  pid["closed_loop_spectral_radius"] = m.assumption2.spectral_radius;
  if (m.pid_design) pid["design"] = PidDesignResults(in, m);
  return pid;
}

Json CrossoverResults(const StageInputs& in, const RcModels& m, const Eigen::VectorXd& omega,
                      pipeline::OutputDir& out) {
  const auto cross = design::CrossoverVsM2(m.T, in.analysis.m2_max, omega);
  Json cj = Json::array();
  pipeline::CsvTable csv{{"m2", "crossover_hz"}, {{}, {}}};
  for (size_t m2 = 0; m2 < cross.size(); ++m2) {
    Json r = Json::object();
    r["m2"] = m2;
    r["hz"] = cross[m2].freq_hz ? Json(*cross[m2].freq_hz) : Json(nullptr);
    r["boundary_deg"] = cross[m2].boundary_deg;
    SetCrossoverKind(r, static_cast<int>(m2), in.calibration, in.targets);
    cj.push_back(r);
    csv.columns[0].push_back(static_cast<double>(m2));
    csv.columns[1].push_back(cross[m2].freq_hz.value_or(NAN));
  }
  out.AddCsv("crossover_vs_m2.csv", csv);
  pipeline::CsvTable ph{{"freq_hz"}, {{}}};
  for (Eigen::Index i = 1; i < omega.size(); ++i) ph.columns[0].push_back(omega(i) / (2 * std::numbers::pi));
  for (int m2 = 0; m2 <= in.analysis.m2_max; m2 += in.analysis.phase_m2_step) {
    const Eigen::VectorXd phase = design::LeadPhaseDeg(m.T, m2, omega);
    ph.header.push_back(fmt::format("theta_m2_{}_deg", m2));
    ph.columns.push_back(ToStd(phase.tail(phase.size() - 1)));
  }
  out.AddCsv("phase_theta_t.csv", ph);
  return cj;
}

Json KrcBoundResults(const StageInputs& in, const RcModels& m, const Eigen::VectorXd& omega, int n_analysis,
                     pipeline::OutputDir& out) {
  const design::RcParameters par = design::MakeRcParameters(in.rc, n_analysis, in.plant.sample_time_s);
  const design::KrcPassBandBounds bounds =
      design::KrcBoundsOverPassBand(m.T, in.rc.m2, in.rc.q_cutoff_hz, omega, in.analysis.gamma);
  Json kb = KrcBoundJson(bounds);
  kb["small_gain_with_q"] = BoundJson(design::KrcBoundSmallGain(m.T, par, omega));
  kb["krc"] = in.rc.krc;
  kb["krc_satisfies_eq9"] = in.rc.krc < bounds.eq9.krc_max;
  const design::SmallGainMargin sg = design::SmallGainMarginOver(m.T, par, omega);
  pipeline::CsvTable sgc{{"freq_hz", "margin"}, {{}, {}}};
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    sgc.columns[0].push_back(omega(i) / (2 * std::numbers::pi));
    sgc.columns[1].push_back(sg.margin(i));
  }
  out.AddCsv("small_gain_margin.csv", sgc);
  return kb;
}

Json StabilityResults(const StageInputs& in, const plants::RcPlantFacts& facts, int n_analysis, bool surrogate) {
  Json rows = Json::array();
  size_t cell = 0;
  for (int m2 : in.targets.table1_m2) {
    for (double fc : in.targets.table1_cutoff_hz) {
      Json r = Json::object();
      r["cell"] = fmt::format("m2={} fc={}", m2, HzLabel(fc));
      r["m2"] = m2;
      r["cutoff_hz"] = fc;
      r["small_gain_stable"] = facts.table1_margin[cell] > 0.0;
      r["exact_stable"] = facts.table1_exact_stable[cell] == 1;
      r["spectral_radius"] = facts.table1_spectral_radius[cell];
      r["small_gain_margin"] = facts.table1_margin[cell];
      r["exact_stable_flag"] = facts.table1_exact_stable[cell];
      r["small_gain_stable_flag"] = facts.table1_margin[cell] > 0.0 ? 1 : 0;
      r["paper_stable_flag"] = in.targets.table1_stable[cell];
      if (surrogate) {
        SetFactKind(r, in.calibration, "table1_stable");
      } else {
        pipeline::SetKind(r, pipeline::ValueKind::kDerived);  // a given model is not fitted on Table 1
      }
      rows.push_back(r);
      ++cell;
    }
  }
  Json st = Json::object();
  st["krc"] = in.targets.table1_krc;
  st["samples_per_period"] = n_analysis;
  st["table"] = rows;
  st["exact_matches"] = facts.table1_exact_matches;
  st["small_gain_matches"] = facts.table1_small_gain_matches;
  return st;
}

Json CalibrationTable(const plants::RcPlantFacts& f, const plants::RcPlantTargets& t,
                      const plants::RcPlantCalibrationOptions& calibration) {
  return pipeline::CalibrationTableJson(plants::RcCalibrationTable(f, t, calibration), "calibration");
}

void AddM1SweepResults(const StageInputs& in, const RcModels& m, int n_m1, int threads, Json& results,
                       pipeline::OutputDir& out) {
  std::vector<design::RcOptions> points;
  for (int m1 = 0; m1 <= in.m1_sweep.m1_max; ++m1) {
    design::RcOptions p = in.rc;
    p.m1 = m1;
    points.push_back(p);
  }
  const auto res = SweepOnLinearPlant(in, m, in.m1_sweep.scan_hz, in.m1_sweep.periods, n_m1, points, threads);
  const design::M1Choice choice = design::ChooseM1(res);
  Json rows = Json::array();
  pipeline::CsvTable csv{{"m1", "e_max_pct", "e_max_normalized"}, {{}, {}, {}}};
  for (size_t i = 0; i < res.size(); ++i) {
    Json r = Json::object();
    r["m1"] = static_cast<int>(i);
    r["e_max_pct"] = res[i].e_max_pct;
    r["e_max_normalized"] = choice.e_max_normalized[i];
    r["diverged"] = res[i].diverged;
    rows.push_back(pipeline::SetKind(r, pipeline::ValueKind::kDerived));
    csv.columns[0].push_back(static_cast<double>(i));
    csv.columns[1].push_back(res[i].e_max_pct);
    csv.columns[2].push_back(choice.e_max_normalized[i]);
  }
  results["m1_sweep"] = rows;
  results["m1_best"] = choice.best_m1;
  Json optimum = {{"m1", choice.best_m1}};
  results["m1_optimum"] = {{"m1_best", pipeline::SetKind(optimum, pipeline::ValueKind::kDerived)}};
  out.AddCsv("m1_sweep.csv", csv);
}

// Fig. 9: e_max / e_rms of eqs. (16)-(17) of each [fig9] case on the linear surrogate (the
// triangle of [tracking] at fig9.scan_hz, last tracking.error_periods periods), with the eq. (9)
// bound of its k_rc over its Q pass band (k_rc / bound < 1: eq. (9) holds). Rows derived.
Json Fig9Table(const StageInputs& in, const RcModels& m, const Eigen::VectorXd& omega,
               const std::vector<design::RcOptions>& points, int n, int threads) {
  const auto res = SweepOnLinearPlant(in, m, in.fig9.scan_hz, in.fig9.periods, n, points, threads);
  Json rows = Json::array();
  for (size_t i = 0; i < points.size(); ++i) {
    const design::KrcPassBandBounds bound =
        design::KrcBoundsOverPassBand(m.T, points[i].m2, points[i].q_cutoff_hz, omega, in.analysis.gamma);
    const double krc_max = bound.eq9.krc_max;
    Json row = {{"case", in.fig9.cases[i]},      {"m1", points[i].m1},
                {"m2", points[i].m2},            {"krc", points[i].krc},
                {"q_cutoff_hz", points[i].q_cutoff_hz}, {"e_max_pct", res[i].e_max_pct},
                {"e_rms_pct", res[i].e_rms_pct}, {"diverged", res[i].diverged},
                {"diverged_flag", res[i].diverged ? 1 : 0},
                {"krc_max_eq9", krc_max},        {"krc_over_bound_eq9", points[i].krc / krc_max},
                {"band_hz", bound.band_hz}};
    rows.push_back(pipeline::SetKind(row, pipeline::ValueKind::kDerived));
  }
  return {{"scan_hz", in.fig9.scan_hz}, {"periods", in.fig9.periods}, {"table", rows}};
}

}  // namespace spm::rc_stage
