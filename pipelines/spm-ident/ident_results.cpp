#include "ident_results.h"

#include <cmath>
#include <numbers>

#include "spm/sim/enum_names.h"
#include "spm/sim/frequency_response.h"

namespace spm::ident_stage {

namespace {

pipeline::Json FitJson(const ident::FitFigures& f, const FitSpec& spec) {
  return pipeline::Json{{"rms_mag_err_db", f.rms_mag_error_db},
                        {"max_mag_err_db", f.max_mag_error_db},
                        {"max_mag_err_freq_hz", f.max_mag_error_freq_hz},
                        {"rms_rel_err", f.rms_rel_error},
                        {"rms_phase_err_deg", f.rms_phase_error_deg},
                        {"points", f.points},
                        {"band_hz", {spec.band_hz[0], spec.band_hz[1]}}};
}

pipeline::Json ModesJson(const std::vector<ident::ModeRow>& modes) {
  pipeline::Json out = pipeline::Json::array();
  for (const auto& m : modes) {
    out.push_back({{"freq_hz", m.freq_hz}, {"damping", m.damping},
                   {"residue_magnitude", m.residue_magnitude}, {"pair", m.is_pair},
                   {"pole_z", pipeline::ComplexToJson(m.pole_z)}, {"unstable", m.unstable}});
  }
  return out;
}

const char* StatusName(ident::RefineStatus s) {
  switch (s) {
    case ident::RefineStatus::kConverged: return "converged";
    case ident::RefineStatus::kMaxEvaluations: return "max_evaluations";
    case ident::RefineStatus::kFailed: return "failed";
  }
  return "unknown";
}

}  // namespace

void WriteIdentResults(const IdentOutcome& o, pipeline::Json& results, pipeline::OutputDir& out) {
  using pipeline::Json;
  Json ident = Json::object();
  ident["hankel_singular_values"] = pipeline::VectorToJson(o.era.hankel_singular_values);
  ident["hankel_svd"] = {{"method", std::string(NameOf(o.era.svd.method))},
                         {"computed", static_cast<int>(o.era.hankel_singular_values.size())},
                         {"lanczos_steps", o.era.svd.lanczos_steps},
                         {"max_residual_rel", o.era.svd.max_residual_rel},
                         {"note", o.era.svd.note}};
  ident["order"] = o.g1.NumStates();
  ident["era_order"] = o.era.order;
  ident["order_reason"] = o.era.order_reason;
  ident["numerical_rank"] = o.era.numerical_rank;
  ident["delay_samples"] = o.delay.delay_samples;
  ident["delay_estimated"] = o.delay.estimated;
  if (o.delay.estimated) ident["delay_phase_slope_samples"] = o.delay.fit.slope_samples;
  ident["data_points"] = static_cast<int>(o.data.freq_hz.size());
  ident["data_source"] = o.data.source;
  results["ident"] = ident;
  // G_1 carries its input delay n_d (the model a design stage reads, conventions: G = G_1 z^-n_d);
  // G_2 holds the same delay as states.
  sim::StateSpace g1 = o.g1;
  g1.input_delay_samples = o.delay.delay_samples;
  results["model_g1"] = pipeline::ModelToJson(g1);
  results["model_g2"] = pipeline::ModelToJson(o.g2);
  results["fit"] = FitJson(o.report.fit, o.fit);
  results["fit_era"] = FitJson(o.report_era.fit, o.fit);
  // The two side by side as rows of one object (the report's fit table).
  results["fit_table"] = {{"refined", results["fit"]}, {"era_only", results["fit_era"]}};
  results["modes"] = ModesJson(o.report.modes);
  results["modes_era"] = ModesJson(o.report_era.modes);
  Json zeros = Json::array();
  for (const auto& z : o.report.zeros) zeros.push_back(pipeline::ComplexToJson(z.zero_z));
  results["zeros"] = zeros;
  results["flags"] = {{"unstable", o.report.unstable}, {"non_minimum_phase", o.report.non_minimum_phase},
                      {"spectral_radius", o.report.spectral_radius}};
  if (o.refined) {
    const auto& r = *o.refined;
    results["refine"] = {{"status", StatusName(r.status)}, {"optimizer_code", r.solver.native_code},
                         {"optimizer_message", r.solver.native_name}, {"iterations", r.solver.iterations},
                         {"evaluations", r.evaluations}, {"initial_cost", r.initial_cost},
                         {"final_cost", r.final_cost}, {"points", r.points},
                         {"start_reduction", r.start_reduction}, {"weighting", r.weighting_used},
                         {"solver", pipeline::SolverReportToJson(r.solver)}};
  }
  if (o.truth) {
    sim::StateSpace truth_g1 = *o.truth;
    truth_g1.input_delay_samples = 0;
    results["truth_modes"] = ModesJson(ident::ModalTable(truth_g1));
  }

  // Bode overlay: data, ERA-only and written model at the measured frequencies (delay included).
  const Eigen::VectorXd omega = 2.0 * std::numbers::pi * o.data.freq_hz;
  const Eigen::VectorXcd g_model = sim::FrequencyResponseSiso(o.g2, omega);
  const Eigen::VectorXcd g_era = sim::FrequencyResponseSiso(o.era.g2, omega);
  const Eigen::VectorXd ph_data = sim::UnwrappedPhaseDeg(o.data.response);
  const Eigen::VectorXd ph_model = sim::UnwrappedPhaseDeg(g_model);
  const Eigen::VectorXd ph_era = sim::UnwrappedPhaseDeg(g_era);
  pipeline::CsvTable bode{{"freq_hz", "data_mag_db", "data_phase_deg", "era_mag_db", "era_phase_deg",
                           "model_mag_db", "model_phase_deg", "coherence"},
                          std::vector<std::vector<double>>(8)};
  auto db = [](std::complex<double> g) { return 20.0 * std::log10(std::abs(g)); };
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    bode.columns[0].push_back(o.data.freq_hz(i));
    bode.columns[1].push_back(db(o.data.response(i)));
    bode.columns[2].push_back(ph_data(i));
    bode.columns[3].push_back(db(g_era(i)));
    bode.columns[4].push_back(ph_era(i));
    bode.columns[5].push_back(db(g_model(i)));
    bode.columns[6].push_back(ph_model(i));
    bode.columns[7].push_back(o.data.coherence.size() ? o.data.coherence(i) : std::nan(""));
  }
  out.AddCsv("bode_overlay.csv", bode);
  pipeline::CsvTable hsv{{"index", "hankel_singular_value"}, {{}, {}}};
  for (Eigen::Index i = 0; i < o.era.hankel_singular_values.size(); ++i) {
    hsv.columns[0].push_back(static_cast<double>(i + 1));
    hsv.columns[1].push_back(o.era.hankel_singular_values(i));
  }
  out.AddCsv("hankel_singular_values.csv", hsv);
}

}  // namespace spm::ident_stage
