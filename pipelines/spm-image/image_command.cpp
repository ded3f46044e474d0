#include "image_command.h"

#include <algorithm>

#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/sim/lattice_analysis.h"
#include "spm/sim/stm_image.h"
#include "trajectory_csv.h"

namespace spm::image_stage {

namespace {

using pipeline::Json;

/// The config sections of `spm-image` (STM).
struct ImageSetup {
  ImageStageOptions stage;
  sim::HopgSurfaceOptions surface;
  sim::ImageOptions grid;
  sim::AtomDetectionOptions detect;
  sim::LatticePairOptions pairs;
  sim::PngOptions png;
};

/// The methods of the file to image: image.methods in that order, or every one in file order.
/// Throws InputError "missing column" for a method the file does not have.
std::vector<const TrackedTrajectory*> SelectMethods(const TrajectoryFile& traj, const std::vector<std::string>& methods,
                                                    const std::string& csv_path, const pipeline::Config& config) {
  std::vector<const TrackedTrajectory*> selected;
  if (methods.empty()) {
    for (const auto& m : traj.methods) selected.push_back(&m);
    return selected;
  }
  for (const auto& name : methods) {
    auto it = std::find_if(traj.methods.begin(), traj.methods.end(),
                           [&](const TrackedTrajectory& m) { return m.method == name; });
    if (it == traj.methods.end()) {
      throw InputError("missing column", csv_path + " header (" + config.Where("image.methods") + ")",
                       "x_" + name + "_angstrom");
    }
    selected.push_back(&*it);
  }
  return selected;
}

/// atoms_<method>.csv (detected centres) and pairs_<method>.csv (neighbour pairs), named in `d`.
void AddAtomCsvs(const std::string& method, const Eigen::Matrix2Xd& centres, const sim::SpacingStatistics& s,
                 Json& d, pipeline::OutputDir& out) {
  pipeline::CsvTable atoms{{"x_angstrom", "y_angstrom"}, {{}, {}}};
  for (Eigen::Index k = 0; k < centres.cols(); ++k) {
    atoms.columns[0].push_back(centres(0, k));
    atoms.columns[1].push_back(centres(1, k));
  }
  pipeline::CsvTable pair_table{{"i", "j", "distance_angstrom"}, {{}, {}, {}}};
  for (const auto& p : s.pair_list) {
    pair_table.columns[0].push_back(p.i);
    pair_table.columns[1].push_back(p.j);
    pair_table.columns[2].push_back(p.distance);
  }
  out.AddCsv("atoms_" + method + ".csv", atoms);
  out.AddCsv("pairs_" + method + ".csv", pair_table);
  d["atoms_csv"] = "atoms_" + method + ".csv";
  d["pairs_csv"] = "pairs_" + method + ".csv";
}

/// results.image.grid: the image area and pixel size of a simulated image.
Json GridJson(const sim::StmImage& img) {
  return Json{{"x_min_angstrom", img.x_min}, {"x_max_angstrom", img.x_max},
              {"y_min_angstrom", img.y_min}, {"y_max_angstrom", img.y_max},
              {"pixel_width_angstrom", img.PixelWidth()}, {"pixel_height_angstrom", img.PixelHeight()},
              {"pixels_x", img.current.cols}, {"pixels_y", img.current.rows}};
}

/// The image of one method (Table I): its spacing statistics as a row of `table`, its PNGs (and
/// atom CSVs when asked); returns results.image.methods.<method>, sets `grid_json`.
Json MethodImage(const TrackedTrajectory& m, const TrajectoryFile& traj, const ImageSetup& setup, Json& table,
                 Json& grid_json, pipeline::OutputDir& out) {
  const sim::StmImage img = sim::SimulateStmImage(traj.x_des_angstrom, traj.y_des_angstrom, m.x_angstrom,
                                                  m.y_angstrom, setup.surface, setup.grid);
  const Eigen::Matrix2Xd centres = sim::DetectAtoms(img, setup.detect);
  const sim::SpacingStatistics s = sim::AtomSpacingStatistics(centres, setup.pairs);
  table.push_back(Json{{"method", m.method},
                       {"mu_d_angstrom", s.mu_d_angstrom},
                       {"sigma_d_angstrom", s.sigma_d_angstrom},
                       {"delta_max_angstrom", s.delta_max_angstrom},
                       {"delta_max_ratio", s.delta_max_ratio},
                       {"atoms", s.atoms},
                       {"pairs", s.pairs}});
  const std::string png_name = "image_" + m.method + ".png";
  sim::PngOptions plain = setup.png;
  plain.overlay = false;
  out.AddFile(png_name, sim::EncodePng(img, plain));
  Json d = Json{{"png", png_name}, {"samples_used", img.samples_used}, {"filled_pixels", img.filled_pixels}};
  if (setup.png.overlay) {
    const std::string overlay_name = "image_" + m.method + "_overlay.png";
    out.AddFile(overlay_name, sim::EncodePng(img, setup.png, centres, s.pair_list));
    d["overlay_png"] = overlay_name;
  }
  if (setup.stage.write_atoms) AddAtomCsvs(m.method, centres, s, d, out);
  grid_json = GridJson(img);
  return d;
}

}  // namespace

void RunImage(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  ImageSetup setup;
  config.Bind("image", setup.stage);
  config.Bind("image.surface", setup.surface);
  config.Bind("image.grid", setup.grid);
  config.Bind("image.detect", setup.detect);
  config.Bind("image.pairs", setup.pairs);
  config.Bind("image.png", setup.png);
  config.CheckAllConsumed();

  const std::string csv_path = config.ResolvePath(setup.stage.trajectories).string();
  const TrajectoryFile traj = ReadTrajectoryCsv(csv_path);
  const std::vector<const TrackedTrajectory*> selected = SelectMethods(traj, setup.stage.methods, csv_path, config);

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-image", config.Resolved());
  Json table = Json::array();
  Json details = Json::object();
  Json grid_json;
  pipeline::Progress progress("spm-image", "images", static_cast<long>(selected.size()), options.quiet);
  long done = 0;
  for (const TrackedTrajectory* m : selected) {
    details[m->method] = MethodImage(*m, traj, setup, table, grid_json, out);
    progress.Update(++done);
  }
  progress.Finish();
  results["image"]["trajectories"] = csv_path;
  results["image"]["samples"] = traj.t_ms.size();
  results["image"]["ignored_columns"] = traj.ignored_columns;
  results["image"]["grid"] = grid_json;
  results["image"]["table"] = table;
  results["image"]["methods"] = details;
  out.Commit(results);
}

}  // namespace spm::image_stage
