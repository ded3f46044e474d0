// `spm-preview analyze` (see preview_commands.h). Only calls into libdesign/libsim; this file
// arranges their results into results.json and the CSV figures, one builder per results section
// or figure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>

#include "analyze_common.h"
#include "discrete_analyze.h"
#include "preview_commands.h"
#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/pipeline/controller_export.h"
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

/// A frequency in rad/ms as Hz, null when absent.
Json HzOrNull(const std::optional<double>& w_rad_per_ms) {
  return w_rad_per_ms ? Json(*w_rad_per_ms * kHzPerRadPerMs) : Json(nullptr);
}

/// Binds every section (the axis models apart) of `config`.
AnalyzeOptions BindAnalyzeOptions(pipeline::Config& config) {
  AnalyzeOptions o;
  config.Bind("weights", o.weights);
  config.Bind("trajectory", o.trajectory);
  config.Bind("preview", o.preview);
  config.Bind("preview", o.cases);
  config.Bind("root_locus", o.locus);
  config.Bind("optimal_inverse", o.inverse);
  config.Bind("split", o.split);
  if (config.HasSection("weight_claims")) config.Bind("weight_claims", o.claims.emplace());
  return o;
}

/// The library counts preview samples round(T_p / h) in an int (PreviewEngine::PreviewSamples); a
/// scan rate whose sample grid h = 1 / (s_r N) is that fine would overflow it, so such a rate is
/// bad input here (exit 2) rather than a crash. Throws InputError naming trajectory.scan_rate_hz.
void RequirePreviewTimesOnGrid(const AnalyzeOptions& o, double h_ms, const pipeline::Config& config) {
  std::vector<double> tps = o.preview.tp_ms;
  tps.insert(tps.end(), o.cases.cases_ms.begin(), o.cases.cases_ms.end());
  for (double t : tps) {
    if (design::PreviewTimeFitsSampleGrid(t, h_ms)) continue;
    throw InputError("Violated constraint: the sample grid cannot resolve the scan period (T_p / h must "
                     "stay below 2^31 samples, h = 1 / (scan_rate_hz samples_per_period) = " +
                         ErrorValue(h_ms) + " ms at T_p = " + ErrorValue(t) + " ms)",
                     config.Where("trajectory.scan_rate_hz"), ErrorValue(o.trajectory.scan_rate_hz));
  }
}

/// The Fig. 3 claims about the weights of eq. (28) (Sec. IV-A): |q| > ratio |r| up to
/// claims.low_freq_hz and |r| > ratio |q| from claims.high_freq_hz on, r = rho r_o. Rows: the two
/// ratios at those frequencies and the frequencies where each ratio reaches `ratio` (the edges of
/// the claims), computed from the published weights (kind predicted).
Json WeightClaimsJson(const design::InverseWeights& w, double rho, const WeightClaimsSpec& claims) {
  const design::WeightDominance d = design::CompareWeights(w, rho, claims.low_freq_hz / kHzPerRadPerMs,
                                                           claims.high_freq_hz / kHzPerRadPerMs, claims.ratio);
  Json rows = Json::object();
  auto row = [&](const std::string& key, Json value) {
    Json j = {{"amount", std::move(value)}};
    rows[key] = pipeline::SetKind(j, pipeline::ValueKind::kPredicted);
  };
  row("q_over_r_at_low", d.q_over_r_at_low);
  row("r_over_q_at_high", d.r_over_q_at_high);
  row("q_over_r_edge_hz", HzOrNull(d.q_over_r_edge_rad_per_ms));
  row("r_over_q_edge_hz", HzOrNull(d.r_over_q_edge_rad_per_ms));
  return rows;
}

/// The -3 dB bandwidth of G (Sec. IV-A: "the operating bandwidth of 444 Hz for the x-dynamics";
/// the paper does not define it: the first frequency where |G| = |G(0)| / sqrt(2) is assumed), Hz,
/// searched on 1e-3 .. 1e3 rad/ms (0.16 Hz .. 160 kHz).
Json BandwidthJson(const sim::StateSpace& g) {
  Json j = {{"bandwidth_hz", HzOrNull(sim::BandwidthRad(g, sim::LogSpace(1e-3, 1e3, 4000)))}};
  return pipeline::SetKind(j, pipeline::ValueKind::kPredicted);
}

