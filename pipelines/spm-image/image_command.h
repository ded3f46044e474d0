#pragma once
// spm-image: simulated constant-height STM images of HOPG from tracked trajectories and their
// atom-spacing statistics (Zou & Devasia 2004, Sec. IV-C, eq. (31), Table I).
#include <string>
#include <vector>

#include "spm/pipeline/stage.h"
#include "spm/sim/errors.h"

namespace spm::image_stage {

/// The [image] section of the study file. The other sections bind library options structs:
///   [image.surface] sim::HopgSurfaceOptions   (lattice spacing/rotation/offset, current model)
///   [image.grid]    sim::ImageOptions         (pixels, scan area)
///   [image.detect]  sim::AtomDetectionOptions (smoothing, maxima, centroid, border margin)
///   [image.pairs]   sim::LatticePairOptions   (nominal d_a, Delaunay edge-length rule)
///   [image.png]     sim::PngOptions           (overlay PNG, magnification)
/// [paper] and [study] are free-form (kept in results "config").
///
/// Outputs in --out DIR: results.json with image.table = [{method, mu_d_angstrom,
/// sigma_d_angstrom, delta_max_angstrom, delta_max_ratio, atoms, pairs}] (eq. (31), Table I; NaN
/// statistics are written as null), image.grid (the desired scan area and pixel size),
/// image.methods.<m> (file names, samples used, filled pixels); image_<m>.png (grey image),
/// image_<m>_overlay.png (with [image.png] overlay), atoms_<m>.csv and pairs_<m>.csv (with
/// write_atoms).
struct ImageStageOptions {
  /// Trajectory CSV (t_ms, x_des_angstrom, y_des_angstrom, x_<m>_angstrom, y_<m>_angstrom...),
  /// relative to the TOML file's folder (or absolute).
  std::string trajectories = "trajectories.csv";
  /// Methods to image, in this order; empty = every method of the CSV in file order.
  std::vector<std::string> methods = {};
  /// Also write atoms_<method>.csv (centres) and pairs_<method>.csv (adjacent pairs).
  bool write_atoms = true;

  void Validate() const {
    Require(!trajectories.empty(), "ImageStageOptions::trajectories", trajectories, "a file path");
    for (const auto& m : methods) {
      Require(!m.empty() && m.find_first_of("/\\ ,") == std::string::npos, "ImageStageOptions::methods", m,
              "method names without separators");
    }
  }

  template <class V>
  void VisitFields(V&& v) {
    v("trajectories", trajectories, "", "trajectory CSV, relative to the TOML folder");
    v("methods", methods, "", "methods to image in this order; empty = all in the CSV");
    v("write_atoms", write_atoms, "", "also write atoms_<method>.csv and pairs_<method>.csv");
  }
};

/// Reads the config and the trajectory CSV, images every method, writes results.json
/// (image.table), image_<method>.png (and image_<method>_overlay.png with image.png.overlay).
void RunImage(const pipeline::CommonOptions& options);

}  // namespace spm::image_stage
