#pragma once
// spm-image afm: simulated AFM images of a calibration grating from the measured fast-axis (x)
// tracking of each controller (Aridogan, Shan & Leang 2009, Section 5.1, Fig. 14) and their
// distortion against the ideal image (RMS height difference, SSIM).
#include <algorithm>
#include <string>
#include <vector>

#include "spm/pipeline/stage.h"
#include "spm/sim/errors.h"

namespace spm::image_stage {

/// The [afm_image] section of the study file, which also holds the scan keys of
/// sim::AfmScanOptions (scan_hz, lines, pixels, passes); [afm_image.grating] binds
/// sim::GratingOptions (the reference topography). [paper] and [study] are free-form.
///
/// Outputs in --out DIR: results.json with afm_image.table = [{controller, pass, rms_nm, ssim,
/// max_error_um}] (pass 1, 2 per controller in config order), afm_image.grid (image area and
/// pixel size), afm_image.images.<c>.pass<p> and afm_image.ideal_images.pass<p> (file names,
/// pixels sampled outside the grating);
/// afm_reference.png (the grating raster), afm_ideal_pass<p>.png (x = x_ref),
/// afm_<controller>_pass<p>.png, afm_distortion.csv (pass, rms_nm_<c>, ssim_<c>,
/// max_error_um_<c>) and afm_tracking_error.csv (the last imaged period: t_s, x_ref_um,
/// error_<c>_um = x_<c> - x_ref).
struct AfmImageStageOptions {
  /// Trajectory CSV of spm-rc (t_s,x_ref_um,x_<controller>_um,...), relative to the TOML
  /// file's folder (or absolute).
  std::string trajectories = "tracking_trajectories_25hz.csv";
  /// Controllers to image (the <c> of x_<c>_um), in this order; empty = every one in the CSV.
  std::vector<std::string> controllers = {};
  /// Integer magnification of the simulated-image PNGs (nearest neighbour), [1, 16].
  int png_scale = 2;

  void Validate() const {
    Require(!trajectories.empty(), "AfmImageStageOptions::trajectories", trajectories, "a file path");
    for (size_t k = 0; k < controllers.size(); ++k) {
      const std::string& c = controllers[k];
      Require(!c.empty() && c.find_first_of("/\\ ,") == std::string::npos, "AfmImageStageOptions::controllers", c,
              "controller names without separators");
      Require(std::find(controllers.begin(), controllers.begin() + k, c) == controllers.begin() + k,
              "AfmImageStageOptions::controllers", c, "controller names distinct");
    }
    Require(png_scale >= 1 && png_scale <= 16, "AfmImageStageOptions::png_scale", png_scale, "1 <= png_scale <= 16");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("trajectories", trajectories, "", "spm-rc trajectory CSV (t_s,x_ref_um,x_<c>_um...), relative to the TOML folder");
    v("controllers", controllers, "", "controllers to image in this order; empty = all in the CSV");
    v("png_scale", png_scale, "", "integer magnification of the simulated-image PNGs, [1, 16]");
  }
};

/// Reads the config and the trajectory CSV, simulates the ideal image and pass 1 and 2 of every
/// controller, writes results.json (afm_image.table), the PNGs and the CSVs (see above).
void RunAfmImage(const pipeline::CommonOptions& options);

}  // namespace spm::image_stage
