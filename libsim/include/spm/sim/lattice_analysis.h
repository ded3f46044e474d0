#pragma once
// Atom-spacing statistics of STM images (Zou & Devasia 2004, Sec. IV-C, eq. (31), Table I):
// atom centres by image processing, adjacent atoms by Delaunay triangulation, then the mean,
// standard deviation and maximum deviation of the adjacent-atom spacing.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "spm/sim/errors.h"
#include "spm/sim/stm_image.h"

namespace spm::sim {

/// Options of DetectAtoms. Lengths are in Å of the desired coordinates and converted to pixels
/// per axis (pixels need not be square).
struct AtomDetectionOptions {
  /// Standard deviation of the Gaussian smoothing (cv::GaussianBlur), Å; >= 0 (0 = none).
  double blur_sigma_angstrom = 0.3;
  /// Local maxima are the pixels equal to the maximum over an elliptic neighbourhood of this
  /// radius (cv::dilate); maxima closer than it to a stronger one are dropped, Å; > 0.
  /// About half the atom spacing.
  double min_separation_angstrom = 1.2;
  /// A maximum counts when its smoothed value >= min + threshold (max - min) over the image;
  /// in [0, 1).
  double threshold = 0.5;
  /// Radius of the window of the sub-pixel centroid, Å; > 0 (about half the atom spacing).
  double centroid_radius_angstrom = 1.0;
  /// Level of the centroid weights as a fraction between the window minimum and the peak:
  /// w = max(0, I - (I_min + level (I_peak - I_min))); in [0, 1).
  double centroid_level = 0.5;
  /// Centres closer than this to the image edge are dropped (truncated atoms are biased), Å; >= 0.
  double border_margin_angstrom = 1.0;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("blur_sigma_angstrom", blur_sigma_angstrom, "angstrom", "Gaussian smoothing sigma, >= 0");
    v("min_separation_angstrom", min_separation_angstrom, "angstrom",
      "local-maximum neighbourhood radius and minimum centre separation, > 0");
    v("threshold", threshold, "", "maxima kept above min + threshold (max - min), [0, 1)");
    v("centroid_radius_angstrom", centroid_radius_angstrom, "angstrom",
      "window radius of the sub-pixel centroid, > 0");
    v("centroid_level", centroid_level, "",
      "centroid weight level between window minimum and peak, [0, 1)");
    v("border_margin_angstrom", border_margin_angstrom, "angstrom",
      "centres closer than this to the image edge are dropped, >= 0");
  }
};

/// Atom centres of an STM image, in Å of the desired coordinates (StmImage::PixelToDesired):
///  1. smoothing with cv::GaussianBlur (sigma per axis = blur_sigma / pixel size);
///  2. local maxima: pixels equal to their cv::dilate value over an elliptic kernel of radius
///     min_separation (per axis in pixels), at or above min + threshold (max - min);
///  3. non-maximum suppression: strongest first, a maximum within min_separation of a kept one
///     is dropped (plateaus give one centre);
///  4. sub-pixel centre: centroid (cv::moments) of w = max(0, I - (I_min + level (I_peak -
///     I_min))) over the elliptic window of radius centroid_radius around the maximum, I the
///     smoothed image, I_min its window minimum; re-centred on the rounded centroid up to 3 times;
///  5. centres within border_margin of the image edge are dropped.
/// Returns 2 x K (rows x, y), ordered by decreasing peak value. Throws InputError for invalid
/// options or an image that is empty or not CV_64F single-channel.
Eigen::Matrix2Xd DetectAtoms(const StmImage& image, const AtomDetectionOptions& options = {});

