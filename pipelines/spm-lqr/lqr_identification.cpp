// Identification section of spm-lqr (lqr_sections.h).
#include <cmath>

#include "lqr_json.h"
#include "lqr_sections.h"
#include "spm/pipeline/model_file.h"
#include "spm/ident/frf_estimate.h"
#include "spm/ident/identify.h"
#include "spm/ident/swept_sine_experiment.h"
#include "spm/ident/validate.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/frequency_response.h"

namespace spm::lqr_stage {

namespace {
constexpr int kBodePoints = 400;  ///< log-spaced points of the model-versus-truth comparison
}  // namespace

ident::FrfEstimate ExperimentOnTruth(const sim::StateSpace& truth, const IdentSpec& spec) {
  Require(spec.freq_max_hz < 0.5 / truth.ts_s, "IdentSpec::freq_max_hz", spec.freq_max_hz, "freq_max_hz < Nyquist");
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
  const ident::ExcitationGrid grid{spec.freq_min_hz, spec.freq_max_hz, spec.points, /*even_grid=*/false};
  return ident::SweptSineExperiment(truth, grid, sine, est);
}

Identified IdentifyOnTruth(const sim::StateSpace& truth, const IdentSpec& spec) {
  const double ts = truth.ts_s;
  const ident::FrfEstimate estimate = ExperimentOnTruth(truth, spec);
  ident::IdentificationOptions steps;
  steps.delay.mode = ident::DelayMode::kKnown;
  steps.delay.delay_samples = truth.input_delay_samples;
  steps.era.order = spec.order;
  steps.era.hankel_rows = spec.hankel_size;
  steps.era.hankel_cols = spec.hankel_size;
  steps.refine = spec.refine;  // with the library's RefineOptions
  const ident::IdentificationResult r = ident::IdentifyModel(estimate.frf, ts, steps, estimate.rel_std);
  Identified id;
  id.frf = estimate.frf;
  id.era_order = r.era.order;
  id.g1 = r.g1;
  if (r.refined) id.refine_status = r.refined->solver.native_name;
  id.g1.D.setZero();  // G_1 = {A, B, C, 0} (eq. (21))
  id.g1.input_delay_samples = r.delay.delay_samples;
  id.g2 = sim::AppendDelayStates(id.g1);
  return id;
}

Identified FromGivenModel(const GivenG1& given, const std::optional<ident::FrfData>& frf) {
  Identified id;
  if (frf) id.frf = *frf;
  id.g1 = given.g1;
  id.g2 = sim::AppendDelayStates(given.g1);
  id.conversion = given.conversion;
  return id;
}

void WriteIdentification(const Identified& id, const sim::StateSpace& truth, const LqrConfig& c,
                         const pipeline::Config& config, const std::string& model_where, Json& results,
                         pipeline::OutputDir& out) {
  const bool given = !model_where.empty();
  const sim::StateSpace& g1 = id.g1;
  results["model_g1"] = pipeline::ModelToJson(g1);
  results["model_g2"] = pipeline::ModelToJson(id.g2);
  results["ident"] = {{"source", given ? "model_file" : "identified"},
                      {"era_order", given ? Json(nullptr) : Json(id.era_order)},
                      {"delay_samples", g1.input_delay_samples}, {"refine_status", id.refine_status},
                      {"poles_g1", pipeline::ComplexListToJson(sim::Poles(g1))},
                      {"zeros_g1", pipeline::ComplexListToJson(sim::TransmissionZerosQz(g1))},
                      {"poles_truth", pipeline::ComplexListToJson(sim::Poles(truth))}};
  const Eigen::VectorXd f = sim::LogSpace(c.ident.freq_min_hz, c.ident.freq_max_hz, kBodePoints);
  const ident::ModelFrfComparison cmp = ident::CompareModelFrf(id.g2, sim::AppendDelayStates(truth), f, c.frf_error);
  auto db = [](const Eigen::VectorXcd& g) {
    std::vector<double> v;
    for (const auto& x : g) v.push_back(20 * std::log10(std::abs(x)));
    return v;
  };
  out.AddCsv("bode_ident_vs_truth.csv", NamedCsv({{"freq_hz", ToColumn(f)},
                                                  {"truth_mag_db", db(cmp.reference)},
                                                  {"ident_mag_db", db(cmp.model)},
                                                  {"truth_phase_deg", ToColumn(sim::UnwrappedPhaseDeg(cmp.reference))},
                                                  {"ident_phase_deg", ToColumn(sim::UnwrappedPhaseDeg(cmp.model))}}));
  results["ident"]["max_rel_frf_error"] = cmp.max_rel_error;
  results["ident"]["frf_error_band_hz"] = {c.frf_error.min_freq_hz, c.frf_error.max_freq_hz};
  if (given) {
    results["ident"]["model_file"] = config.ResolvePath(c.ident.given.model_file).string();
    results["ident"]["model_key"] = c.ident.given.model_key;
    results["ident"]["conversion"] = pipeline::ConversionToJson(id.conversion, "surrogate.sample_time_s");
  } else {  // the measured FRF of the experiment (none for a given model)
    out.AddCsv("frf_measured.csv", NamedCsv({{"freq_hz", ToColumn(id.frf.freq_hz)},
                                             {"mag_db", db(id.frf.response)},
                                             {"phase_deg", ToColumn(sim::UnwrappedPhaseDeg(id.frf.response))}}));
  }
}

}  // namespace spm::lqr_stage
