#pragma once
// Simulated constant-height STM images of HOPG from tracked x-y trajectories (Zou & Devasia
// 2004, Sections III-B and IV-C): the tunneling current is sampled at the ACTUAL tip position and
// plotted at the DESIRED position of the forward scans, as the paper does.
//
// Coordinates: angstrom. Image rows run from the top (largest desired y) down, columns from the
// left (smallest desired x), so that the image reads like the x-y plane (y up).
#include <Eigen/Dense>
#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "spm/sim/enum_names.h"
#include "spm/sim/errors.h"

namespace spm::sim {

/// The HOPG surface seen by a constant-height STM: only every other carbon atom of the
/// hexagonal layer is imaged, so the visible atoms form a triangular lattice
///   r_ij = offset + i a_1 + j a_2,  a_1 = d (cos t, sin t),  a_2 = d (cos(t + 60°), sin(t + 60°))
/// with d = lattice_spacing_angstrom (2.46 Å, paper Section IV-C) and t = rotation_deg.
/// The current is a sum over atoms of a smooth function of the tip-atom distance r:
///  - model "gaussian":  I = sum_ij exp(-r_ij^2 / (2 w^2)),  w = bump_width_angstrom;
///  - model "tunneling": I = sum_ij exp(-2 kappa (sqrt(r_ij^2 + h^2) - h)),
///    kappa = decay_per_angstrom, h = tip_height_angstrom (the tip-to-atom-plane distance);
/// relative units (1 = tip on top of an isolated atom). Atoms whose term is below 1e-9 of the
/// on-top value are left out (the cut-off radius follows from the model's parameters).
/// Current model of the HOPG surface (HopgSurfaceOptions::model).
enum class HopgCurrentModel { kGaussian, kTunneling };
/// The TOML spelling of each HopgCurrentModel (results.json and messages use the same).
constexpr std::array<EnumName<HopgCurrentModel>, 2> EnumNames(HopgCurrentModel) {
  return {{{HopgCurrentModel::kGaussian, "gaussian"}, {HopgCurrentModel::kTunneling, "tunneling"}}};
}

struct HopgSurfaceOptions {
  /// Atom spacing d of the imaged triangular lattice, Å; > 0 (HOPG: 2.46, paper Sec. IV-C).
  double lattice_spacing_angstrom = 2.46;
  /// Angle t of the lattice vector a_1 from the x axis, degrees; finite.
  double rotation_deg = 0.0;
  /// Position of the lattice atom r_00 (x, y), Å; finite.
  std::array<double, 2> offset_angstrom = {0.0, 0.0};
  /// Current model: "gaussian" or "tunneling" (see above).
  HopgCurrentModel model = HopgCurrentModel::kGaussian;
  /// Gaussian bump standard deviation w, Å; in (0, lattice spacing].
  double bump_width_angstrom = 0.5;
  /// Tunneling decay constant kappa, 1/Å; > 0 (about 1.1 for a 4.5 eV barrier).
  double decay_per_angstrom = 1.1;
  /// Tunneling tip height h above the atom plane, Å; > 0.
  double tip_height_angstrom = 1.0;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("lattice_spacing_angstrom", lattice_spacing_angstrom, "angstrom",
      "atom spacing d of the imaged triangular lattice, > 0 (HOPG 2.46)");
    v("rotation_deg", rotation_deg, "deg", "angle of lattice vector a_1 from the x axis");
    v("offset_angstrom", offset_angstrom, "angstrom", "position (x, y) of lattice atom r_00");
    v("model", model, "", "current model: gaussian (bump per atom) or tunneling (exp decay)");
    v("bump_width_angstrom", bump_width_angstrom, "angstrom",
      "gaussian bump standard deviation w, (0, lattice spacing]");
    v("decay_per_angstrom", decay_per_angstrom, "1/angstrom", "tunneling decay constant kappa, > 0");
    v("tip_height_angstrom", tip_height_angstrom, "angstrom",
      "tunneling tip height h above the atom plane, > 0");
  }
};

/// Positions (rows: x, y in Å) of the lattice atoms of `surface` inside the rectangle
/// [x_min, x_max] x [y_min, y_max] (inclusive). Throws InputError for invalid options or an
/// empty/non-finite rectangle.
Eigen::Matrix2Xd LatticeAtoms(const HopgSurfaceOptions& surface, double x_min, double x_max,
                              double y_min, double y_max);

/// Tunneling current (relative units, see HopgSurfaceOptions) at the actual tip position
/// (x, y) in Å. Throws InputError for invalid options or a non-finite position.
double SampleCurrent(const HopgSurfaceOptions& surface, double x_actual, double y_actual);

/// SampleCurrent at each sample of a trajectory; x_actual, y_actual of equal length N.
/// Throws InputError for unequal lengths, non-finite samples or invalid options.
Eigen::VectorXd SampleCurrent(const HopgSurfaceOptions& surface, const Eigen::VectorXd& x_actual,
                              const Eigen::VectorXd& y_actual);

