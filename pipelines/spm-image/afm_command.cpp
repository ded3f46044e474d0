#include "afm_command.h"

#include <algorithm>
#include <array>

#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/sim/afm_image.h"
#include "spm/sim/lattice_analysis.h"
#include "spm/sim/stm_image.h"
#include "trajectory_csv.h"

namespace spm::image_stage {

namespace {

// PNG bytes of a height image through the STM stage's encoder (grey linear from the image's
// minimum to its maximum). EncodePng takes an StmImage; its extents are only used for overlays,
// which these images do not have, so they are passed in um.
std::string HeightPng(const cv::Mat& height_nm, double x_min, double x_max, double y_min, double y_max, int scale) {
  sim::StmImage img;
  img.current = height_nm;
  img.x_min = x_min;
  img.x_max = x_max;
  img.y_min = y_min;
  img.y_max = y_max;
  sim::PngOptions png;
  png.scale = scale;
  return sim::EncodePng(img, png);
}

}  // namespace

void RunAfmImage(const pipeline::CommonOptions& options) {
  using pipeline::Json;
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  AfmImageStageOptions stage;
  sim::AfmScanOptions scan;
  sim::GratingOptions grating_options;
  config.Bind("afm_image", stage);
  config.Bind("afm_image", scan);
  config.Bind("afm_image.grating", grating_options);
  config.CheckAllConsumed();

  const std::string csv_path = config.ResolvePath(stage.trajectories).string();
  const AfmTrajectoryFile traj = ReadAfmTrajectoryCsv(csv_path, stage.controllers);
  const std::vector<std::string> controllers = stage.controllers.empty() ? traj.controllers : stage.controllers;
  auto x_of = [&](const std::string& name) -> const Eigen::VectorXd& {
    const auto it = std::find(traj.controllers.begin(), traj.controllers.end(), name);
    return traj.x_um[static_cast<size_t>(it - traj.controllers.begin())];
  };

  sim::ScanLayout layout;
  try {
    layout = sim::MakeScanLayout(traj.x_ref_um, traj.sample_time_s, scan);
  } catch (const InputError& e) {
    // Name the config key for an option, else the file for its data.
    const std::string prefix = "AfmScanOptions::";
    if (e.Where().rfind(prefix, 0) == 0) throw e.WithWhere(config.Where("afm_image." + e.Where().substr(prefix.size())));
    throw e.WithWhere(csv_path + ", " + e.Where());
  }
  const sim::Grating grating = sim::MakeGrating(grating_options);

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-image", config.Resolved());
  const double x0 = layout.x_min_um, x1 = layout.x_max_um, y0 = layout.y_min_um, y1 = layout.y_max_um;
  out.AddFile("afm_reference.png", HeightPng(grating.height_nm, grating.x_min_um,
                                             grating.x_min_um + grating.pixel_um * grating.height_nm.cols,
                                             grating.y_max_um - grating.pixel_um * grating.height_nm.rows,
                                             grating.y_max_um, 1));
  Json ideal_images = Json::object();
  Json images = Json::object();
  std::array<sim::AfmImage, 2> ideal;
  for (int p = 1; p <= 2; ++p) {
    ideal[p - 1] = sim::SimulateAfmImage(grating, layout, p, traj.x_ref_um, traj.x_ref_um);
    const std::string name = "afm_ideal_pass" + std::to_string(p) + ".png";
    out.AddFile(name, HeightPng(ideal[p - 1].height_nm, x0, x1, y0, y1, stage.png_scale));
    ideal_images["pass" + std::to_string(p)] = Json{{"png", name}, {"outside_pixels", ideal[p - 1].outside_pixels}};
  }

  Json table = Json::array();
  pipeline::CsvTable distortion{{"pass"}, {{1.0, 2.0}}};
  const int n_period = layout.period_samples;
  const int last0 = layout.samples_used - n_period;
  pipeline::CsvTable errors{{"t_s", "x_ref_um"}, {{}, {}}};
  for (int k = last0; k < layout.samples_used; ++k) {
    errors.columns[0].push_back(traj.t_s(k));
    errors.columns[1].push_back(traj.x_ref_um(k));
  }
  pipeline::Progress progress("spm-image", "afm images", static_cast<long>(2 * controllers.size()), options.quiet);
  long done = 0;
  for (const auto& c : controllers) {
    const Eigen::VectorXd& x = x_of(c);
    std::array<std::vector<double>, 3> cols;  // rms, ssim, max error per pass
    for (int p = 1; p <= 2; ++p) {
      const sim::AfmImage img = sim::SimulateAfmImage(grating, layout, p, traj.x_ref_um, x);
      const sim::ImageDistortion d = sim::CompareImages(ideal[p - 1].height_nm, img.height_nm);
      table.push_back(Json{{"controller", c}, {"pass", p}, {"rms_nm", d.rms_nm}, {"ssim", d.ssim},
                           {"max_error_um", img.max_error_um}});
      cols[0].push_back(d.rms_nm);
      cols[1].push_back(d.ssim);
      cols[2].push_back(img.max_error_um);
      const std::string name = "afm_" + c + "_pass" + std::to_string(p) + ".png";
      out.AddFile(name, HeightPng(img.height_nm, x0, x1, y0, y1, stage.png_scale));
      images[c]["pass" + std::to_string(p)] = Json{{"png", name}, {"outside_pixels", img.outside_pixels}};
      progress.Update(++done);
    }
    const std::array<std::string, 3> keys = {"rms_nm_", "ssim_", "max_error_um_"};
    for (size_t q = 0; q < keys.size(); ++q) {
      distortion.header.push_back(keys[q] + c);
      distortion.columns.push_back(cols[q]);
    }
    errors.header.push_back("error_" + c + "_um");
    errors.columns.emplace_back();
    for (int k = last0; k < layout.samples_used; ++k) errors.columns.back().push_back(x(k) - traj.x_ref_um(k));
  }
  progress.Finish();
  out.AddCsv("afm_distortion.csv", distortion);
  out.AddCsv("afm_tracking_error.csv", errors);

  Json& r = results["afm_image"];
  r["trajectories"] = csv_path;
  r["samples"] = traj.t_s.size();
  r["sample_time_s"] = traj.sample_time_s;
  r["period_samples"] = n_period;
  r["samples_used"] = layout.samples_used;
  r["grid"] = Json{{"x_min_um", x0}, {"x_max_um", x1}, {"y_min_um", y0}, {"y_max_um", y1},
                   {"pixel_width_um", layout.PixelWidth()}, {"line_height_um", layout.LineHeight()},
                   {"pixels", scan.pixels}, {"lines", scan.lines}};
  r["grating"] = Json{{"pixel_um", grating.pixel_um}, {"pixels", grating.height_nm.cols},
                      {"png", "afm_reference.png"}};
  r["table"] = table;
  r["ideal_images"] = ideal_images;
  r["images"] = images;
  r["distortion_csv"] = "afm_distortion.csv";
  r["tracking_error_csv"] = "afm_tracking_error.csv";
  out.Commit(results);
}

}  // namespace spm::image_stage
