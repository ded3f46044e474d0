#include "run_lqr.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "given_model.h"
#include "lqr_specs.h"
#include "spm/plants/npxy100a_stage.h"
#include "spm/design/lq/clqr.h"
#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/ident/delay.h"
#include "spm/ident/era.h"
#include "spm/ident/frf_estimate.h"
#include "spm/ident/refine.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/value_kind.h"
#include "spm/pipeline/progress.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/simulate.h"
#include "spm/sim/swept_sine.h"

namespace spm::lqr_stage {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pipeline::Json;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

Json OptionalToJson(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

/// Writes an Options struct's fields (VisitFields) as a JSON object.
template <class Options>
Json FieldsToJson(Options options) {
  Json j = Json::object();
  options.VisitFields([&](const char* name, auto& value, const char*, const char*) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::vector<std::complex<double>>>) {
      j[name] = pipeline::ComplexListToJson(value);
    } else {
      j[name] = value;
    }
  });
  return j;
}

/// G_1 and G_2 of the design: identified (swept sines on the truth, FRF estimate, delay removal,
/// ERA, refinement) or given (ident.model_file; then frf is empty and era_order 0).
struct Identified {
  ident::FrfData frf;
  sim::StateSpace g1;  ///< with input_delay_samples = n_d
  sim::StateSpace g2;  ///< delay states appended
  int era_order = 0;
  std::string refine_status = "not_run";
};

Identified Identify(const sim::StateSpace& truth, const IdentSpec& spec) {
  const double ts = truth.ts_s;
  Require(spec.freq_max_hz < 0.5 / ts, "IdentSpec::freq_max_hz", spec.freq_max_hz, "freq_max_hz < Nyquist");
  sim::SweptSineOptions sine;
  sine.amplitude_v = spec.amplitude_v;
  sine.settle_time_s = spec.settle_time_s;
  sine.settle_periods = 20;
  sine.num_periods = spec.num_periods;
  sine.snr_db = spec.noise_snr_db;
  sine.seed = spec.seed;
  sine.Validate();
  ident::FrfEstimateOptions est;
  est.num_blocks = spec.num_blocks;
  const auto estimate =
      ident::EstimateFrf(sim::SweptSine(truth, sim::LogSpace(spec.freq_min_hz, spec.freq_max_hz, spec.points), sine), est);
  ident::DelayOptions delay;
  delay.mode = ident::DelayMode::kKnown;
  delay.delay_samples = truth.input_delay_samples;
  const ident::DelayResult d = ident::HandleDelay(estimate.frf, ts, delay);
  ident::EraOptions era_options;
  era_options.order = spec.order;
  era_options.hankel_rows = spec.hankel_size;
  era_options.hankel_cols = spec.hankel_size;
  const ident::EraResult era = ident::EraFromFrf(d.frf, ts, d.delay_samples, era_options);
  Identified id;
  id.frf = estimate.frf;
  id.era_order = era.order;
  id.g1 = era.g1;
  if (spec.refine) {
    const auto refined = ident::Refine(estimate.frf, era.g1, d.delay_samples, ident::RefineOptions{}, estimate.rel_std);
    if (refined.status == ident::RefineStatus::kFailed) {
      throw NumericalError("refinement failed (" + refined.optimizer_message + ")", "ident.refine",
                           "optimizer code " + std::to_string(refined.optimizer_code));
    }
    id.g1 = refined.g1;
    id.refine_status = refined.optimizer_message;
  }
  id.g1.D.setZero();  // G_1 = {A, B, C, 0} (eq. (21))
  id.g1.input_delay_samples = d.delay_samples;
  id.g2 = sim::AppendDelayStates(id.g1);
  return id;
}

/// The given G_1 (ReadGivenG1, with n_d set) in place of the identification: G_2 appended.
Identified FromGivenModel(const sim::StateSpace& g1) {
  Identified id;
  id.g1 = g1;
  id.g2 = sim::AppendDelayStates(g1);
  return id;
}

/// The label of a Table I row (settling.table): controller_mode_move, e.g. "clqr_sim_1".
std::string SettlingLabel(const std::string& controller, const std::string& mode, size_t move) {
  return fmt::format("{}_{}_{}", controller, mode, move);
}

Json RunToJson(const design::ClosedLoopRun& run, size_t j) {
  Json r = Json::object();
  r["settling_time_s"] = OptionalToJson(run.settling_time_s[j]);
  r["max_abs_u_v"] = run.max_abs_u_v[j];
  r["max_abs_du_v"] = run.max_abs_du_v[j];
  r["overshoot_pct"] = run.overshoot_pct[j];
  return r;
}

