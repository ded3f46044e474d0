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

namespace spm::preview_stage {

namespace {

using pipeline::Json;

// The reference's sample time must equal the model's to this relative tolerance (the model file
// keeps 17 digits; h = 1 / (s_r N) computed in another order differs in the last bits).
constexpr double kSampleTimeRelTol = 1e-9;
// The stage's time unit is ms, the model file's s.
constexpr double kSPerMs = 1e-3;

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

}  // namespace

void RequireReferenceOnModelGrid(const AxisModel& model, const design::RasterTrajectory& raster,
                                 const pipeline::Config& config) {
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
  throw InputError("the reference is not sampled at the discrete model's sample time (set trajectory."
                   "samples_per_period so that 1 / (scan_rate_hz samples_per_period) = ts_s; no resampling)",
                   where, fmt::format("ts_s = {:.9g} s, reference h = {:.9g} s", ts_ms * kSPerMs, h_ms * kSPerMs));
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
  Json pv = DiscretePreviewAnalysisJson(
      design::AnalyzeDiscretePreview(engine, o.preview.rule_factor, o.preview.epsilon), h, o.preview.epsilon);
  pv["delay_samples"] = inv.delay_samples;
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
