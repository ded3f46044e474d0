#include "afm_command.h"

#include <algorithm>
#include <array>
#include <functional>

#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/sim/afm_image.h"
#include "spm/sim/lattice_analysis.h"
#include "spm/sim/stm_image.h"
#include "height_png.h"
#include "trajectory_csv.h"

namespace spm::image_stage {

namespace {

using pipeline::Json;

/// The config sections of `spm-image afm`.
struct AfmSetup {
  AfmImageStageOptions stage;
  sim::AfmScanOptions scan;
  sim::GratingOptions grating;
};

/// The scan layout of the trajectory file; an error names the config key for an option, else the
/// file for its data.
sim::ScanLayout LayoutOrWhere(const AfmTrajectoryFile& traj, const sim::AfmScanOptions& scan,
                              const pipeline::Config& config, const std::string& csv_path) {
  try {
    return sim::MakeScanLayout(traj.x_ref_um, traj.sample_time_s, scan);
  } catch (const InputError& e) {
    const std::string prefix = "AfmScanOptions::";
    if (e.Where().rfind(prefix, 0) == 0) throw e.WithWhere(config.Where("afm_image." + e.Where().substr(prefix.size())));
    throw e.WithWhere(csv_path + ", " + e.Where());
  }
}

/// The images of one run: the ideal passes (x = x_ref) and, per controller, pass 1 and 2 with their
/// distortion, and the CSVs that collect them.
struct AfmImages {
  std::array<sim::AfmImage, 2> ideal;
  Json ideal_images = Json::object();
  Json images = Json::object();
  Json table = Json::array();
  pipeline::CsvTable distortion{{"pass"}, {{1.0, 2.0}}};
  pipeline::CsvTable errors{{"t_s", "x_ref_um"}, {{}, {}}};
};

/// The reference raster and the ideal passes (PNGs, results.afm_image.ideal_images), and the time
/// and reference columns of afm_tracking_error.csv (the last imaged period).
void AddIdealImages(const sim::Grating& grating, const sim::ScanLayout& layout, const AfmTrajectoryFile& traj,
                    int png_scale, AfmImages& im, pipeline::OutputDir& out) {
  const double x0 = layout.x_min_um, x1 = layout.x_max_um, y0 = layout.y_min_um, y1 = layout.y_max_um;
  out.AddFile("afm_reference.png", HeightPng(grating.height_nm, grating.x_min_um,
                                             grating.x_min_um + grating.pixel_um * grating.height_nm.cols,
                                             grating.y_max_um - grating.pixel_um * grating.height_nm.rows,
                                             grating.y_max_um, 1));
  for (int p = 1; p <= 2; ++p) {
    im.ideal[p - 1] = sim::SimulateAfmImage(grating, layout, p, traj.x_ref_um, traj.x_ref_um);
    const std::string name = "afm_ideal_pass" + std::to_string(p) + ".png";
    out.AddFile(name, HeightPng(im.ideal[p - 1].height_nm, x0, x1, y0, y1, png_scale));
    im.ideal_images["pass" + std::to_string(p)] =
        Json{{"png", name}, {"outside_pixels", im.ideal[p - 1].outside_pixels}};
  }
  for (int k = layout.samples_used - layout.period_samples; k < layout.samples_used; ++k) {
    im.errors.columns[0].push_back(traj.t_s(k));
    im.errors.columns[1].push_back(traj.x_ref_um(k));
  }
}

/// Pass 1 and 2 of controller `c` from its measured x: PNGs, table rows (RMS, SSIM against the
/// ideal pass, max tracking error), its distortion columns and its tracking error over the last
/// imaged period. One progress step per pass.
void AddControllerImages(const std::string& c, const Eigen::VectorXd& x, const sim::Grating& grating,
                         const sim::ScanLayout& layout, const AfmTrajectoryFile& traj, int png_scale, AfmImages& im,
                         pipeline::OutputDir& out, const std::function<void()>& step) {
  const double x0 = layout.x_min_um, x1 = layout.x_max_um, y0 = layout.y_min_um, y1 = layout.y_max_um;
  std::array<std::vector<double>, 3> cols;  // rms, ssim, max error per pass
  for (int p = 1; p <= 2; ++p) {
    const sim::AfmImage img = sim::SimulateAfmImage(grating, layout, p, traj.x_ref_um, x);
    const sim::ImageDistortion d = sim::CompareImages(im.ideal[p - 1].height_nm, img.height_nm);
    im.table.push_back(Json{{"controller", c}, {"pass", p}, {"rms_nm", d.rms_nm}, {"ssim", d.ssim},
                            {"max_error_um", img.max_error_um}});
    cols[0].push_back(d.rms_nm);
    cols[1].push_back(d.ssim);
    cols[2].push_back(img.max_error_um);
    const std::string name = "afm_" + c + "_pass" + std::to_string(p) + ".png";
    out.AddFile(name, HeightPng(img.height_nm, x0, x1, y0, y1, png_scale));
    im.images[c]["pass" + std::to_string(p)] = Json{{"png", name}, {"outside_pixels", img.outside_pixels}};
    step();
  }
  const std::array<std::string, 3> keys = {"rms_nm_", "ssim_", "max_error_um_"};
  for (size_t q = 0; q < keys.size(); ++q) {
    im.distortion.header.push_back(keys[q] + c);
    im.distortion.columns.push_back(cols[q]);
  }
  im.errors.header.push_back("error_" + c + "_um");
  im.errors.columns.emplace_back();
  for (int k = layout.samples_used - layout.period_samples; k < layout.samples_used; ++k) {
    im.errors.columns.back().push_back(x(k) - traj.x_ref_um(k));
  }
}

/// results.afm_image: the input, the image grid, the grating, the table and the file names.
Json AfmImageJson(const std::string& csv_path, const AfmTrajectoryFile& traj, const sim::ScanLayout& layout,
                  const sim::AfmScanOptions& scan, const sim::Grating& grating, const AfmImages& im) {
  Json r = Json::object();
  r["trajectories"] = csv_path;
  r["samples"] = traj.t_s.size();
  r["sample_time_s"] = traj.sample_time_s;
  r["period_samples"] = layout.period_samples;
  r["samples_used"] = layout.samples_used;
  r["grid"] = Json{{"x_min_um", layout.x_min_um}, {"x_max_um", layout.x_max_um}, {"y_min_um", layout.y_min_um},
                   {"y_max_um", layout.y_max_um}, {"pixel_width_um", layout.PixelWidth()},
                   {"line_height_um", layout.LineHeight()}, {"pixels", scan.pixels}, {"lines", scan.lines}};
  r["grating"] = Json{{"pixel_um", grating.pixel_um}, {"pixels", grating.height_nm.cols},
                      {"png", "afm_reference.png"}};
  r["table"] = im.table;
  r["ideal_images"] = im.ideal_images;
  r["images"] = im.images;
  r["distortion_csv"] = "afm_distortion.csv";
  r["tracking_error_csv"] = "afm_tracking_error.csv";
  return r;
}

}  // namespace

void RunAfmImage(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  AfmSetup setup;
  config.Bind("afm_image", setup.stage);
  config.Bind("afm_image", setup.scan);
  config.Bind("afm_image.grating", setup.grating);
  config.CheckAllConsumed();

  const std::string csv_path = config.ResolvePath(setup.stage.trajectories).string();
  const AfmTrajectoryFile traj = ReadAfmTrajectoryCsv(csv_path, setup.stage.controllers);
  const std::vector<std::string>& controllers =
      setup.stage.controllers.empty() ? traj.controllers : setup.stage.controllers;
  const sim::ScanLayout layout = LayoutOrWhere(traj, setup.scan, config, csv_path);
  const sim::Grating grating = sim::MakeGrating(setup.grating);

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-image", config.Resolved());
  AfmImages im;
  AddIdealImages(grating, layout, traj, setup.stage.png_scale, im, out);
  pipeline::Progress progress("spm-image", "afm images", static_cast<long>(2 * controllers.size()), options.quiet);
  long done = 0;
  const std::function<void()> step = [&] { progress.Update(++done); };
  for (const auto& c : controllers) {
    const auto it = std::find(traj.controllers.begin(), traj.controllers.end(), c);
    const Eigen::VectorXd& x = traj.x_um[static_cast<size_t>(it - traj.controllers.begin())];
    AddControllerImages(c, x, grating, layout, traj, setup.stage.png_scale, im, out, step);
  }
  progress.Finish();
  out.AddCsv("afm_distortion.csv", im.distortion);
  out.AddCsv("afm_tracking_error.csv", im.errors);
  results["afm_image"] = AfmImageJson(csv_path, traj, layout, setup.scan, grating, im);
  out.Commit(results);
}

}  // namespace spm::image_stage