/// Options of AdjacentPairs and AtomSpacingStatistics.
struct LatticePairOptions {
  /// Nominal atom spacing d_a of eq. (31), Å; > 0 (HOPG: 2.46).
  double nominal_spacing_angstrom = 2.46;
  /// Delaunay edges longer than max_edge_ratio x (median edge length) are not adjacent pairs;
  /// > 1. The default 1.6 lies between the nearest (1) and the next-nearest (sqrt(3)) distance of
  /// a triangular lattice, so it removes the convex-hull edges that bridge border indentations.
  double max_edge_ratio = 1.6;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("nominal_spacing_angstrom", nominal_spacing_angstrom, "angstrom",
      "nominal atom spacing d_a of eq. (31), > 0 (HOPG 2.46)");
    v("max_edge_ratio", max_edge_ratio, "",
      "Delaunay edges longer than this x median are dropped, > 1 (1 < 1.6 < sqrt 3)");
  }
};

/// An adjacent pair of atoms (column indices into the centres) and its spacing.
struct AtomPair {
  int i = 0;                  ///< first atom (i < j)
  int j = 0;                  ///< second atom
  double distance = 0.0;      ///< |c_j - c_i|, Å
};

/// Adjacent atom pairs: the edges of the Delaunay triangulation (cv::Subdiv2D) of the centres,
/// without the edges that touch Subdiv2D's virtual outer vertices, and without edges longer
/// than max_edge_ratio x the median edge length (convex-hull bridges, gaps). For an N x M patch
/// of a perfect triangular lattice (parallelogram, or rows of N with alternating half-spacing
/// offset) this leaves the 3NM - 2N - 2M + 1 nearest-neighbour edges. Centres closer than 1e-6 Å
/// to an earlier one are treated as duplicates (their pairs are not formed). Sizes: 2 x K;
/// K < 3 gives no pairs. Returns pairs sorted by (i, j). Throws InputError for non-finite centres
/// or invalid options.
std::vector<AtomPair> AdjacentPairs(const Eigen::Matrix2Xd& centres,
                                    const LatticePairOptions& options = {});

/// Atom-spacing statistics of eq. (31) (Table I).
struct SpacingStatistics {
  double mu_d_angstrom = 0.0;        ///< mean spacing mu_d = (1/N) sum d_i, Å
  double sigma_d_angstrom = 0.0;     ///< sigma_d = sqrt(sum (d_i - mu_d)^2 / (N - 1)), Å
  double delta_max_angstrom = 0.0;   ///< delta_max = max_i |d_i - d_a|, Å
  double delta_max_ratio = 0.0;      ///< delta_max / d_a (Table I prints it in %)
  int atoms = 0;                     ///< atom centres analysed
  int pairs = 0;                     ///< adjacent pairs N
  std::vector<AtomPair> pair_list;   ///< the pairs (AdjacentPairs)
};

/// eq. (31) over the adjacent pairs (AdjacentPairs) of `centres` (2 x K, Å), d_a =
/// options.nominal_spacing_angstrom. With no pairs the statistics are NaN; with one pair sigma_d
/// is NaN. Throws as AdjacentPairs.
SpacingStatistics AtomSpacingStatistics(const Eigen::Matrix2Xd& centres,
                                        const LatticePairOptions& options = {});

/// Options of EncodePng.
struct PngOptions {
  /// Draw the atom centres (red dots) and adjacent pairs (green lines) over the image, as in
  /// Fig. 8(c) of the paper.
  bool overlay = false;
  /// Integer magnification of the written image (nearest-neighbour), >= 1, <= 16.
  int scale = 1;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("overlay", overlay, "", "draw detected centres and adjacent pairs over the image");
    v("scale", scale, "", "integer magnification of the written PNG, [1, 16]");
  }
};

/// PNG bytes (cv::imencode) of the image, grey levels linear in the current from its minimum
/// (black) to its maximum (white); with overlay, `centres` (2 x K, Å desired) and `pairs`
/// drawn on it. Returned as bytes so that the caller can write the file atomically.
/// Throws InputError for an empty image, invalid options or a pair index out of range;
/// NumericalError when the encoder fails.
std::string EncodePng(const StmImage& image, const PngOptions& options = {},
                      const Eigen::Matrix2Xd& centres = Eigen::Matrix2Xd(2, 0),
                      const std::vector<AtomPair>& pairs = {});

}  // namespace spm::sim