/// Everything computed for one axis that a later step or trajectories.csv needs.
struct AxisRun {
  std::string axis;
  sim::StateSpace g;
  design::OptimalInverse inv;
  design::StableUnstableSplit split;
  design::SampledSignal y_d;
  std::unique_ptr<design::PreviewEngine> engine;
  std::vector<design::PreviewCase> cases;  // [preview].cases_ms
  design::DcGainInverse dc;                // u = y_d / G(0), y = G u
};

/// G of one axis (continuous, s in rad/ms), its optimal inverse (eq. (6); Assumption 1 is checked inside, reported at
/// [model.<axis>]) and the split of G_opt (eqs. (17)-(18)).
AxisRun DesignAxis(const AxisModel& model, const design::InverseWeights& weights, const AnalyzeOptions& o,
                   const pipeline::Config& config) {
  AxisRun run;
  run.axis = model.axis;
  run.g = model.g;
  const std::string where = model.source ? "model." + model.axis + ".model_file" : "model." + model.axis;
  try {
    run.inv = design::DesignOptimalInverse(run.g, weights, o.weights.rho, o.inverse);
  } catch (const InputError& e) {
    throw e.WithWhere(config.Where(where) + " (" + e.Where() + ")");
  }
  run.split = design::SplitStableUnstable(run.inv.g_opt);
  return run;
}

/// results.optinv.<axis>: the filter's size, poles, symmetry and the QZ cross-check of its poles
/// (the zeros of G_rq on its Rosenbrock pencil, the root-locus path).
Json OptimalInverseJson(const AxisRun& run, const design::InverseWeights& weights, double rho) {
  Json oi = Json::object();
  oi["rho"] = run.inv.rho;
  oi["states"] = run.inv.g_opt.NumStates();
  oi["states_before_reduction"] = run.inv.states_before_reduction;
  oi["poles_rad_per_ms"] = pipeline::ComplexListToJson(run.inv.poles);
  oi["unstable_poles_rad_per_ms"] = pipeline::ComplexListToJson(run.inv.unstable_poles);
  oi["symmetry_residual"] = run.inv.symmetry_residual;
  const design::PoleCrosscheck qz = design::CrosscheckPolesByQz(run.g, weights, rho, run.inv.poles);
  oi["pole_crosscheck_qz"] = qz.worst_relative_distance;
  oi["pole_crosscheck_qz_count"] = qz.qz_count;
  oi["min_axis_distance"] = run.inv.min_axis_distance;
  oi["dc_gain_angstrom_per_v"] = sim::DcGain(run.g)(0, 0);
  return oi;
}

/// results.split.<axis>: the sizes of G_s, G_u and the residuals of the split, G_s + G_u = G_opt
/// checked on the [split] grid.
Json SplitJson(const AxisRun& run, const Eigen::VectorXd& split_omega) {
  Json sp = Json::object();
  sp["stable_states"] = run.split.stable.NumStates();
  sp["unstable_states"] = run.split.unstable.NumStates();
  sp["sylvester_residual"] = run.split.sylvester_residual;
  sp["reorder_residual"] = run.split.reorder_residual;
  sp["sum_residual"] = design::SplitResidual(run.inv.g_opt, run.split, split_omega);
  return sp;
}

/// The preview-time analysis (Sec. II-C, IV-B, Remark 12, Lemma 7) as the start of
/// results.preview.<axis>.
Json PreviewAnalysisJson(const design::PreviewAnalysis& a) {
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
  return pv;
}

