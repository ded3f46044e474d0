// results margins of spm-lqr (lqr_sections.h): the integral + observer loop broken at the plant
// input, on G_1 z^-n_d and on the measured FRF points. The numbers are libsim's (loop_margins.h).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "lqr_sections.h"
#include "spm/design/lq/controller_realization.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/sim/conversions.h"
#include "spm/sim/interconnect.h"

namespace spm::lqr_stage {

Json MarginsSection(const design::TrackingController& controller, const Identified& id, const LqrConfig& c,
                    const pipeline::Config& config) {
  const double ts_s = controller.g1.ts_s;
  const Eigen::VectorXd grid_hz = pipeline::LoopMarginsGrid(c.margins, ts_s, config.Where("margins.min_hz"));
  std::optional<pipeline::MeasuredFrfPoints> measured;
  if (id.frf.freq_hz.size() > 0) {
    measured = pipeline::PointsBelowNyquist(id.frf.freq_hz, id.frf.response, ts_s, "measured FRF (" + id.frf.source + ")");
  }
  const pipeline::MeasuredFrfPoints* points = measured ? &*measured : nullptr;
  const double limit_db = c.margins.peak_sensitivity_limit_db;
  Json rows = Json::array();
  rows.push_back(pipeline::LoopMarginsRow("linear", design::MeasurementFeedbackOf(controller), controller.g1, grid_hz,
                                          points, limit_db));
  // The loop closed at unit feedback on the model (the design's own closed loop): several gain
  // crossovers can leave a negative phase margin at one of them on a stable loop.
  double radius = 0.0;
  const sim::StateSpace unit = sim::StaticGain(Eigen::MatrixXd::Ones(1, 1), ts_s);
  for (const sim::Complex& p : sim::Poles(sim::Feedback(design::LoopAtPlantInput(controller), unit))) {
    radius = std::max(radius, std::abs(p));
  }
  Json j = Json::object();
  j["model_closed_loop_spectral_radius"] = radius;
  j["loop"] = "broken at the plant input: L = K(z) G_1(z) z^-n_d, K the law's transfer from y to -u (r = 0)";
  j["grid"] = fmt::format("{} log-spaced points {:g} Hz .. {:g} Hz (Nyquist); crossings refined on the model",
                          c.margins.grid_points, c.margins.min_hz, 0.5 / ts_s);
  j["peak_sensitivity_limit_db"] = limit_db;
  j["measured_source"] = measured ? Json(id.frf.source) : Json(nullptr);
  j["measured_points"] = measured ? static_cast<long>(measured->freq_hz.size()) : 0L;
  j["table"] = rows;
  return j;
}

}  // namespace spm::lqr_stage
