#pragma once
// A measured AFM height image prepared as a user would before simulating a scan over it
// (issue 15 part 7): raw converter counts in, saturated pixels treated as missing, a
// least-squares plane removed, heights in % of the levelled (robust) peak-to-valley, missing
// pixels filled along their line for the simulation and flagged.
//
// Why a plane and not first-order line levelling: a line fit removes each line's own offset and
// slope, which on a pit grating depends on how much of the line crosses pits (a line through a
// row of pits is pulled down, the plateau of that line pushed up: the well-known line-levelling
// streak) and removes exactly the line-to-line change the z loop has to follow. A plane over all
// valid pixels removes the sample tilt only and leaves the lines as the tip saw them.
//
// Image layout: Eigen matrices rows x cols, row l = scan line l (the first line at row 0),
// column j = pixel j along the line (fast axis). Nothing here reads a file.
#include <Eigen/Dense>
#include <cmath>

#include "spm/sim/errors.h"

namespace spm::sim {

/// What the raw image means and how it is prepared (section [zscan.topography] of a study).
struct TopographyOptions {
  /// Raw value of a saturated pixel (the converter's limit), counts; finite. Pixels equal to it
  /// are missing.
  double saturated_count = -32767.0;
  /// Height per count, nm; > 0. Not recorded with a raw image: the study states what it assumes.
  double height_nm_per_count = 1.0;
  /// Side of the (square) scan area along a line, um; > 0. Assumed likewise.
  double scan_size_um = 1.0;
  /// Percentile (in %) of the levelled valid heights taken as the valley; [0, 50).
  double low_percentile = 1.0;
  /// Percentile (in %) taken as the peak; (50, 100]. The peak-to-valley is between the two.
  double high_percentile = 99.0;

  void Validate() const {
    Require(std::isfinite(saturated_count), "TopographyOptions::saturated_count", saturated_count, "finite");
    Require(height_nm_per_count > 0.0 && std::isfinite(height_nm_per_count), "TopographyOptions::height_nm_per_count",
            height_nm_per_count, "height_nm_per_count > 0");
    Require(scan_size_um > 0.0 && std::isfinite(scan_size_um), "TopographyOptions::scan_size_um", scan_size_um,
            "scan_size_um > 0");
    Require(low_percentile >= 0.0 && low_percentile < 50.0, "TopographyOptions::low_percentile", low_percentile,
            "0 <= low_percentile < 50");
    Require(high_percentile > 50.0 && high_percentile <= 100.0, "TopographyOptions::high_percentile",
            high_percentile, "50 < high_percentile <= 100");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("saturated_count", saturated_count, "counts", "raw value of a saturated pixel (missing)");
    v("height_nm_per_count", height_nm_per_count, "nm", "assumed height per count, > 0");
    v("scan_size_um", scan_size_um, "um", "assumed side of the scan area along a line, > 0");
    v("low_percentile", low_percentile, "%", "percentile of the levelled heights taken as valley, [0, 50)");
    v("high_percentile", high_percentile, "%", "percentile taken as peak, (50, 100]");
  }
};

/// The least-squares plane h(l, j) = c0 + c_col (j - j_c) + c_row (l - l_c) over the valid
/// pixels (j_c = (cols - 1)/2, l_c = (rows - 1)/2: centred coordinates keep the 3 columns of the
/// design matrix near orthogonal), solved by column-pivoting Householder QR.
struct PlaneFit {
  double offset_counts = 0.0;         ///< c0, counts (height at the image centre)
  double slope_col_counts = 0.0;      ///< c_col, counts per pixel along a line
  double slope_row_counts = 0.0;      ///< c_row, counts per line
  double residual_rms_counts = 0.0;   ///< rms of the valid pixels after levelling, counts
  double condition = 0.0;             ///< |R_00| / |R_22| of the QR (conditioning of the fit)
};

/// A prepared image and how it was prepared.
struct Topography {
  Eigen::MatrixXd height_pct;         ///< rows x cols: 100 (h - valley) / (peak - valley), missing filled
  Eigen::MatrixXi missing;            ///< rows x cols, 1 where the raw pixel was saturated (filled)
  int missing_pixels = 0;             ///< number of ones in `missing`
  PlaneFit plane;
  double valley_counts = 0.0;         ///< low_percentile of the levelled valid heights, counts
  double peak_counts = 0.0;           ///< high_percentile, counts
  double peak_to_valley_nm = 0.0;     ///< (peak - valley) * height_nm_per_count
  double pixel_um = 0.0;              ///< scan_size_um / cols
};

/// Plane fit of `counts` (rows x cols) over the pixels where `missing` is 0 (PlaneFit).
/// Throws InputError when fewer than 3 pixels are valid or they do not span a plane (all on one
/// line or column: rank < 3), or for mismatched sizes.
PlaneFit FitPlane(const Eigen::MatrixXd& counts, const Eigen::MatrixXi& missing);

/// Percentile p (in %, [0, 100]) of `values` by linear interpolation between order statistics:
/// sorted v_0 <= ... <= v_{n-1}, position q = p/100 (n - 1), result v_floor(q) + frac(q)
/// (v_ceil(q) - v_floor(q)) (NumPy's default, Hyndman & Fan type 7). Throws InputError for an
/// empty vector or p outside [0, 100].
double Percentile(Eigen::VectorXd values, double p);

/// Prepares a raw image (rows x cols >= 2 x 2, counts): missing = (counts == saturated_count);
/// plane levelling h = counts - plane (FitPlane); valley and peak = the low and high percentiles
/// of h over the valid pixels (Percentile); height_pct = 100 (h - valley) / (peak - valley)
/// (so valid pixels lie mostly in [0, 100]; outliers beyond the percentiles go below 0 or above
/// 100 and are kept); each missing pixel takes the value of the nearest valid pixel on its own
/// line (smallest |column difference|, the left one on a tie). Throws InputError for invalid
/// options, a non-finite count, a line without any valid pixel ("a line with no valid pixel",
/// row l), a zero peak-to-valley, and the errors of FitPlane.
Topography PrepareTopography(const Eigen::MatrixXd& counts, const TopographyOptions& options);

/// Line-to-line change of an image (the floor of a method that predicts a line from the
/// previous one): over the pairs (l, j), l >= 1, with neither pixel missing, d = h(l, j) -
/// h(l - 1, j) in the unit of h.
struct LineChange {
  double rms = 0.0;       ///< sqrt(mean d^2)
  double mean_abs = 0.0;  ///< mean |d|
  int pairs = 0;          ///< number of pairs used
};

/// LineChange of `height` (rows >= 2) with `missing` of the same size (0 = valid). Throws
/// InputError for mismatched sizes, fewer than 2 rows or no valid pair.
LineChange LineToLineChange(const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing);

}  // namespace spm::sim