/// Fig. 6: the E_i, E_o sweep (eq. (30)) into `pv` (sweep and its frequency-domain check) and
/// preview_errors_<axis>.csv with both paths.
void AddSweepResults(const design::CheckedPreviewSweep& s, const std::string& axis, Json& pv,
                     pipeline::OutputDir& out) {
  Json sw = Json::array();
  pipeline::CsvTable csv{{"tp_ms", "e_i", "e_o", "e_i_freq", "e_o_freq"}, {{}, {}, {}, {}, {}}};
  for (size_t k = 0; k < s.time_domain.size(); ++k) {
    const design::PreviewSweepPoint& p = s.time_domain[k];
    const design::PreviewSweepPoint& f = s.frequency_domain[k];
    sw.push_back(Json{{"tp_ms", p.tp_ms}, {"e_i", p.e_i}, {"e_o", p.e_o}});
    csv.columns[0].push_back(p.tp_ms);
    csv.columns[1].push_back(p.e_i);
    csv.columns[2].push_back(p.e_o);
    csv.columns[3].push_back(f.e_i);
    csv.columns[4].push_back(f.e_o);
  }
  pv["sweep"] = sw;
  pv["sweep_frequency_check"] = s.max_e_i_difference;
  pv["sweep_frequency_check_e_o"] = s.max_e_o_difference;
  out.AddCsv("preview_errors_" + axis + ".csv", csv);
}

/// The preview steps of one axis (Sec. II-C, IV-B; Figs. 5-7): the analysis, the E_i/E_o sweep
/// checked against the frequency-domain path, the Fig. 7 cases and the DC-gain input. Fills
/// run.y_d, engine, cases and dc; returns results.preview.<axis>; two progress steps.
Json PreviewResults(AxisRun& run, const design::RasterTrajectory& raster, const AnalyzeOptions& o,
                    pipeline::OutputDir& out, const std::function<void()>& step) {
  run.y_d = run.axis == "y" ? raster.y : raster.x;  // y: the staircase; x and any other axis: the triangle
  const double k_y = run.y_d.values.cwiseAbs().maxCoeff();
  Json pv = PreviewAnalysisJson(design::AnalyzePreview(run.g, run.inv.poles, run.split, k_y, o.preview));
  step();
  run.engine = std::make_unique<design::PreviewEngine>(run.g, run.split, run.y_d);
  const design::FrequencyDomainPreview freq(run.g, run.inv.g_opt, run.split, run.y_d);
  AddSweepResults(design::SweepPreviewChecked(*run.engine, freq, o.preview.tp_ms), run.axis, pv, out);
  step();
  for (double tp : o.cases.cases_ms) run.cases.push_back(design::EvaluatePreviewCase(*run.engine, tp));
  pv["cases"] = CasesJson(run.cases, o.cases.cases_ms);
  run.dc = design::InvertByDcGain(run.g, run.y_d);
  const AxisInputs inputs{run.y_d, run.engine->UOpt(), run.engine->YOpt(), run.cases, run.dc};
  out.AddCsv("inputs_" + run.axis + ".csv", InputsCsv(inputs, o.cases.cases_ms));
  return pv;
}

/// trajectories.csv over one frame (the y period) for spm-image (Table I): the desired, DC-gain,
/// optimal-inverse and case outputs of both axes; the periodic x signals repeat every x period.
/// Returns results.trajectories.
Json TrajectoriesResults(const AxisSignals& x, const AxisSignals& y, const design::RasterTrajectory& raster,
                         const std::vector<double>& cases_ms, pipeline::OutputDir& out) {
  const Eigen::Index n = y.y_d.values.size();
  pipeline::CsvTable csv;
  auto add = [&](const std::string& name, const Eigen::VectorXd& vx, const Eigen::VectorXd& vy) {
    csv.header.push_back("x_" + name + "_angstrom");
    csv.columns.push_back(ToStd(design::RepeatPeriodically(vx, n)));
    csv.header.push_back("y_" + name + "_angstrom");
    csv.columns.push_back(ToStd(vy.head(n)));
  };
  csv.header.push_back("t_ms");
  csv.columns.push_back(ToStd(design::SampleTimesMs(y.y_d)));
  add("des", x.y_d.values, y.y_d.values);
  add("dc_gain", x.y_dc, y.y_dc);
  add("optimal_inverse", x.y_opt, y.y_opt);
  for (size_t c = 0; c < cases_ms.size(); ++c) {
    add("preview_" + CaseLabel(cases_ms[c]) + "ms", x.y_cases[c], y.y_cases[c]);
  }
  out.AddCsv("trajectories.csv", csv);
  return Json{{"file", "trajectories.csv"}, {"samples", n}, {"sample_time_ms", y.y_d.h_ms},
              {"frame_ms", raster.frame_ms}, {"period_ms", raster.period_ms}};
}

