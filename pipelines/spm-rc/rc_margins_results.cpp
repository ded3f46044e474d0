// spm-rc "margins": gain, phase and delay margins and the peak of |S| of the PID and PID + RC open
// loops, on the design model and (plant.frf_file) on the measured FRF points. The numbers are
// libsim's (loop_margins.h); this file lays them out.
#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "rc_results.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/ident/frf_csv.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/loop_margins.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

/// The measured FRF points below Nyquist (f > 0), read with libident's CSV reader.
ident::FrfData MeasuredPoints(const StageInputs& in) {
  const std::string path = in.config.ResolvePath(in.given.frf_file).string();
  ident::FrfData d;
  try {
    d = ident::ReadFrfCsv(path, in.given.frf);
  } catch (const InputError& e) {
    throw e.WithWhere(in.config.Where("plant.frf_file") + " (" + e.Where() + ")");
  }
  const double nyquist_hz = 0.5 / in.plant.sample_time_s;
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < d.freq_hz.size(); ++i) {
    if (d.freq_hz(i) > 0.0 && d.freq_hz(i) <= nyquist_hz) keep.push_back(i);
  }
  Require(keep.size() >= 2, in.config.Where("plant.frf_file"), keep.size(),
          fmt::format("at least 2 FRF points in (0, {} Hz] (the Nyquist of plant.sample_time_s)", nyquist_hz));
  ident::FrfData out;
  out.freq_hz.resize(static_cast<Eigen::Index>(keep.size()));
  out.response.resize(out.freq_hz.size());
  for (size_t k = 0; k < keep.size(); ++k) {
    out.freq_hz(static_cast<Eigen::Index>(k)) = d.freq_hz(keep[k]);
    out.response(static_cast<Eigen::Index>(k)) = static_cast<double>(in.given.output_sign) * d.response(keep[k]);
  }
  return out;
}

/// One loop's margins: L = controller G_p on the model grid, and controller x measured points.
Json LoopMarginsRow(const StageInputs& in, const RcModels& m, const std::string& name,
                    const sim::StateSpace& controller, const Eigen::VectorXd& grid_hz,
                    const ident::FrfData* measured) {
  const double limit_db = in.margins.peak_sensitivity_limit_db;
  const sim::LoopMargins on_model = sim::LoopMarginsOfModel(sim::Series(controller, m.gp), grid_hz);
  Json row = Json::object();
  row["loop"] = name;
  row["model"] = LoopMarginsJson(on_model, limit_db);
  if (!measured) return pipeline::SetKind(row, pipeline::ValueKind::kDerived);
  const Eigen::VectorXcd c = sim::FrequencyResponseSiso(controller, 2.0 * std::numbers::pi * measured->freq_hz);
  const Eigen::VectorXcd l = measured->response.cwiseProduct(c);
  const sim::LoopMargins on_points = sim::LoopMarginsFromPoints(measured->freq_hz, l);
  row["measured"] = LoopMarginsJson(on_points, limit_db);
  // Stable on the model (Assumption 2 holds for the PID loop; the RC loop by its margins) but
  // the margins on the measurement say otherwise.
  row["measured_disagrees"] = !sim::MarginsViolated(on_model, limit_db) && sim::MarginsViolated(on_points, limit_db);
  return pipeline::SetKind(row, pipeline::ValueKind::kDerived);
}

}  // namespace

namespace {
Json Optional(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }
}  // namespace

Json LoopMarginsJson(const sim::LoopMargins& m, double peak_limit_db) {
  Json j = Json::object();
  j["gain_margin_db"] = Optional(m.gain_margin_db);
  j["phase_crossover_hz"] = Optional(m.phase_crossover_hz);
  j["phase_margin_deg"] = Optional(m.phase_margin_deg);
  j["gain_crossover_hz"] = Optional(m.gain_crossover_hz);
  j["delay_margin_s"] = Optional(m.delay_margin_s);
  j["peak_sensitivity_db"] = m.peak_sensitivity_db;
  j["peak_sensitivity_hz"] = m.peak_sensitivity_hz;
  j["gain_crossovers"] = m.gain_crossovers;
  j["phase_crossovers"] = m.phase_crossovers;
  j["violated"] = sim::MarginsViolated(m, peak_limit_db);
  return j;
}

Eigen::VectorXd MarginGridHz(const StageInputs& in) {
  const double nyquist_hz = 0.5 / in.plant.sample_time_s;
  Require(in.margins.min_hz < nyquist_hz, in.config.Where("margins.min_hz"), in.margins.min_hz,
          fmt::format("min_hz below the Nyquist {} Hz", nyquist_hz));
  return sim::LogSpace(in.margins.min_hz, nyquist_hz, in.margins.grid_points);
}

Json MarginsResults(const StageInputs& in, const RcModels& m, int n_analysis) {
  const double nyquist_hz = 0.5 / in.plant.sample_time_s;
  const Eigen::VectorXd grid_hz = MarginGridHz(in);
  std::optional<ident::FrfData> measured;
  if (!in.given.frf_file.empty()) measured = MeasuredPoints(in);
  const ident::FrfData* points = measured ? &*measured : nullptr;
  Json rows = Json::array();
  rows.push_back(LoopMarginsRow(in, m, "pid", design::PidToStateSpace(in.pid), grid_hz, points));
  rows.push_back(LoopMarginsRow(in, m, "pid_rc", design::RcControllerStateSpace(in.pid, in.rc, n_analysis), grid_hz,
                                points));
  Json j = Json::object();
  j["grid"] = fmt::format("{} log-spaced points {} Hz .. {} Hz (Nyquist); crossings refined on the model",
                          in.margins.grid_points, in.margins.min_hz, nyquist_hz);
  j["samples_per_period"] = n_analysis;
  j["peak_sensitivity_limit_db"] = in.margins.peak_sensitivity_limit_db;
  j["measured_file"] = measured ? Json(in.given.frf_file) : Json(nullptr);
  j["measured_points"] = measured ? static_cast<long>(measured->freq_hz.size()) : 0L;
  j["table"] = rows;
  return j;
}

}  // namespace spm::rc_stage