/// Step-response figure: time, reference, responses and inputs of two runs, settling band.
pipeline::CsvTable ResponseCsv(const design::ClosedLoopRun& sim_run, const design::ClosedLoopRun& exp_run,
                               const std::vector<double>& setpoints, double band, const VectorXd* y_star) {
  pipeline::CsvTable t{{"t_s", "y_ref_um", "y_sim_um", "y_exp_um", "u_sim_v", "u_exp_v", "v_exp_v",
                        "band_lo_um", "band_hi_um"},
                       std::vector<std::vector<double>>(9)};
  if (y_star) t.header.push_back("y_star_um"), t.columns.emplace_back();
  size_t seg = 0;
  for (Eigen::Index k = 0; k < sim_run.t_s.size(); ++k) {
    while (seg + 1 < sim_run.segment_start.size() && k >= sim_run.segment_start[seg + 1]) ++seg;
    const double from = seg == 0 ? 0.0 : setpoints[seg - 1], to = setpoints[seg];
    const double half = band * std::abs(to - from);
    const double vals[] = {sim_run.t_s(k), sim_run.y_ref(k), sim_run.y(k), exp_run.y(k), sim_run.u_v(k),
                           exp_run.u_v(k), exp_run.v_v(k), to - half, to + half};
    for (int c = 0; c < 9; ++c) t.columns[c].push_back(vals[c]);
    if (y_star) t.columns[9].push_back((*y_star)(k));
  }
  return t;
}

/// One CSV per kind for the report's pole-zero maps (<stem>_k<kind>.csv, columns re, im), keeping
/// the values with |z| <= 1.5 so that far discrete zeros (e.g. ZOH sampling zeros near -14) do not
/// squeeze the unit circle; the full sets stay in <stem>.csv.
void WritePoleZeroKinds(pipeline::OutputDir& out, const std::string& stem, const std::vector<sim::ComplexVector>& kinds) {
  for (size_t k = 0; k < kinds.size(); ++k) {
    pipeline::CsvTable t{{"re", "im"}, std::vector<std::vector<double>>(2)};
    for (const auto& z : kinds[k]) {
      if (std::abs(z) > 1.5) continue;
      t.columns[0].push_back(z.real());
      t.columns[1].push_back(z.imag());
    }
    out.AddCsv(stem + "_k" + std::to_string(k) + ".csv", t);
  }
}

}  // namespace

