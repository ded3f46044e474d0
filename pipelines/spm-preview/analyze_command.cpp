// `spm-preview analyze` (see preview_commands.h). Only calls into libdesign/libsim; this file
// arranges their results into results.json and the CSV figures.
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>

#include "analyze_specs.h"
#include "preview_commands.h"
#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/model_spec.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"

namespace spm::preview_stage {

namespace {

using pipeline::Json;

/// "4", "0.26", "0.24": the T_p label of a case (method preview_<label>ms).
std::string CaseLabel(double tp_ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", tp_ms);
  return buf;
}

std::vector<double> ToStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Json Lemma4ToJson(const design::Lemma4Limit& l) {
  Json j = Json::object();
  j["rho"] = l.rho;
  j["max_distance"] = l.max_distance;
  j["expected_rad_per_ms"] = pipeline::ComplexListToJson(l.expected);
  j["matched_rad_per_ms"] = pipeline::ComplexListToJson(l.matched);
  j["distance"] = l.distance;
  j["unmatched_count"] = l.unmatched.size();
  return j;
}

/// Everything computed for one axis.
struct AxisRun {
  std::string axis;
  sim::StateSpace g;
  design::OptimalInverse inv;
  design::StableUnstableSplit split;
  design::SampledSignal y_d;
  std::unique_ptr<design::PreviewEngine> engine;
  std::vector<design::PreviewEngine::Finite> cases;  // [preview].cases_ms
  Eigen::VectorXd y_dc;                              // G (y_d / G(0))
};

// s is in rad/ms: f (Hz) = 1000 w / (2 pi).
constexpr double kHzPerRadPerMs = 1000.0 / (2.0 * std::numbers::pi);

// The Fig. 3 claims about the weights of eq. (28) (Sec. IV-A): |q| > ratio |r| up to
// claims.low_freq_hz and |r| > ratio |q| from claims.high_freq_hz on, r = rho r_o. Rows: the two
// ratios at those frequencies and the frequencies where each ratio reaches `ratio` (the edges of
// the claims), computed from the published weights (kind predicted).
Json WeightClaims(const design::InverseWeights& w, double rho, const WeightClaimsSpec& claims) {
  sim::StateSpace r = w.R_o;
  r.C *= rho;
  r.D *= rho;
  const Eigen::VectorXd grid = sim::LogSpace(1e-2, 1e4, 2000);  // rad/ms: 1.6 Hz .. 1.6 MHz
  auto ratio_at = [](const sim::StateSpace& num, const sim::StateSpace& den, double f_hz) {
    const Eigen::VectorXd wv = Eigen::VectorXd::Constant(1, f_hz / kHzPerRadPerMs);
    return std::abs(sim::FrequencyResponseSiso(num, wv)(0)) / std::abs(sim::FrequencyResponseSiso(den, wv)(0));
  };
  auto edge_hz = [&](const sim::StateSpace& num, const sim::StateSpace& den) {
    const auto c = sim::MagnitudeCrossings(num, grid, claims.ratio, &den);
    return c.empty() ? Json(nullptr) : Json(c.front() * kHzPerRadPerMs);
  };
  Json rows = Json::object();
  auto row = [&](const std::string& key, Json value) {
    Json j = {{"amount", std::move(value)}};
    rows[key] = pipeline::SetKind(j, pipeline::ValueKind::kPredicted);
  };
  row("q_over_r_at_low", ratio_at(w.Q, r, claims.low_freq_hz));
  row("r_over_q_at_high", ratio_at(r, w.Q, claims.high_freq_hz));
  row("q_over_r_edge_hz", edge_hz(w.Q, r));
  row("r_over_q_edge_hz", edge_hz(r, w.Q));
  return rows;
}

// The -3 dB bandwidth of G (Sec. IV-A: "the operating bandwidth of 444 Hz for the x-dynamics";
// the paper does not define it: the first frequency where |G| = |G(0)| / sqrt(2) is assumed), Hz.
Json BandwidthJson(const sim::StateSpace& g) {
  const double dc = std::abs(sim::DcGain(g)(0, 0));
  const auto c = sim::MagnitudeCrossings(g, sim::LogSpace(1e-3, 1e3, 4000), dc / std::sqrt(2.0));
  Json j = {{"bandwidth_hz", c.empty() ? Json(nullptr) : Json(c.front() * kHzPerRadPerMs)}};
  return pipeline::SetKind(j, pipeline::ValueKind::kPredicted);
}

}  // namespace

void RunAnalyze(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  design::WeightOptions weights_opt;
  design::TrajectoryOptions traj_opt;
  design::PreviewOptions preview_opt;
  PreviewCasesSpec cases_spec;
  design::RootLocusOptions locus_opt;
  design::OptimalInverseOptions inverse_opt;
  SplitCheckSpec split_spec;
  config.Bind("weights", weights_opt);
  config.Bind("trajectory", traj_opt);
  config.Bind("preview", preview_opt);
  config.Bind("preview", cases_spec);
  config.Bind("root_locus", locus_opt);
  config.Bind("optimal_inverse", inverse_opt);
  config.Bind("split", split_spec);
  std::optional<WeightClaimsSpec> claims_spec;
  if (config.HasSection("weight_claims")) config.Bind("weight_claims", claims_spec.emplace());
  const auto axes = BindAxisModels(config);
  config.CheckAllConsumed();
  if (axes.empty()) throw InputError("no model given", "[model.x] or [model.y]", "none");

  const design::InverseWeights weights = design::ZouDevasiaWeights(weights_opt);
  const design::RasterTrajectory raster = design::RasterScan(traj_opt);
  // The library counts preview samples round(T_p / h) in an int (PreviewEngine::PreviewSamples);
  // a scan rate whose sample grid h = 1 / (s_r N) is that fine would overflow it, so such a rate is
  // bad input here (exit 2) rather than a crash.
  {
    constexpr double kMaxPreviewSamples = 2147483647.0;  // INT_MAX
    const double h_ms = raster.x.h_ms;
    std::vector<std::pair<std::string, double>> tps;
    for (double t : preview_opt.tp_ms) tps.emplace_back("preview.tp_ms", t);
    for (double t : cases_spec.cases_ms) tps.emplace_back("preview.cases_ms", t);
    for (const auto& [key, t] : tps) {
      if (!(h_ms > 0.0) || !(t / h_ms <= kMaxPreviewSamples)) {
        throw InputError("Violated constraint: the sample grid cannot resolve the scan period (T_p / h must "
                         "stay below 2^31 samples, h = 1 / (scan_rate_hz samples_per_period) = " +
                             ErrorValue(h_ms) + " ms at T_p = " + ErrorValue(t) + " ms)",
                         config.Where("trajectory.scan_rate_hz"), ErrorValue(traj_opt.scan_rate_hz));
      }
    }
  }
  const Eigen::VectorXd split_omega =
      sim::LogSpace(split_spec.w_min_rad_per_ms, split_spec.w_max_rad_per_ms, split_spec.points);

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-preview analyze", config.Resolved());
  results["optinv"] = Json::object();
  results["split"] = Json::object();
  results["root_locus"] = Json::object();
  results["preview"] = Json::object();
  if (claims_spec) results["weight_claims"] = WeightClaims(weights, weights_opt.rho, *claims_spec);
  results["bandwidth"] = Json::object();
  constexpr int kStepsPerAxis = 5;
  pipeline::Progress progress("spm-preview", "analyze", kStepsPerAxis * static_cast<long>(axes.size()),
                              options.quiet);
  long done = 0;
  std::vector<AxisRun> runs;
  for (const auto& [axis, spec] : axes) {
    AxisRun run;
    run.axis = axis;
    const std::string where = "model." + axis;
    run.g = sim::ZpkToStateSpace(spec.ToZpk());
    // Optimal inverse (eq. (6)) and its split (eqs. (17)-(18)); Assumption 1 is checked inside.
    try {
      run.inv = design::DesignOptimalInverse(run.g, weights, weights_opt.rho, inverse_opt);
    } catch (const InputError& e) {
      throw e.WithWhere(config.Where(where) + " (" + e.Where() + ")");
    }
    run.split = design::SplitStableUnstable(run.inv.g_opt);
    Json oi = Json::object();
    oi["rho"] = run.inv.rho;
    oi["states"] = run.inv.g_opt.NumStates();
    oi["states_before_reduction"] = run.inv.states_before_reduction;
    oi["poles_rad_per_ms"] = pipeline::ComplexListToJson(run.inv.poles);
    oi["unstable_poles_rad_per_ms"] = pipeline::ComplexListToJson(run.inv.unstable_poles);
    oi["symmetry_residual"] = run.inv.symmetry_residual;
    {
      // Second algorithm for the poles: the zeros of G_rq at rho by QZ on its Rosenbrock pencil
      // (the root-locus path), matched to the eigenvalues of the minimal realization.
      const sim::ComplexVector qz = design::OptimalInversePolesAt(run.g, weights, weights_opt.rho);
      double worst = qz.size() == run.inv.poles.size() ? 0.0 : 1e300;
      if (qz.size() >= run.inv.poles.size()) {
        const std::vector<int> match = design::MatchNearest(run.inv.poles, qz);
        for (size_t i = 0; i < match.size(); ++i) {
          const sim::Complex p = run.inv.poles[i];
          worst = std::max(worst, std::abs(p - qz[match[i]]) / std::max(1.0, std::abs(p)));
        }
      }
      oi["pole_crosscheck_qz"] = worst;
      oi["pole_crosscheck_qz_count"] = qz.size();
    }
    oi["min_axis_distance"] = run.inv.min_axis_distance;
    oi["dc_gain_angstrom_per_v"] = sim::DcGain(run.g)(0, 0);
    results["optinv"][axis] = oi;
    results["bandwidth"][axis] = BandwidthJson(run.g);
    Json sp = Json::object();
    sp["stable_states"] = run.split.stable.NumStates();
    sp["unstable_states"] = run.split.unstable.NumStates();
    sp["sylvester_residual"] = run.split.sylvester_residual;
    sp["reorder_residual"] = run.split.reorder_residual;
    sp["sum_residual"] = design::SplitResidual(run.inv.g_opt, run.split, split_omega);
    results["split"][axis] = sp;
    progress.Update(++done);

    // Root locus over rho (Fig. 4) with the Lemma 4 checks.
    const design::RootLocus locus = design::ComputeRootLocus(run.g, weights, locus_opt, inverse_opt);
    {
      pipeline::CsvTable csv{{"rho", "branch", "re_rad_per_ms", "im_rad_per_ms"}, {{}, {}, {}, {}}};
      for (Eigen::Index b = 0; b < locus.poles.cols(); ++b) {
        for (size_t k = 0; k < locus.rho.size(); ++k) {
          const sim::Complex p = locus.poles(static_cast<Eigen::Index>(k), b);
          if (std::abs(p.real()) >= design::kInfinitePole || std::abs(p.imag()) >= design::kInfinitePole) continue;
          csv.columns[0].push_back(locus.rho[k]);
          csv.columns[1].push_back(static_cast<double>(b));
          csv.columns[2].push_back(p.real());
          csv.columns[3].push_back(p.imag());
        }
      }
      out.AddCsv("root_locus_" + axis + ".csv", csv);
      Json rl = Json::object();
      rl["num_rho"] = locus.rho.size();
      rl["num_refined"] = locus.num_refined;
      rl["num_branches"] = locus.poles.cols();
      rl["lemma4_start"] = Lemma4ToJson(locus.start);
      rl["lemma4_start_limit"] = Lemma4ToJson(locus.start_limit);
      rl["lemma4_end"] = Lemma4ToJson(locus.end);
      rl["lemma4_end_limit"] = Lemma4ToJson(locus.end_limit);
      results["root_locus"][axis] = rl;
    }
    progress.Update(++done);

    // Preview analysis (Sec. II-C, IV-B) and Lemma 7.
    run.y_d = axis == "x" ? raster.x : raster.y;
    const double k_y = run.y_d.values.cwiseAbs().maxCoeff();
    const design::PreviewAnalysis a = design::AnalyzePreview(run.g, run.inv.poles, run.split, k_y, preview_opt);
    Json pv = Json::object();
    pv["l_min_rad_per_ms"] = a.l_min_rad_per_ms;
    pv["tp_rule_lmin_ms"] = a.tp_rule_lmin_ms;
    pv["dominant_unstable_pole_rad_per_ms"] = pipeline::ComplexToJson(a.dominant_unstable_pole_rad_per_ms);
    pv["tp_rule_dominant_ms"] = a.tp_rule_dominant_ms;
    pv["dominance_reasoning"] = a.dominance_reasoning;
    Json modes = Json::array();
    for (const auto& m : a.modes) {
      modes.push_back(Json{{"pole_rad_per_ms", pipeline::ComplexToJson(m.pole)},
                           {"input_residue", m.input_residue},
                           {"output_residue", m.output_residue},
                           {"relative_weight", m.relative_weight},
                           {"tp_rule_ms", m.tp_rule_ms},
                           {"tp_needed_ms", m.tp_needed_ms}});
    }
    pv["modes"] = modes;
    pv["tp_bound_ms"] = a.tp_bound_ms;
    pv["epsilon_angstrom"] = a.epsilon;
    pv["k1"] = a.K1;
    pv["k2"] = a.K2;
    pv["k_y_angstrom"] = a.K_y;
    pv["k_bar"] = a.K_bar;
    pv["alpha_rad_per_ms"] = a.alpha;
    pv["beta_rad_per_ms"] = a.beta;
    progress.Update(++done);

    // Sweep of E_i, E_o (eq. (30), Fig. 6), checked against the frequency-domain path.
    run.engine = std::make_unique<design::PreviewEngine>(run.g, run.split, run.y_d);
    const design::FrequencyDomainPreview freq(run.g, run.inv.g_opt, run.split, run.y_d);
    const std::vector<design::PreviewSweepPoint> sweep = design::SweepPreview(*run.engine, preview_opt.tp_ms);
    Json sw = Json::array();
    pipeline::CsvTable err_csv{{"tp_ms", "e_i", "e_o", "e_i_freq", "e_o_freq"}, {{}, {}, {}, {}, {}}};
    double check_i = 0.0, check_o = 0.0;
    for (const auto& p : sweep) {
      const design::PreviewSweepPoint f = freq.Errors(p.tp_ms);
      check_i = std::max(check_i, std::abs(p.e_i - f.e_i));
      check_o = std::max(check_o, std::abs(p.e_o - f.e_o));
      sw.push_back(Json{{"tp_ms", p.tp_ms}, {"e_i", p.e_i}, {"e_o", p.e_o}});
      err_csv.columns[0].push_back(p.tp_ms);
      err_csv.columns[1].push_back(p.e_i);
      err_csv.columns[2].push_back(p.e_o);
      err_csv.columns[3].push_back(f.e_i);
      err_csv.columns[4].push_back(f.e_o);
    }
    pv["sweep"] = sw;
    pv["sweep_frequency_check"] = check_i;
    pv["sweep_frequency_check_e_o"] = check_o;
    out.AddCsv("preview_errors_" + axis + ".csv", err_csv);
    progress.Update(++done);

    // The Fig. 7 cases and the DC-gain input.
    Json cases = Json::object();
    for (double tp : cases_spec.cases_ms) {
      run.cases.push_back(run.engine->Evaluate(tp));
      const design::PreviewSweepPoint p = run.engine->Errors(tp);
      const design::PreviewEngine::Finite& f = run.cases.back();
      cases[CaseLabel(tp) + "ms"] =
          Json{{"tp_ms", p.tp_ms}, {"e_i", p.e_i}, {"e_o", p.e_o}, {"e_i_pct", 100.0 * p.e_i},
               {"e_o_pct", 100.0 * p.e_o},
               {"max_input_error_v", (f.u - run.engine->UOpt()).cwiseAbs().maxCoeff()},
               {"max_output_difference_angstrom", (f.y - run.engine->YOpt()).cwiseAbs().maxCoeff()}};
    }
    pv["cases"] = cases;
    results["preview"][axis] = pv;
    design::SampledSignal u_dc = run.y_d;
    u_dc.values = run.y_d.values / sim::DcGain(run.g)(0, 0);
    run.y_dc = design::StableResponse(run.g, u_dc);
    {
      const Eigen::Index n = run.y_d.values.size();
      pipeline::CsvTable csv;
      csv.header.push_back("t_ms");
      std::vector<double> t(n);
      for (Eigen::Index k = 0; k < n; ++k) t[k] = run.y_d.h_ms * static_cast<double>(k);
      csv.columns.push_back(t);
      csv.header.push_back("u_opt_v");
      csv.columns.push_back(ToStd(run.engine->UOpt()));
      for (size_t c = 0; c < run.cases.size(); ++c) {
        csv.header.push_back("u_tp_" + CaseLabel(cases_spec.cases_ms[c]) + "ms_v");
        csv.columns.push_back(ToStd(run.cases[c].u));
      }
      csv.header.push_back("y_des_angstrom");
      csv.columns.push_back(ToStd(run.y_d.values));
      csv.header.push_back("y_opt_angstrom");
      csv.columns.push_back(ToStd(run.engine->YOpt()));
      csv.header.push_back("y_opt_minus_des_angstrom");  // Fig. 5
      csv.columns.push_back(ToStd(run.engine->YOpt() - run.y_d.values));
      for (size_t c = 0; c < run.cases.size(); ++c) {
        csv.header.push_back("y_tp_" + CaseLabel(cases_spec.cases_ms[c]) + "ms_angstrom");
        csv.columns.push_back(ToStd(run.cases[c].y));
      }
      csv.header.push_back("u_dc_v");
      csv.columns.push_back(ToStd(u_dc.values));
      csv.header.push_back("y_dc_angstrom");
      csv.columns.push_back(ToStd(run.y_dc));
      out.AddCsv("inputs_" + axis + ".csv", csv);
    }
    progress.Update(++done);
    runs.push_back(std::move(run));
  }

  // trajectories.csv over one frame (the y period); the periodic x signals repeat every x period.
  if (runs.size() == 2) {
    const AxisRun& x = runs[0];
    const AxisRun& y = runs[1];
    const Eigen::Index n = y.y_d.values.size();
    const Eigen::Index nx = x.y_d.values.size();
    pipeline::CsvTable csv;
    auto add = [&](const std::string& name, const Eigen::VectorXd& vx, const Eigen::VectorXd& vy) {
      std::vector<double> cx(n), cy(n);
      for (Eigen::Index k = 0; k < n; ++k) {
        cx[k] = vx(k % nx);
        cy[k] = vy(k);
      }
      csv.header.push_back("x_" + name + "_angstrom");
      csv.columns.push_back(std::move(cx));
      csv.header.push_back("y_" + name + "_angstrom");
      csv.columns.push_back(std::move(cy));
    };
    std::vector<double> t(n);
    for (Eigen::Index k = 0; k < n; ++k) t[k] = y.y_d.h_ms * static_cast<double>(k);
    csv.header.push_back("t_ms");
    csv.columns.push_back(t);
    add("des", x.y_d.values, y.y_d.values);
    add("dc_gain", x.y_dc, y.y_dc);
    add("optimal_inverse", x.engine->YOpt(), y.engine->YOpt());
    for (size_t c = 0; c < cases_spec.cases_ms.size(); ++c) {
      add("preview_" + CaseLabel(cases_spec.cases_ms[c]) + "ms", x.cases[c].y, y.cases[c].y);
    }
    out.AddCsv("trajectories.csv", csv);
    results["trajectories"] = Json{{"file", "trajectories.csv"}, {"samples", n},
                                   {"sample_time_ms", y.y_d.h_ms}, {"frame_ms", raster.frame_ms},
                                   {"period_ms", raster.period_ms}};
  }
  out.Commit(results);
  progress.Finish();
}

}  // namespace spm::preview_stage
