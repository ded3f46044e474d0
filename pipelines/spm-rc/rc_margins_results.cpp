// spm-rc "margins": gain, phase and delay margins and the peak of |S| of the PID and PID + RC open
// loops, on the design model and (plant.frf_file) on the measured FRF points, laid out by
// pipeline::LoopMarginsRow (the same rows as spm-lqr's margins).
#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "rc_results.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/ident/frf_csv.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/pipeline/value_kind.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/loop_margins.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

/// The measured FRF points below Nyquist (f > 0), read with libident's CSV reader, times
/// plant.output_sign.
pipeline::MeasuredFrfPoints MeasuredPoints(const StageInputs& in) {
  const std::string path = in.config.ResolvePath(in.given.frf_file).string();
  ident::FrfData d;
  try {
    d = ident::ReadFrfCsv(path, in.given.frf);
  } catch (const InputError& e) {
    throw e.WithWhere(in.config.Where("plant.frf_file") + " (" + e.Where() + ")");
  }
  return pipeline::PointsBelowNyquist(d.freq_hz, static_cast<double>(in.given.output_sign) * d.response,
                                      in.plant.sample_time_s, in.config.Where("plant.frf_file"));
}

}  // namespace

Eigen::VectorXd MarginGridHz(const StageInputs& in) {
  return pipeline::LoopMarginsGrid(in.margins, in.plant.sample_time_s, in.config.Where("margins.min_hz"));
}

Json MarginsResults(const StageInputs& in, const RcModels& m, int n_analysis) {
  const double nyquist_hz = 0.5 / in.plant.sample_time_s;
  const Eigen::VectorXd grid_hz = MarginGridHz(in);
  std::optional<pipeline::MeasuredFrfPoints> measured;
  if (!in.given.frf_file.empty()) measured = MeasuredPoints(in);
  const pipeline::MeasuredFrfPoints* points = measured ? &*measured : nullptr;
  const double limit_db = in.margins.peak_sensitivity_limit_db;
  Json rows = Json::array();
  rows.push_back(pipeline::LoopMarginsRow("pid", design::PidToStateSpace(in.pid), m.gp, grid_hz, points, limit_db));
  // PID + RC by its closed-form response (design::RcControllerResponse): its realization has
  // N - m1 + 3 states (403 at N = 400), whose resolvents on the grid cost ~10 s (issue 17).
  const sim::LoopResponse pid_rc = [&](const Eigen::VectorXd& f_hz) {
    return design::RcControllerResponse(in.pid, in.rc, n_analysis, 2.0 * std::numbers::pi * f_hz);
  };
  rows.push_back(pipeline::LoopMarginsRow("pid_rc", pid_rc, m.gp, grid_hz, points, limit_db));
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