void RunLqr(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  plants::StageSurrogateParams surrogate;
  plants::SurrogateCalibrationOptions calibration;
  ActuatorSpec actuator_spec;
  IdentSpec ident_spec;
  design::PoleRecipeOptions recipe;
  design::ObserverOptions observer_options;
  // The observer DARE is not preceded by the library's PBH pre-check (for the stable G_1 of an
  // identification it tests no mode and changes no number): a given model's unobservable mode on
  // or outside the unit circle reaches the DARE, which reports "no stabilizing solution" (exit 1);
  // those strictly inside are rejected on entry by ReadGivenG1 (exit 2). See given_model.h. The
  // stage's default, set before binding: results.json's config shows it (observer.riccati).
  observer_options.riccati.check_pbh = false;
  EstimatorCheckSpec estimator_check;
  SweepSpec sweep_spec;
  design::InverseLqrOptions inverse_options;
  ClqrSpec clqr_spec;
  OfflineFitSpec offline_fit;
  // The settling band of Table I (the library's 1 %, as the sweep and the slew calibration use it),
  // passed on explicitly wherever the stage simulates or plots settling.
  const design::TrackingSimOptions tracking_sim;
  config.Bind("surrogate", surrogate);
  config.Bind("surrogate.calibration", calibration);
  config.Bind("actuator", actuator_spec);
  config.Bind("ident", ident_spec);
  config.Bind("place", recipe);
  config.Bind("observer", observer_options);
  config.Bind("estimator_check", estimator_check);
  config.Bind("sweep", sweep_spec);
  config.Bind("inverse_lqr", inverse_options);
  config.Bind("clqr", clqr_spec);
  config.Bind("fitted_offline", offline_fit);
  config.CheckAllConsumed();
  for (const auto& label : offline_fit.rows) {
    bool known = false;
    for (const char* controller : {"linear", "clqr"}) {
      for (const char* mode : {"sim", "experiment"}) {
        for (size_t j = 1; j <= clqr_spec.setpoints_um.size(); ++j) {
          known = known || label == SettlingLabel(controller, mode, j);
        }
      }
    }
    Require(known, config.Where("fitted_offline.rows"), label, "a settling.table label (controller_mode_move)");
  }
  Require(std::abs(recipe.sample_time_s - surrogate.sample_time_s) <= 1e-12 * surrogate.sample_time_s,
          config.Where("place.sample_time_s"), recipe.sample_time_s, "equal to surrogate.sample_time_s");
  // A given G_1 (ident.model_file) is read and checked on entry, before the calibration runs.
  const bool given = !ident_spec.model_file.empty();
  const std::string model_where = given ? config.Where("ident.model_file") : "";
  std::optional<sim::StateSpace> given_g1;
  if (given) {
    given_g1 = ReadGivenG1(config, ident_spec, surrogate.sample_time_s, surrogate.delay_samples,
                           observer_options.riccati.pbh_tol, observer_options.riccati.boundary_tol);
  }

  pipeline::Progress progress("spm-lqr", "afm_clqr pipeline", 7, options.quiet);
  Json results = pipeline::StartResults("spm-lqr run", config.Resolved());
  pipeline::OutputDir out(options.out_dir);

  // 1. Truth surrogate and its calibration.
  const plants::SurrogateCalibration cal =
      plants::CalibrateSurrogate(surrogate, recipe, calibration, actuator_spec.u_max_v);
  const sim::StateSpace truth = plants::BuildStageSurrogate(cal.params);
  const auto actuator = sim::MakeSaturationSlewChain(actuator_spec.u_max_v, actuator_spec.slew_max_v_per_sample);
  progress.Update(1);

  // 2. Identification, or the given G_1 (the truth still plays "experiment").
  const Identified id = given ? FromGivenModel(*given_g1) : Identify(truth, ident_spec);
  const sim::StateSpace& g1 = id.g1;
  const sim::StateSpace& g2 = id.g2;
  const int n_s = g1.NumStates(), n_d = g1.input_delay_samples;
  results["model_g1"] = pipeline::ModelToJson(g1);
  results["model_g2"] = pipeline::ModelToJson(g2);
  results["ident"] = {{"source", given ? "model_file" : "identified"},
                      {"era_order", given ? Json(nullptr) : Json(id.era_order)},
                      {"delay_samples", n_d}, {"refine_status", id.refine_status},
                      {"poles_g1", pipeline::ComplexListToJson(sim::Poles(g1))},
                      {"zeros_g1", pipeline::ComplexListToJson(sim::TransmissionZerosQz(g1))},
                      {"poles_truth", pipeline::ComplexListToJson(sim::Poles(truth))}};
  {
    const VectorXd f = sim::LogSpace(ident_spec.freq_min_hz, ident_spec.freq_max_hz, 400);
    const VectorXd w = 2.0 * std::numbers::pi * f;
    sim::StateSpace truth2 = sim::AppendDelayStates(truth);
    const Eigen::VectorXcd gt = sim::FrequencyResponseSiso(truth2, w), gi = sim::FrequencyResponseSiso(g2, w);
    const VectorXd pt = sim::UnwrappedPhaseDeg(gt), pi = sim::UnwrappedPhaseDeg(gi);
    pipeline::CsvTable bode{{"freq_hz", "truth_mag_db", "ident_mag_db", "truth_phase_deg", "ident_phase_deg"},
                            std::vector<std::vector<double>>(5)};
    double max_rel = 0.0;
    for (Eigen::Index i = 0; i < f.size(); ++i) {
      const double vals[] = {f(i), 20 * std::log10(std::abs(gt(i))), 20 * std::log10(std::abs(gi(i))), pt(i), pi(i)};
      for (int c = 0; c < 5; ++c) bode.columns[c].push_back(vals[c]);
      if (f(i) <= 5000.0) max_rel = std::max(max_rel, std::abs(gi(i) - gt(i)) / std::abs(gt(i)));
    }
    results["ident"]["max_rel_frf_error_to_5khz"] = max_rel;
    if (given) {
      results["ident"]["model_file"] = config.ResolvePath(ident_spec.model_file).string();
      results["ident"]["model_key"] = ident_spec.model_key;
    }
    out.AddCsv("bode_ident_vs_truth.csv", bode);
  }
  if (!given) {  // the measured FRF of the experiment (none for a given model)
    pipeline::CsvTable meas{{"freq_hz", "mag_db", "phase_deg"}, std::vector<std::vector<double>>(3)};
    const VectorXd pm = sim::UnwrappedPhaseDeg(id.frf.response);
    for (Eigen::Index i = 0; i < id.frf.freq_hz.size(); ++i) {
      meas.columns[0].push_back(id.frf.freq_hz(i));
      meas.columns[1].push_back(20 * std::log10(std::abs(id.frf.response(i))));
      meas.columns[2].push_back(pm(i));
    }
    out.AddCsv("frf_measured.csv", meas);
  }
  // Feasibility of every setpoint (u_ss within the saturation) before the design: an infeasible
  // QP of (28) in Sec. IV (exit 1, nothing written).
  for (size_t i = 0; i < clqr_spec.setpoints_um.size(); ++i) {
    const double y = clqr_spec.setpoints_um[i];
    const double u_ss =
        BlamingGivenModel(model_where, "steady state of G_1", [&] { return design::SteadyStateOf(g1, y); }).u_ss_v;
    if (std::abs(u_ss) > actuator_spec.u_max_v) {
      throw NumericalError("infeasible QP: setpoint needs a steady-state input beyond the saturation",
                           config.Where("clqr.setpoints_um") + "[" + std::to_string(i) + "]",
                           ErrorValue(y) + " um (u_ss " + ErrorValue(u_ss) + " V, limit " +
                               ErrorValue(actuator_spec.u_max_v) + " V)");
    }
  }
  progress.Update(2);

  // 3. Integral augmentation (8)-(12), III-B recipe, robust placement.
  const sim::StateSpace g3 = design::IntegralAugment(g2);
  const auto recipe_poles =
      BlamingGivenModel(model_where, "III-B pole recipe on G_1", [&] { return design::BrakerPaoPoleRecipe(g1, recipe); });
  const design::PolePlacementResult place =
      BlamingGivenModel(model_where, "III-B placement on (Phi_aug, Gamma_aug) of G_3",
                        [&] { return design::PlacePoles(g3.A, g3.B, design::RecipePoles(recipe_poles)); });
  {
    Json rp = Json::array();
    for (const auto& p : recipe_poles) {
      rp.push_back({{"open_loop", pipeline::ComplexToJson(p.open_loop)},
                    {"closed_loop", pipeline::ComplexToJson(p.closed_loop)}, {"rule", p.rule}});
    }
    results["place"] = {{"k", pipeline::MatrixToJson(place.K)},
                        {"requested_poles", pipeline::ComplexListToJson(place.requested)},
                        {"achieved_poles", pipeline::ComplexListToJson(place.achieved)},
                        {"max_relative_error", place.max_relative_error},
                        {"eigenvector_condition", place.eigenvector_condition},
                        {"gain_norm", place.gain_norm},
                        {"recipe", rp}};
    pipeline::CsvTable pz{{"re", "im", "kind"}, std::vector<std::vector<double>>(3)};  // kind 0 pole G_3, 1 zero G_1, 2 requested
    auto add = [&](const sim::ComplexVector& v, double kind) {
      for (const auto& z : v) pz.columns[0].push_back(z.real()), pz.columns[1].push_back(z.imag()), pz.columns[2].push_back(kind);
    };
    add(sim::Poles(g3), 0);
    add(sim::TransmissionZerosQz(g1), 1);
    add(place.requested, 2);
    out.AddCsv("pole_zero_g3.csv", pz);
    WritePoleZeroKinds(out, "pole_zero_g3", {sim::Poles(g3), sim::TransmissionZerosQz(g1), place.requested});
  }

  // Observer (Sec. III-B) and the estimator check (Sec. III-A).
  const design::ObserverDesign obs = BlamingGivenModel(model_where, "observer: DARE of the dual of G_1",
                                                       [&] { return design::DesignObserver(g1, observer_options); });
  {
    std::mt19937_64 rng(estimator_check.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    VectorXd u(estimator_check.samples);
    for (auto& x : u) x = normal(rng);
    const VectorXd y = sim::Lsim(truth, u).y.col(0);
    const double mismatch = design::EstimatorMismatch(g1, obs.L1, u, y);
    const design::EstimatorCost cost = design::EstimatorMultiplies(n_s, n_d);
    results["observer"] = {{"l1", pipeline::VectorToJson(obs.L1)},
                           {"dare_residual", obs.dare.residual},
                           {"dare_status", design::ToString(obs.dare.status)},
                           {"dare_method", obs.dare.method_used},
                           {"estimator_poles", pipeline::ComplexListToJson(obs.estimator_poles)},
                           {"structured_vs_full_max_rel_diff", mismatch},
                           {"check_samples", estimator_check.samples},
                           {"multiplies_full", cost.full},
                           {"multiplies_structured", cost.structured}};
  }
  progress.Update(3);

  // 4. Linear feedback on the sequence, sim and experiment; the first-step sweep.
  design::TrackingController controller{g1, obs.L1, design::SplitAugmentedGain(place.K)};
  // The slew limit at which the pipeline's own controller (identified model) breaks down at the
  // threshold step on the truth: the value the study sets in [actuator] (reported, not used).
  const double slew_calibrated = plants::CalibrateSlewLimit(truth, controller, actuator_spec.u_max_v,
                                                            calibration.target_threshold_um, clqr_spec.samples_per_setpoint,
                                                            calibration.breakdown_factor);
  const std::vector<double>& setpoints = clqr_spec.setpoints_um;
  const int samples = clqr_spec.samples_per_setpoint;
  std::vector<design::SetpointSegment> linear_segments;
  for (double s : setpoints) linear_segments.push_back(design::StepSegment(controller, s, samples));
  const auto lin_sim = design::SimulateSetpoints(g1, nullptr, controller, linear_segments, tracking_sim);
  const auto lin_exp = design::SimulateSetpoints(truth, actuator.get(), controller, linear_segments, tracking_sim);
  out.AddCsv("step_response_linear.csv", ResponseCsv(lin_sim, lin_exp, setpoints, tracking_sim.band, nullptr));
  std::vector<double> steps;
  for (double a = sweep_spec.step_min_um; a <= sweep_spec.step_max_um + 1e-9; a += sweep_spec.step_inc_um) steps.push_back(a);
  const auto sweep = design::SweepFirstStep(truth, actuator.get(), controller, steps, samples, sweep_spec.breakdown_factor);
  {
    pipeline::CsvTable t{{"step_um", "settling_time_s", "unlimited_settling_time_s", "max_abs_du_v"},
                         std::vector<std::vector<double>>(4)};
    for (size_t i = 0; i < sweep.step.size(); ++i) {
      t.columns[0].push_back(sweep.step[i]);
      t.columns[1].push_back(sweep.settling_time_s[i].value_or(kNan));
      t.columns[2].push_back(sweep.reference_settling_time_s[i].value_or(kNan));
      t.columns[3].push_back(sweep.max_abs_du_v[i]);
    }
    out.AddCsv("slew_sweep.csv", t);
  }
  results["slew_threshold_um"] = OptionalToJson(sweep.threshold);
  progress.Update(4);

  // 5. Inverse LQR (37)-(39) from K_lqr placed on G_1 with the real pole-zero cancellation (Fig. 7).
  const sim::ComplexVector lqr_poles =
      BlamingGivenModel(model_where, "LQR pole recipe on G_1", [&] { return design::LqrRecipePoles(g1, recipe); });
  const design::PolePlacementResult lqr_place =
      BlamingGivenModel(model_where, "placement on (A, B) of G_1", [&] { return design::PlacePoles(g1.A, g1.B, lqr_poles); });
  const design::InverseLqrResult inv = BlamingGivenModel(
      model_where, "inverse LQR of K_lqr on G_1", [&] { return design::InverseLqr(g1.A, g1.B, lqr_place.K, inverse_options); });
  {
    // Fig. 7: poles of G_1 (kind 0), its zeros (1), the requested eig(A - B K_lqr) (2) and the
    // eigenvalues the found (Q, R) place (3).
    pipeline::CsvTable pz{{"re", "im", "kind"}, std::vector<std::vector<double>>(3)};
    auto add = [&](const sim::ComplexVector& v, double kind) {
      for (const auto& z : v) pz.columns[0].push_back(z.real()), pz.columns[1].push_back(z.imag()), pz.columns[2].push_back(kind);
    };
    add(sim::Poles(g1), 0);
    add(sim::TransmissionZerosQz(g1), 1);
    add(inv.requested_poles, 2);
    add(inv.poles, 3);
    out.AddCsv("pole_zero_lqr.csv", pz);
    WritePoleZeroKinds(out, "pole_zero_lqr", {sim::Poles(g1), sim::TransmissionZerosQz(g1), inv.requested_poles, inv.poles});
  }
  {
    auto path = [](const design::InverseLqrPath& p) {
      return Json{{"ran", p.ran}, {"k_residual_rel", p.k_residual_rel}, {"riccati_residual", p.riccati_residual},
                  {"solver_return_code", p.solver_return_code}, {"solver_status", p.solver_status},
                  {"iterations", p.iterations}, {"poles", pipeline::ComplexListToJson(p.poles)}};
    };
    results["inverse_lqr"] = {{"status", design::ToString(inv.status)},
                              {"reachable", inv.status == design::InverseLqrStatus::kReachable},
                              {"message", inv.message},
                              {"best_path", inv.best_path},
                              {"q", pipeline::MatrixToJson(inv.Q)},
                              {"r", inv.R(0, 0)},
                              {"k_residual_rel", inv.k_residual_rel},
                              {"k_lqr", pipeline::MatrixToJson(lqr_place.K)},
                              {"k_closest", pipeline::MatrixToJson(inv.K)},
                              {"requested_poles", pipeline::ComplexListToJson(inv.requested_poles)},
                              {"achieved_poles", pipeline::ComplexListToJson(inv.poles)},
                              {"lmi39_certified", inv.lmi39_certified},
                              {"ipopt", path(inv.ipopt)},
                              {"nlopt", path(inv.nlopt)}};
  }
  progress.Update(5);

  // 6. Constrained LQR per move and trajectory tracking (34)-(35), switching after N.
  design::ClqrOptions clqr_options;
  clqr_options.horizon = clqr_spec.horizon;
  clqr_options.u_max_v = actuator_spec.u_max_v;
  clqr_options.slew_max_v_per_sample = actuator_spec.slew_max_v_per_sample;
  clqr_options.formulation = clqr_spec.formulation;
  clqr_options.slew_from_previous_input = clqr_spec.slew_from_previous_input;
  clqr_options.Validate();
  std::vector<design::SetpointSegment> clqr_segments;
  VectorXd y_star(static_cast<Eigen::Index>(setpoints.size()) * samples);
  Json moves = Json::array();
  VectorXd x0 = VectorXd::Zero(n_s);
  double u_before = 0.0, from = 0.0;
  for (size_t i = 0; i < setpoints.size(); ++i) {
    design::ClqrProblem pb{g1.A, g1.B, g1.C, inv.Q, inv.R, MatrixXd(), x0, setpoints[i]};
    pb.u_prev_v = u_before;  // u(-1) of the k = 0 slew (clqr.slew_from_previous_input)
    const design::ClqrSolution sol = design::SolveClqr(pb, clqr_options);
    if (sol.status == design::ClqrStatus::kInfeasibleSetpoint) {
      throw NumericalError("infeasible QP: " + sol.message, config.Where("clqr.setpoints_um"),
                           ErrorValue(setpoints[i]) + " um (u_ss " + ErrorValue(sol.u_ss) + " V, limit " +
                               ErrorValue(actuator_spec.u_max_v) + " V)");
    }
    if (!sol.Ok()) {
      throw NumericalError("constrained LQR failed (" + std::string(design::ToString(sol.status)) + ": " + sol.message + ")",
                           config.Where("clqr.setpoints_um"),
                           sol.formulation + " solver code " + std::to_string(sol.solver_return_code));
    }
    const design::SetpointTrajectory traj = design::BuildSetpointTrajectory(g1, sol, x0, u_before, controller.gain.K);
    clqr_segments.push_back(design::TrajectorySegment(traj, samples));
    for (int k = 0; k < samples; ++k) y_star(static_cast<Eigen::Index>(i) * samples + k) = k < traj.Y.size() ? traj.Y(k) : traj.y_ss;
    double max_du = 0.0;
    for (Eigen::Index k = 0; k < sol.u.size(); ++k) max_du = std::max(max_du, std::abs(sol.u(k) - (k ? sol.u(k - 1) : u_before)));
    moves.push_back({{"from_um", from}, {"to_um", setpoints[i]}, {"iterations", sol.iterations},
                     {"solve_time_ms", sol.solve_time_ms}, {"kkt_residual", sol.kkt_residual},
                     {"max_abs_u_v", sol.u.cwiseAbs().maxCoeff()}, {"max_abs_du_v", max_du},
                     {"first_step_v", std::abs(sol.u(0) - u_before)},
                     {"status", design::ToString(sol.status)}, {"solver_return_code", sol.solver_return_code},
                     {"u_ss_v", sol.u_ss}, {"cost", sol.cost}, {"complementarity", sol.complementarity},
                     {"max_box_violation_v", sol.max_box_violation}, {"max_slew_violation_v", sol.max_slew_violation},
                     {"dynamics_residual", sol.dynamics_residual}, {"num_box_active", sol.num_box_active},
                     {"num_slew_active", sol.num_slew_active}, {"multipliers_polished", sol.multipliers_polished}});
    if (clqr_spec.cross_check) {
      design::ClqrOptions other = clqr_options;
      other.formulation = clqr_spec.formulation == design::ClqrFormulation::kRiccati ? design::ClqrFormulation::kSparse
                                                                                     : design::ClqrFormulation::kRiccati;
      const design::ClqrSolution alt = design::SolveClqr(pb, other);
      moves.back()["cross_check"] = {
          {"formulation", std::string(NameOf(other.formulation))}, {"status", design::ToString(alt.status)},
          {"iterations", alt.iterations}, {"solve_time_ms", alt.solve_time_ms},
          {"kkt_residual", alt.kkt_residual}, {"multipliers_polished", alt.multipliers_polished},
          {"max_abs_u_diff_v", alt.u_bar.size() == sol.u_bar.size() ? (alt.u_bar - sol.u_bar).lpNorm<Eigen::Infinity>() : kNan},
          {"cost_rel_diff", std::abs(alt.cost - sol.cost) / std::max(1.0, std::abs(sol.cost))}};
    }
    x0 = sol.x_ss;
    u_before = sol.u_ss;
    from = setpoints[i];
  }
  results["clqr"] = {{"horizon", clqr_spec.horizon}, {"formulation", std::string(NameOf(clqr_spec.formulation))}, {"moves", moves}};
  const auto clqr_sim = design::SimulateSetpoints(g1, nullptr, controller, clqr_segments, tracking_sim);
  const auto clqr_exp = design::SimulateSetpoints(truth, actuator.get(), controller, clqr_segments, tracking_sim);
  out.AddCsv("step_response_clqr.csv", ResponseCsv(clqr_sim, clqr_exp, setpoints, tracking_sim.band, &y_star));
  progress.Update(6);

  // 7. Table I mirror and the surrogate's target-versus-achieved table, each row with its kind
  // (value_kind.h): fitted where the run's calibration or an offline scan ([fitted_offline]) tuned
  // a parameter to it, else derived from the fitted surrogate (a held-out prediction).
  auto offline_fitted = [&](const std::string& label) {
    return std::find(offline_fit.rows.begin(), offline_fit.rows.end(), label) != offline_fit.rows.end();
  };
  const Json& paper_table1 = config.Resolved().value("paper", Json::object()).value("table1", Json::object());
  Json table = Json::array();
  const std::pair<const char*, const design::ClosedLoopRun*> runs[] = {
      {"linear", &lin_sim}, {"linear", &lin_exp}, {"clqr", &clqr_sim}, {"clqr", &clqr_exp}};
  for (int r = 0; r < 4; ++r) {
    for (size_t j = 0; j < setpoints.size(); ++j) {
      const char* mode = r % 2 == 0 ? "sim" : "experiment";
      Json row = {{"label", SettlingLabel(runs[r].first, mode, j + 1)},
                  {"controller", runs[r].first}, {"move", static_cast<int>(j) + 1}, {"mode", mode}};
      row.update(RunToJson(*runs[r].second, j));
      row["violates_limits"] = runs[r].second->max_abs_u_v[j] > actuator_spec.u_max_v ||
                               runs[r].second->max_abs_du_v[j] > actuator_spec.slew_max_v_per_sample;
      const std::string& label = row["label"].get_ref<const std::string&>();
      if (r == 0 && j == 0 && calibration.enabled) {
        pipeline::SetKind(row, pipeline::ValueKind::kFitted, "surrogate.calibration.target_settling_s");
      } else if (offline_fitted(label)) {
        pipeline::SetKind(row, pipeline::ValueKind::kFitted, offline_fit.parameter);
      } else {
        pipeline::SetKind(row, pipeline::ValueKind::kDerived);
      }
      table.push_back(row);
    }
  }
  results["settling"] = {{"band", tracking_sim.band}, {"samples_per_setpoint", samples}, {"table", table}};

  Json rows = Json::array(), targets = Json::object();
  // fitted_key: the config key the value was tuned to ("" = not fitted: derived).
  auto add_row = [&](const std::string& fact, const std::string& source, double target, double achieved,
                     const std::string& unit, const std::string& fitted_key) {
    const std::string id = "fact_" + std::to_string(rows.size() + 1);
    targets[id] = target;
    Json row = {{"id", id}, {"fact", fact}, {"source", source}, {"target", target},
                {"achieved", std::isnan(achieved) ? Json(nullptr) : Json(achieved)}, {"unit", unit},
                {"calibrated", !fitted_key.empty()}};
    rows.push_back(fitted_key.empty() ? pipeline::SetKind(row, pipeline::ValueKind::kDerived)
                                      : pipeline::SetKind(row, pipeline::ValueKind::kFitted, fitted_key));
  };
  for (const auto& r : cal.rows) {
    add_row(r.fact, r.source, r.target, r.achieved, r.unit,
            r.calibrated && calibration.enabled ? "surrogate.calibration." + r.target_field : "");
  }
  add_row("first-step size beyond which linear feedback breaks down (sweep, experiment)", "Fig. 5, Sec. III-C",
          calibration.target_threshold_um, sweep.threshold.value_or(kNan), "um",
          "surrogate.calibration.target_threshold_um");
  auto settle = [&](const design::ClosedLoopRun& run, size_t j) {
    return j < run.settling_time_s.size() ? run.settling_time_s[j].value_or(kNan) : kNan;
  };
  add_row(fmt::format("linear feedback 0 -> y_ref^1 settles within {} samples, experiment (slew limit)", samples),
          "Fig. 5", 1.0, std::isnan(settle(lin_exp, 0)) ? 0.0 : 1.0, "bool", "");
  if (setpoints.size() >= 2) {
    add_row("linear feedback y_ref^1 -> y_ref^2 breaks down, experiment (settling / sim settling >= breakdown factor)",
            "Fig. 5", sweep_spec.breakdown_factor,
            std::isnan(settle(lin_exp, 1)) ? kNan : settle(lin_exp, 1) / settle(lin_sim, 1), "", "");
  }
  // The targets of the constrained-LQR rows are Table I's, from [paper.table1] of the study.
  for (size_t j = 0; j < std::min<size_t>(2, setpoints.size()); ++j) {
    const std::string label = "clqr_sim_" + std::to_string(j + 1);
    const Json& paper_value = paper_table1.contains(label) ? paper_table1[label] : Json();
    add_row("constrained LQR move " + std::to_string(j + 1) + " settling (1 %), simulation", "Table I",
            paper_value.is_number() ? paper_value.get<double>() : kNan, settle(clqr_sim, j), "s",
            offline_fitted(label) ? offline_fit.parameter : "");
  }
  // The slew limit is written by hand into [actuator] (so that --set can change it): checked here
  // against what this run's calibration returns, so a stale value shows in the report.
  {
    Json check = {{"parameter", "actuator.slew_max_v_per_sample"},
                  {"written", actuator_spec.slew_max_v_per_sample},
                  {"calibrated", slew_calibrated},
                  {"rel_diff", std::abs(actuator_spec.slew_max_v_per_sample - slew_calibrated) /
                                   std::max(std::abs(slew_calibrated), std::numeric_limits<double>::min())}};
    results["written_parameters"] = Json::array({pipeline::SetKind(check, pipeline::ValueKind::kCheck)});
  }
  results["surrogate"] = {{"params", FieldsToJson(cal.params)},
                          {"calibration", {{"nlopt_status", cal.nlopt_status}, {"nlopt_code", cal.nlopt_code},
                                           {"evaluations", cal.evaluations}, {"objective", cal.objective},
                                           {"free", calibration.free}, {"free_values", cal.free_values},
                                           {"slew_max_v_per_sample_on_truth_design", cal.slew_max_v_per_sample},
                                           {"slew_max_v_per_sample", slew_calibrated},
                                           {"slew_max_v_per_sample_used", actuator_spec.slew_max_v_per_sample}}},
                          {"hinf_loop", {{"max_abs_pole", cal.hinf.max_abs_pole}, {"stable", cal.hinf.max_abs_pole < 1.0},
                                         {"rise_time_s", OptionalToJson(cal.hinf.rise_time_s)},
                                         {"overshoot_pct", cal.hinf.overshoot_pct}}},
                          {"table", rows},
                          {"targets", targets}};
  out.Commit(results);
  progress.Update(7);
  progress.Finish();
}

}  // namespace spm::lqr_stage
