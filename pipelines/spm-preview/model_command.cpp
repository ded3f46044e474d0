#include <cmath>
#include <numbers>

#include "preview_commands.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/model_spec.h"
#include "spm/pipeline/output.h"
#include "spm/sim/conversions.h"
#include "spm/sim/frequency_response.h"

namespace spm::preview_stage {

void RunModel(const pipeline::CommonOptions& options) {
  using pipeline::Json;
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  pipeline::FrequencyGridSpec grid;
  config.Bind("bode", grid);
  const auto axes = BindAxisModels(config);
  config.CheckAllConsumed();
  if (axes.empty()) throw InputError("no model given", "[model.x] or [model.y]", "none");

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-preview model", config.Resolved());
  const Eigen::VectorXd omega = sim::LogSpace(grid.w_min, grid.w_max, grid.points);
  for (const auto& [axis, sys, source] : axes) {
    Json r = Json::object();
    r["model"] = pipeline::ModelToJson(sys);
    const std::string unit = sys.IsDiscrete() ? "_z" : "_rad_per_ms";  // a discrete model's are in z
    r["poles" + unit] = pipeline::ComplexListToJson(sim::Poles(sys));
    r["zeros" + unit] = pipeline::ComplexListToJson(sim::TransmissionZeros(sys));
    r["dc_gain_angstrom_per_v"] = sim::DcGain(sys)(0, 0);
    if (source) r["model_source"] = *source;
    results["model"][axis] = r;

    const Eigen::VectorXcd g = sim::FrequencyResponseSiso(sys, omega);
    const Eigen::VectorXd mag_db = sim::MagnitudeDb(g);
    const Eigen::VectorXd phase = sim::UnwrappedPhaseDeg(g);
    pipeline::CsvTable bode{{"omega_rad_per_ms", "freq_hz", "mag_db", "phase_deg"}, {{}, {}, {}, {}}};
    for (Eigen::Index i = 0; i < omega.size(); ++i) {
      bode.columns[0].push_back(omega(i));
      bode.columns[1].push_back(omega(i) * 1000.0 / (2.0 * std::numbers::pi));  // rad/ms -> Hz
      bode.columns[2].push_back(mag_db(i));
      bode.columns[3].push_back(phase(i));
    }
    out.AddCsv("bode_" + axis + ".csv", bode);
  }
  out.Commit(results);
}

}  // namespace spm::preview_stage