/// Options of FormImage: the image grid over the desired scan area.
struct ImageOptions {
  /// Image columns (along desired x); >= 8.
  int pixels_x = 128;
  /// Image rows (along desired y); >= 8. One row per scan line is natural.
  int pixels_y = 128;
  /// Take the scan area from the bounding box of the desired forward-scan samples, widened by
  /// half a pixel on each side (true), or from area_x_angstrom / area_y_angstrom (false).
  bool auto_area = true;
  /// Desired x range [x_min, x_max] covered by the image when auto_area is false, Å; x_min < x_max.
  std::array<double, 2> area_x_angstrom = {0.0, 0.0};
  /// Desired y range [y_min, y_max] covered by the image when auto_area is false, Å; y_min < y_max.
  std::array<double, 2> area_y_angstrom = {0.0, 0.0};

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("pixels_x", pixels_x, "", "image columns along desired x, >= 8");
    v("pixels_y", pixels_y, "", "image rows along desired y, >= 8");
    v("auto_area", auto_area, "",
      "scan area = bounding box of the desired forward samples + half a pixel (else area_x/y)");
    v("area_x_angstrom", area_x_angstrom, "angstrom", "desired x range [min, max] when not auto_area");
    v("area_y_angstrom", area_y_angstrom, "angstrom", "desired y range [min, max] when not auto_area");
  }
};

/// An STM image on a grid over the desired scan area.
struct StmImage {
  cv::Mat current;        ///< CV_64F, pixels_y x pixels_x: mean current per pixel (empty ones filled)
  cv::Mat counts;         ///< CV_32S, same size: samples binned into each pixel (0 = filled)
  double x_min = 0.0;     ///< desired x of the left image edge, Å
  double x_max = 0.0;     ///< desired x of the right image edge, Å
  double y_min = 0.0;     ///< desired y of the bottom image edge, Å
  double y_max = 0.0;     ///< desired y of the top image edge, Å
  int samples_used = 0;   ///< forward-scan samples binned
  int filled_pixels = 0;  ///< pixels without samples, filled from their nearest valid pixel

  double PixelWidth() const { return (x_max - x_min) / current.cols; }   ///< Å per column
  double PixelHeight() const { return (y_max - y_min) / current.rows; }  ///< Å per row
  /// Desired position (Å) of the (sub-pixel) image point (col, row), pixel centres at integers:
  /// x = x_min + (col + 0.5) PixelWidth(), y = y_max - (row + 0.5) PixelHeight().
  Eigen::Vector2d PixelToDesired(double col, double row) const {
    return {x_min + (col + 0.5) * PixelWidth(), y_max - (row + 0.5) * PixelHeight()};
  }
};

/// Forward-scan samples of a raster (paper Sec. III-B: current is collected only while x moves
/// left to right): sample k is forward when x_des(k+1) > x_des(k) (the last sample when
/// x_des(N-1) > x_des(N-2)). Size N >= 2. Throws InputError for N < 2 or non-finite samples.
std::vector<bool> ForwardScanMask(const Eigen::VectorXd& x_des);

/// Image formation of the paper: the current measured at sample k (at the actual tip position)
/// is plotted at the desired position (x_des(k), y_des(k)). Forward-scan samples
/// (ForwardScanMask) inside the scan area (auto_area: the bounding box of the forward samples
/// widened by half a pixel on each side, so that the outermost pixel centres lie on the extreme
/// samples and evenly spaced scan lines fall one per row when pixels_y equals their count;
/// else area_x/area_y) are binned into the pixel containing their desired
/// position (a sample on the right/top edge goes to the last column/row); a pixel's value is the
/// mean of its samples. Pixels without samples are filled with the value of the nearest pixel
/// that has samples (nearest in the 5x5 chamfer distance of cv::distanceTransform with
/// DIST_LABEL_PIXEL; no interpolation, so no invented features). Sizes: all N >= 2.
/// Throws InputError for unequal sizes, non-finite samples, invalid options, a degenerate auto
/// area (no forward samples, or zero extent in x or y) or an area with no samples in it.
StmImage FormImage(const Eigen::VectorXd& x_des, const Eigen::VectorXd& y_des,
                   const Eigen::VectorXd& current, const ImageOptions& options = {});

/// SampleCurrent at the actual positions followed by FormImage at the desired ones.
/// Sizes: all four of length N >= 2. Throws as SampleCurrent and FormImage.
StmImage SimulateStmImage(const Eigen::VectorXd& x_des, const Eigen::VectorXd& y_des,
                          const Eigen::VectorXd& x_actual, const Eigen::VectorXd& y_actual,
                          const HopgSurfaceOptions& surface, const ImageOptions& options = {});

}  // namespace spm::sim