/// The continuous path of one axis (s in rad/ms): inverse, split, root locus, preview; fills
/// results.<section>.<axis>; five progress steps. Returns what trajectories.csv takes from it.
AxisSignals AnalyzeContinuousAxis(const AxisModel& model, const design::InverseWeights& weights,
                                  const design::RasterTrajectory& raster, const AnalyzeOptions& o,
                                  const AnalyzeContext& ctx) {
  const std::string& axis = model.axis;
  Json& results = ctx.results;
  AxisRun run = DesignAxis(model, weights, o, ctx.config);
  results["optinv"][axis] = OptimalInverseJson(run, weights, o.weights.rho);
  results["bandwidth"][axis] = BandwidthJson(run.g);
  const Eigen::VectorXd split_omega = sim::LogSpace(o.split.w_min_rad_per_ms, o.split.w_max_rad_per_ms, o.split.points);
  results["split"][axis] = SplitJson(run, split_omega);
  ctx.step();
  const design::RootLocus locus = design::ComputeRootLocus(run.g, weights, o.locus, o.inverse);
  results["root_locus"][axis] = RootLocusResults(locus, axis, ctx.out, "rad_per_ms");
  ctx.step();
  results["preview"][axis] = PreviewResults(run, raster, o, ctx.out, ctx.step);
  ctx.step();
  AxisSignals sig{axis, run.y_d, run.engine->YOpt(), run.dc.y, {}};
  for (const design::PreviewCase& c : run.cases) sig.y_cases.push_back(c.finite.y);
  return sig;
}

}  // namespace

/// The Lemma 4 check at one end of the locus as JSON (points with the key suffix `unit`).
Json Lemma4ToJson(const design::Lemma4Limit& l, const std::string& unit) {
  Json j = Json::object();
  j["rho"] = l.rho;
  j["max_distance"] = l.max_distance;
  j["expected_" + unit] = pipeline::ComplexListToJson(l.expected);
  j["matched_" + unit] = pipeline::ComplexListToJson(l.matched);
  j["distance"] = l.distance;
  j["unmatched_count"] = l.unmatched.size();
  return j;
}

Json RootLocusResults(const design::RootLocus& locus, const std::string& axis, pipeline::OutputDir& out,
                      const std::string& unit) {
  pipeline::CsvTable csv{{"rho", "branch", "re_" + unit, "im_" + unit}, {{}, {}, {}, {}}};
  for (const design::LocusPoint& p : design::FiniteLocusPoints(locus)) {
    csv.columns[0].push_back(p.rho);
    csv.columns[1].push_back(static_cast<double>(p.branch));
    csv.columns[2].push_back(p.pole.real());
    csv.columns[3].push_back(p.pole.imag());
  }
  out.AddCsv("root_locus_" + axis + ".csv", csv);
  Json rl = Json::object();
  rl["num_rho"] = locus.rho.size();
  rl["num_refined"] = locus.num_refined;
  rl["num_branches"] = locus.poles.cols();
  rl["lemma4_start"] = Lemma4ToJson(locus.start, unit);
  rl["lemma4_start_limit"] = Lemma4ToJson(locus.start_limit, unit);
  rl["lemma4_end"] = Lemma4ToJson(locus.end, unit);
  rl["lemma4_end_limit"] = Lemma4ToJson(locus.end_limit, unit);
  return rl;
}

Json CasesJson(const std::vector<design::PreviewCase>& cases, const std::vector<double>& cases_ms) {
  Json j = Json::object();
  for (size_t c = 0; c < cases.size(); ++c) {
    const design::PreviewSweepPoint& p = cases[c].errors;
    j[CaseLabel(cases_ms[c]) + "ms"] =
        Json{{"tp_ms", p.tp_ms}, {"e_i", p.e_i}, {"e_o", p.e_o}, {"e_i_pct", 100.0 * p.e_i},
             {"e_o_pct", 100.0 * p.e_o}, {"max_input_error_v", cases[c].max_input_error_v},
             {"max_output_difference_angstrom", cases[c].max_output_difference_angstrom}};
  }
  return j;
}

