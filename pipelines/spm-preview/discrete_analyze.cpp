// `spm-preview analyze` on a discrete axis (see discrete_analyze.h). Only calls into libdesign/libsim;
// this file arranges their results into results.json and the CSV figures.
#include "discrete_analyze.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "spm/design/inversion/discrete_optimal_inverse.h"
#include "spm/design/inversion/discrete_preview.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/resample.h"

namespace spm::preview_stage {

namespace {

using pipeline::Json;

// The reference's sample time must equal the model's to this relative tolerance (the model file
// keeps 17 digits; h = 1 / (s_r N) computed in another order differs in the last bits).
constexpr double kSampleTimeRelTol = 1e-9;
// The stage's time unit is ms, the model file's s.
constexpr double kSPerMs = 1e-3;
// The longest exported preview (samples): the FIR taps are written in full to the file and the
// C header.
constexpr double kMaxExportPreviewSamples = 1e6;

/// m = round(T_p / h): the preview in whole samples (T_p and h in ms; the grid was checked by
/// RequirePreviewTimesOnGrid, so m fits an int).
int PreviewSamples(double tp_ms, double h_ms) { return static_cast<int>(std::lround(tp_ms / h_ms)); }

/// ln(z) / h for each z: the continuous-time equivalent of a discrete pole (rad/ms), so that the
/// poles compare with those of the continuous path.
sim::ComplexVector EquivalentS(const sim::ComplexVector& z, double h_ms) {
  sim::ComplexVector s;
  for (const sim::Complex& p : z) s.push_back(std::log(p) / h_ms);
  return s;
}

/// results.optinv.<axis> of a discrete model: the filter's size, its poles in z (and as ln z / h),
/// the delay handed to the preview, the mirror symmetry about the circle, the weights' deviation
/// from eq. (28) up to Nyquist.
Json DiscreteOptimalInverseJson(const design::DiscreteOptimalInverse& inv, const design::DiscreteWeights& w,
                                const sim::StateSpace& g) {
  Json oi = Json::object();
  oi["rho"] = inv.rho;
  oi["sample_time_ms"] = g.ts_s;
  oi["delay_samples"] = inv.delay_samples;
  oi["states"] = inv.g1_opt.NumStates();
  oi["states_before_reduction"] = inv.states_before_reduction;
  oi["poles_z"] = pipeline::ComplexListToJson(inv.poles);
  oi["unstable_poles_z"] = pipeline::ComplexListToJson(inv.unstable_poles);
  oi["poles_equivalent_rad_per_ms"] = pipeline::ComplexListToJson(EquivalentS(inv.poles, g.ts_s));
  oi["unstable_poles_equivalent_rad_per_ms"] = pipeline::ComplexListToJson(EquivalentS(inv.unstable_poles, g.ts_s));
  oi["symmetry_residual"] = inv.symmetry_residual;
  oi["min_circle_distance"] = inv.min_circle_distance;
  oi["dc_gain_angstrom_per_v"] = sim::DcGain(inv.g1)(0, 0);
  oi["weights_max_r_o_deviation"] = w.max_r_o_deviation;
  oi["weights_max_q_deviation"] = w.max_q_deviation;
  oi["nyquist_hz"] = w.nyquist_rad_per_ms * kHzPerRadPerMs;
  return oi;
}

/// results.split.<axis>: G_1,opt = G_s + G_u about the unit circle, checked on the [split] grid cut
/// at Nyquist (pi / h).
Json DiscreteSplitJson(const design::DiscreteOptimalInverse& inv, const design::StableUnstableSplit& split,
                       const SplitCheckSpec& grid, double nyquist_rad_per_ms) {
  const double w_max = std::min(grid.w_max_rad_per_ms, nyquist_rad_per_ms);
  const Eigen::VectorXd omega = sim::LogSpace(std::min(grid.w_min_rad_per_ms, 0.5 * w_max), w_max, grid.points);
  Json sp = Json::object();
  sp["stable_states"] = split.stable.NumStates();
  sp["unstable_states"] = split.unstable.NumStates();
  sp["sylvester_residual"] = split.sylvester_residual;
  sp["reorder_residual"] = split.reorder_residual;
  sp["sum_residual"] = design::SplitResidual(inv.g1_opt, split, omega);
  return sp;
}

/// results.bandwidth.<axis>: the -3 dB bandwidth (as BandwidthJson of the continuous path), on
/// 1e-3 .. min(1e3, pi / h) rad/ms.
Json DiscreteBandwidthJson(const sim::StateSpace& g, double nyquist_rad_per_ms) {
  const Eigen::VectorXd omega = sim::LogSpace(1e-3, std::min(1e3, nyquist_rad_per_ms), 4000);
  const std::optional<double> w = sim::BandwidthRad(g, omega);
  Json j = {{"bandwidth_hz", w ? Json(*w * kHzPerRadPerMs) : Json(nullptr)}};
  return pipeline::SetKind(j, pipeline::ValueKind::kPredicted);
}

/// The preview-time analysis in samples (the discrete Remark 12 and Lemma 7, AnalyzeDiscretePreview)
/// as the start of results.preview.<axis>.
Json DiscretePreviewAnalysisJson(const design::DiscretePreviewAnalysis& a, double h_ms, double epsilon) {
  Json pv = Json::object();
  pv["sample_time_ms"] = h_ms;
  pv["dominant_unstable_pole_z"] = pipeline::ComplexToJson(a.dominant_unstable_pole);
  pv["decay_per_sample"] = a.decay_per_sample;
  pv["tp_rule_samples"] = a.tp_rule_samples;
  pv["tp_rule_ms"] = a.tp_rule_samples * h_ms;
  pv["plant_l1_norm_angstrom_per_v"] = a.plant_l1_norm;
  pv["x_max"] = a.x_max;
  pv["epsilon_angstrom"] = epsilon;
  pv["tp_bound_samples"] = a.tp_bound_samples >= 0 ? Json(a.tp_bound_samples) : Json(nullptr);
  pv["tp_bound_ms"] = a.tp_bound_samples >= 0 ? Json(a.tp_bound_samples * h_ms) : Json(nullptr);
  return pv;
}

/// The E_i, E_o sweep (eq. (30)) over [preview].tp_ms rounded to samples into pv["sweep"] (rows
/// tp_ms = m h, tp_samples = m, e_i, e_o) and preview_errors_<axis>.csv.
void AddDiscreteSweep(const design::DiscretePreviewEngine& engine, const std::vector<double>& tp_ms,
                      const std::string& axis, Json& pv, pipeline::OutputDir& out) {
  Json sw = Json::array();
  pipeline::CsvTable csv{{"tp_ms", "tp_samples", "e_i", "e_o"}, {{}, {}, {}, {}}};
  for (double tp : tp_ms) {
    const design::DiscretePreviewPoint p = engine.Errors(PreviewSamples(tp, engine.SampleTime()));
    sw.push_back(Json{{"tp_ms", p.tp_ms}, {"tp_samples", p.tp_samples}, {"e_i", p.e_i}, {"e_o", p.e_o}});
    csv.columns[0].push_back(p.tp_ms);
    csv.columns[1].push_back(static_cast<double>(p.tp_samples));
    csv.columns[2].push_back(p.e_i);
    csv.columns[3].push_back(p.e_o);
  }
  pv["sweep"] = sw;
  out.AddCsv("preview_errors_" + axis + ".csv", csv);
}

/// The [preview] case of m samples as the continuous path's PreviewCase (for CasesJson, InputsCsv).
design::PreviewCase DiscreteCase(const design::DiscretePreviewEngine& engine, int tp_samples) {
  design::PreviewCase c;
  c.finite = engine.Evaluate(tp_samples);
  const design::DiscretePreviewPoint p = engine.Errors(tp_samples);
  c.errors = design::PreviewSweepPoint{p.tp_ms, p.e_i, p.e_o};
  c.max_input_error_v = (c.finite.u - engine.UOpt()).cwiseAbs().maxCoeff();
  c.max_output_difference_angstrom = (c.finite.y - engine.YOpt()).cwiseAbs().maxCoeff();
  return c;
}

/// model_source.<axis>.resample: what the conversion of a model to the reference's sample time did
/// (sim::ResampleZoh) and how good it is.
Json ResampleJson(const sim::ResampleResult& r, double from_ts_s, double to_ts_s) {
  Json j = Json::object();
  j["method"] = "ZOH inverse (d2c by the matrix logarithm), then ZOH at to_ts_s";
  j["from_ts_s"] = from_ts_s;
  j["to_ts_s"] = to_ts_s;
  j["log_residual"] = r.log_residual;
  j["frf_error_max_rel"] = r.frf_error_max_rel;
  j["frf_error_rms_rel"] = r.frf_error_rms_rel;
  j["frf_error_max_at_hz"] = r.frf_error_max_at_hz;
  j["frf_grid_max_hz"] = r.grid_max_hz;
  j["frf_grid_points"] = r.grid_points;
  j["delay_s"] = r.delay.delay_s;
  j["delay_samples"] = r.delay.delay_samples;
  j["residual_delay_s"] = r.delay.residual_delay_s;
  j["delay_handling"] = "n_d ts rounded to the nearest whole sample of to_ts_s; residual_delay_s dropped "
                        "(part of the FRF error)";
  return j;
}

/// m >= n_d: the preview the inverse of an axis delayed by n_d samples needs at least.
void RequirePreviewCoversDelay(double m, int n_d, const std::string& axis, const std::string& where) {
  Require(m >= n_d, where, m, fmt::format("a preview of at least the input delay of axis {} (n_d = {} samples)", axis, n_d));
}

/// The inverse [export] asks for on one axis (kind preview_inverse, docs/CONTROLLERS.md): the
/// filter of MakeDiscretePreviewFilter at m samples of preview, the delay folded into the taps
/// (FoldDelayIntoTaps), the causal part's ts in s. Appends it to ctx.controllers and returns
/// results.preview.<axis>.export. Throws InputError naming export.tp_samples (m < n_d, too long).
Json ExportPreviewInverse(const design::DiscretePreviewEngine& engine, const design::DiscretePreviewAnalysis& a,
                          const std::string& axis, const PreviewExportSpec& spec, const AnalyzeContext& ctx) {
  const int n_d = engine.DelaySamples();
  const double m_wanted = spec.tp_samples >= 0 ? spec.tp_samples : std::ceil(a.tp_rule_samples);
  const std::string where = ctx.config.Where("export.tp_samples");
  RequirePreviewCoversDelay(m_wanted, n_d, axis, where);
  Require(m_wanted <= kMaxExportPreviewSamples, where, m_wanted,
          fmt::format("a preview of at most {} samples (axis {}; set export.tp_samples)", kMaxExportPreviewSamples,
                      axis));
  const int m = static_cast<int>(m_wanted);
  const design::DiscretePreviewFir fir =
      design::FoldDelayIntoTaps(design::MakeDiscretePreviewFilter(engine.Split(), n_d, m));
  pipeline::PreviewInverseController c;
  c.info.name = "preview_inverse_" + pipeline::CIdentifier(axis);
  c.info.description = fmt::format(
      "finite-preview optimal inverse of axis {} (Zou & Devasia eqs. (19)-(21) in discrete time): preview "
      "{} samples, the input delay n_d = {} included; r in the model's output unit, u in its input unit",
      axis, m, n_d);
  c.info.inputs = {"r_angstrom"};
  c.info.output = "u_v";
  c.info.limits.anti_windup = "none: an open-loop feedforward (no limits in the design)";
  c.fir_taps = fir.taps;
  c.causal = fir.causal;
  c.causal.ts_s = engine.SampleTime() * kSPerMs;
  ctx.controllers.preview_inverse.push_back(c);
  const design::DiscretePreviewPoint p = engine.Errors(m);
  return Json{{"controller", c.info.name},
              {"tp_samples", m},
              {"tp_ms", p.tp_ms},
              {"tp_rule", spec.tp_samples >= 0 ? "export.tp_samples" : "ceil(tp_rule_samples)"},
              {"delay_samples", n_d},
              {"e_i", p.e_i},
              {"e_o", p.e_o}};
}

}  // namespace

void PutOnReferenceGrid(AxisModel& model, const design::RasterTrajectory& raster,
                        const sim::ResampleOptions& resample, const pipeline::Config& config) {
  const double ts_ms = model.g.ts_s;
  const double h_ms = (model.axis == "y" ? raster.y : raster.x).h_ms;
  const std::string where = config.Where("model." + model.axis + ".model_file");
  sim::StateSpace g1 = model.g;
  g1.input_delay_samples = 0;
  try {
    design::DiscreteParaConjugate(g1);  // a pole at z = 0 is refused before any axis runs
  } catch (const InputError& e) {
    throw e.WithWhere(where + " (" + e.Where() + ")");
  }
  if (std::abs(h_ms - ts_ms) <= kSampleTimeRelTol * ts_ms) return;
  sim::StateSpace g_s = model.g;  // ResampleZoh in seconds, the model file's unit
  g_s.ts_s = ts_ms * kSPerMs;
  sim::ResampleResult r;
  try {
    r = sim::ResampleZoh(g_s, h_ms * kSPerMs, resample);
  } catch (const InputError& e) {
    throw InputError("the discrete model cannot be converted to the reference's sample time (" + e.What() + ")",
                     where + " (" + e.Where() + ")", e.Value());
  }
  model.g = r.model;
  model.g.ts_s = h_ms;  // exactly the reference's grid (ms)
  (*model.source)["resample"] = ResampleJson(r, g_s.ts_s, h_ms * kSPerMs);
}

void RequireExportPreviewCoversDelay(const AxisModel& model, const PreviewExportSpec& spec,
                                     const pipeline::Config& config) {
  if (spec.tp_samples < 0) return;  // the rule includes n_d
  RequirePreviewCoversDelay(spec.tp_samples, model.g.input_delay_samples, model.axis,
                            config.Where("export.tp_samples"));
}

AxisSignals AnalyzeDiscreteAxis(const AxisModel& model, const design::RasterTrajectory& raster,
                                const AnalyzeOptions& o, const AnalyzeContext& ctx) {
  const std::string& axis = model.axis;
  const sim::StateSpace& g = model.g;
  const double h = g.ts_s;
  const design::DiscreteWeights w = design::DiscreteZouDevasiaWeights(o.weights, h);
  design::DiscreteOptimalInverse inv;
  design::StableUnstableSplit split;
  design::RootLocus locus;
  try {
    inv = design::DesignDiscreteOptimalInverse(g, w.weights, o.weights.rho, o.inverse);
    split = design::SplitInsideOutsideUnitCircle(inv.g1_opt);
    locus = design::ComputeDiscreteRootLocus(g, w.weights, o.locus, o.inverse);
  } catch (const InputError& e) {
    throw e.WithWhere(ctx.config.Where("model." + axis + ".model_file") + " (" + e.Where() + ")");
  }
  ctx.results["optinv"][axis] = DiscreteOptimalInverseJson(inv, w, g);
  ctx.results["bandwidth"][axis] = DiscreteBandwidthJson(g, w.nyquist_rad_per_ms);
  ctx.results["split"][axis] = DiscreteSplitJson(inv, split, o.split, w.nyquist_rad_per_ms);
  ctx.step();
  ctx.results["root_locus"][axis] = RootLocusResults(locus, axis, ctx.out, "z");
  ctx.step();

  const design::SampledSignal& y_d = axis == "y" ? raster.y : raster.x;
  const design::DiscretePreviewEngine engine(g, split, y_d);
  const design::DiscretePreviewAnalysis analysis =
      design::AnalyzeDiscretePreview(engine, o.preview.rule_factor, o.preview.epsilon);
  Json pv = DiscretePreviewAnalysisJson(analysis, h, o.preview.epsilon);
  pv["delay_samples"] = inv.delay_samples;
  pv["export"] = ExportPreviewInverse(engine, analysis, axis, o.exported, ctx);
  ctx.step();
  AddDiscreteSweep(engine, o.preview.tp_ms, axis, pv, ctx.out);
  ctx.step();
  std::vector<design::PreviewCase> cases;
  for (double tp : o.cases.cases_ms) cases.push_back(DiscreteCase(engine, PreviewSamples(tp, h)));
  pv["cases"] = CasesJson(cases, o.cases.cases_ms);
  for (size_t c = 0; c < cases.size(); ++c) {
    pv["cases"][CaseLabel(o.cases.cases_ms[c]) + "ms"]["tp_samples"] = PreviewSamples(o.cases.cases_ms[c], h);
  }
  const design::DcGainInverse dc = design::InvertDiscreteByDcGain(g, y_d);
  ctx.out.AddCsv("inputs_" + axis + ".csv",
                 InputsCsv(AxisInputs{y_d, engine.UOpt(), engine.YOpt(), cases, dc}, o.cases.cases_ms));
  ctx.results["preview"][axis] = pv;
  ctx.step();
  AxisSignals sig{axis, y_d, engine.YOpt(), dc.y, {}};
  for (const design::PreviewCase& c : cases) sig.y_cases.push_back(c.finite.y);
  return sig;
}

}  // namespace spm::preview_stage
