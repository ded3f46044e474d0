#include "spm/pipeline/loop_margins_json.h"

#include <fmt/format.h>

#include <numbers>
#include <vector>

#include "spm/pipeline/value_kind.h"
#include "spm/sim/frequency_response.h"

namespace spm::pipeline {

namespace {
Json Optional(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }
}  // namespace

MeasuredFrfPoints PointsBelowNyquist(const Eigen::VectorXd& freq_hz, const Eigen::VectorXcd& response,
                                     double sample_time_s, const std::string& where) {
  const double nyquist_hz = 0.5 / sample_time_s;
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < freq_hz.size(); ++i) {
    if (freq_hz(i) > 0.0 && freq_hz(i) <= nyquist_hz) keep.push_back(i);
  }
  Require(keep.size() >= 2, where, keep.size(), fmt::format("at least 2 FRF points in (0, {:g} Hz] (Nyquist)", nyquist_hz));
  MeasuredFrfPoints out;
  out.freq_hz.resize(static_cast<Eigen::Index>(keep.size()));
  out.response.resize(out.freq_hz.size());
  for (size_t k = 0; k < keep.size(); ++k) {
    out.freq_hz(static_cast<Eigen::Index>(k)) = freq_hz(keep[k]);
    out.response(static_cast<Eigen::Index>(k)) = response(keep[k]);
  }
  return out;
}

Eigen::VectorXd LoopMarginsGrid(const LoopMarginsOptions& options, double sample_time_s, const std::string& where) {
  const double nyquist_hz = 0.5 / sample_time_s;
  Require(options.min_hz < nyquist_hz, where, options.min_hz, fmt::format("min_hz below the Nyquist {:g} Hz", nyquist_hz));
  return sim::LogSpace(options.min_hz, nyquist_hz, options.grid_points);
}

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
  j["excluded_points"] = m.excluded_points;
  j["violated"] = sim::MarginsViolated(m, peak_limit_db);
  return j;
}

namespace {

// One row from the margins on the model, the model loop's response and the controller's
// response (times the measured points).
Json MarginsRow(const std::string& name, const sim::LoopMargins& on_model, const sim::LoopResponse& model_loop,
                const sim::LoopResponse& controller, const MeasuredFrfPoints* measured, double peak_limit_db) {
  Json row = Json::object();
  row["loop"] = name;
  row["model"] = LoopMarginsJson(on_model, peak_limit_db);
  if (!measured) return SetKind(row, ValueKind::kDerived);
  const Eigen::VectorXcd l_points = measured->response.cwiseProduct(controller(measured->freq_hz));
  const sim::LoopMargins on_points = sim::LoopMarginsFromPoints(measured->freq_hz, l_points);
  row["measured"] = LoopMarginsJson(on_points, peak_limit_db);
  // Turns of 1 + L about the origin over the measured band, on the model and on the points.
  const double model_turns = sim::WindingAboutMinusOne(model_loop(measured->freq_hz));
  const double measured_turns = sim::WindingAboutMinusOne(l_points);
  row["model_winding_turns"] = model_turns;
  row["measured_winding_turns"] = measured_turns;
  // The measurement (the truth the model approximates) contradicts the model: the margins are
  // fine on the model and not on the points, or the points go around -1 a different number of
  // times (Nyquist: a different number of unstable closed-loop poles).
  row["measured_disagrees"] =
      (!sim::MarginsViolated(on_model, peak_limit_db) && sim::MarginsViolated(on_points, peak_limit_db)) ||
      std::abs(model_turns - measured_turns) > 0.5;
  return SetKind(row, ValueKind::kDerived);
}

// f (Hz) -> the response of sys at 2 pi f.
sim::LoopResponse ResponseOf(const sim::StateSpace& sys) {
  return [&sys](const Eigen::VectorXd& f_hz) { return sim::FrequencyResponseSiso(sys, 2.0 * std::numbers::pi * f_hz); };
}

}  // namespace

Json LoopMarginsRow(const std::string& name, const sim::StateSpace& controller, const sim::StateSpace& plant,
                    const Eigen::VectorXd& grid_hz, const MeasuredFrfPoints* measured, double peak_limit_db) {
  sim::Validate(controller, "LoopMarginsRow(controller)");
  return LoopMarginsRow(name, ResponseOf(controller), plant, grid_hz, measured, peak_limit_db);
}

Json LoopMarginsRow(const std::string& name, const sim::LoopResponse& controller, const sim::StateSpace& plant,
                    const Eigen::VectorXd& grid_hz, const MeasuredFrfPoints* measured, double peak_limit_db) {
  const sim::LoopResponse plant_response = ResponseOf(plant);  // FrequencyResponseSiso checks the plant
  const sim::LoopResponse model_loop = [&](const Eigen::VectorXd& f_hz) -> Eigen::VectorXcd {
    return plant_response(f_hz).cwiseProduct(controller(f_hz));
  };
  const sim::LoopMargins on_model = sim::LoopMarginsOfResponse(model_loop, grid_hz);
  return MarginsRow(name, on_model, model_loop, controller, measured, peak_limit_db);
}

}  // namespace spm::pipeline