pipeline::CsvTable InputsCsv(const AxisInputs& run, const std::vector<double>& cases_ms) {
  pipeline::CsvTable csv;
  auto add = [&](const std::string& name, const Eigen::VectorXd& v) {
    csv.header.push_back(name);
    csv.columns.push_back(ToStd(v));
  };
  add("t_ms", design::SampleTimesMs(run.y_d));
  add("u_opt_v", run.u_opt);
  for (size_t c = 0; c < run.cases.size(); ++c) add("u_tp_" + CaseLabel(cases_ms[c]) + "ms_v", run.cases[c].finite.u);
  add("y_des_angstrom", run.y_d.values);
  add("y_opt_angstrom", run.y_opt);
  add("y_opt_minus_des_angstrom", run.y_opt - run.y_d.values);  // Fig. 5
  for (size_t c = 0; c < run.cases.size(); ++c) {
    add("y_tp_" + CaseLabel(cases_ms[c]) + "ms_angstrom", run.cases[c].finite.y);
  }
  add("u_dc_v", run.dc.u.values);
  add("y_dc_angstrom", run.dc.y);
  return csv;
}

void RunAnalyze(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  AnalyzeOptions o = BindAnalyzeOptions(config);
  auto axes = BindAxisModels(config);
  const bool any_discrete =
      std::any_of(axes.begin(), axes.end(), [](const AxisModel& m) { return m.g.IsDiscrete(); });
  if (any_discrete || config.HasSection("resample")) config.Bind("resample", o.resample);
  if (any_discrete || config.HasSection("export")) config.Bind("export", o.exported);
  config.CheckAllConsumed();
  if (axes.empty()) throw InputError("no model given", "[model.x] or [model.y]", "none");

  const design::InverseWeights weights = design::ZouDevasiaWeights(o.weights);
  const design::RasterTrajectory raster = design::RasterScan(o.trajectory);
  RequirePreviewTimesOnGrid(o, raster.x.h_ms, config);
  for (AxisModel& model : axes) {
    if (!model.g.IsDiscrete()) continue;
    PutOnReferenceGrid(model, raster, o.resample, config);
    RequireExportPreviewCoversDelay(model, o.exported, config);
  }

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-preview analyze", config.Resolved());
  for (const char* section : {"optinv", "split", "root_locus", "preview"}) results[section] = Json::object();
  if (o.claims) results["weight_claims"] = WeightClaimsJson(weights, o.weights.rho, *o.claims);
  results["bandwidth"] = Json::object();
  constexpr int kStepsPerAxis = 5;
  pipeline::Progress progress("spm-preview", "analyze", kStepsPerAxis * static_cast<long>(axes.size()),
                              options.quiet);
  long done = 0;
  const std::function<void()> step = [&] { progress.Update(++done); };
  pipeline::ControllerSet controllers;
  controllers.stage = "preview";
  controllers.run = pipeline::RunComment("spm-preview analyze", options.config_path);
  const AnalyzeContext ctx{config, out, results, step, controllers};
  std::vector<AxisSignals> signals;
  for (const AxisModel& model : axes) {
    if (model.source) results["model_source"][model.axis] = *model.source;
    signals.push_back(model.g.IsDiscrete() ? AnalyzeDiscreteAxis(model, raster, o, ctx)
                                           : AnalyzeContinuousAxis(model, weights, raster, o, ctx));
  }
  auto signals_of = [&](const char* axis) -> const AxisSignals* {
    for (const AxisSignals& s : signals) {
      if (s.axis == axis) return &s;
    }
    return nullptr;
  };
  if (const AxisSignals *x = signals_of("x"), *y = signals_of("y"); x && y) {  // the image needs both scan axes
    results["trajectories"] = TrajectoriesResults(*x, *y, raster, o.cases.cases_ms, out);
  }
  if (!controllers.preview_inverse.empty()) results["controllers"] = pipeline::WriteControllers(controllers, out);
  out.Commit(results);
  progress.Finish();
}

}  // namespace spm::preview_stage
