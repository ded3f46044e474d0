#pragma once
// Simulated AFM images from a measured fast-axis (x) trajectory (Aridogan, Shan & Leang, ASME
// JDSMC 2009, Section 5.1, Fig. 14): a reference topography (here a synthetic calibration
// grating instead of the paper's measured 512 x 512 image) is sampled where the tip actually was
// while the image is plotted where the reference said it should be, one scan line per period of
// the triangle scan, the slow axis (y) stepping one line per period from the top down. The
// sampling is the bilinear interpolation of the reference raster (MATLAB interp2 in the paper,
// OpenCV cv::remap here). Distortion of an image against the ideal one (x = x_ref): RMS height
// difference and SSIM (Wang et al. 2004).
//
// Units: positions um, heights nm. Images are CV_64FC1 with row 0 at the top (largest y, the
// first scan line) and column 0 at the left (smallest x).
#include <Eigen/Dense>
#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "spm/sim/enum_names.h"
#include "spm/sim/errors.h"

namespace spm::sim {

/// A square-pit calibration grating (the 2D pit arrays of TGQ1/TGX-type samples, here with the
/// 10 um pitch of the large-range gratings used on 50-100 um scanners): on a flat plateau at
/// height 0, square pits of side w and depth D on a square lattice of pitch p, one pit centred
/// at c = pit_center_um:
///   h(x, y) = -D  when  frac((x - c_x)/p + w/(2p)) < w/p  and  frac((y - c_y)/p + w/(2p)) < w/p,
///   h(x, y) =  0  otherwise   (frac(u) = u - floor(u); nm),
/// rasterised on `pixels` x `pixels` pixels over the square of side `size_um` centred at
/// `center_um` by point sampling at the pixel centres (sharp walls; no anti-aliasing). The
/// defaults (512 px over 51.2 um, 0.1 um per pixel, pits centred on x = y = 0, +-10, +-20 um)
/// cover the +-25 um scan of the paper with 0.6 um margin for overshoot; the paper's reference
/// is a 512 x 512 AFM image of an (unnamed) calibration sample taken at 1 Hz.
struct GratingOptions {
  /// Raster side, pixels; [16, 8192] (the paper's reference image: 512).
  int pixels = 512;
  /// Side of the square reference area, um; > 0.
  double size_um = 51.2;
  /// Centre (x, y) of the reference area, um; finite.
  std::array<double, 2> center_um = {0.0, 0.0};
  /// Pitch p of the pit lattice, um; > 0.
  double period_um = 10.0;
  /// Side w of a square pit, um; 0 < w < p.
  double pit_width_um = 5.0;
  /// Pit depth D, nm; > 0.
  double depth_nm = 200.0;
  /// Centre (x, y) of one pit (fixes the lattice), um; finite.
  std::array<double, 2> pit_center_um = {0.0, 0.0};

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("pixels", pixels, "", "reference raster side, [16, 8192] (paper: 512)");
    v("size_um", size_um, "um", "side of the square reference area, > 0");
    v("center_um", center_um, "um", "centre (x, y) of the reference area");
    v("period_um", period_um, "um", "pitch of the square pit lattice, > 0");
    v("pit_width_um", pit_width_um, "um", "side of a square pit, (0, period_um)");
    v("depth_nm", depth_nm, "nm", "pit depth below the plateau, > 0");
    v("pit_center_um", pit_center_um, "um", "centre (x, y) of one pit");
  }
};

/// The rasterised reference topography.
struct Grating {
  cv::Mat height_nm;     ///< CV_64FC1, pixels x pixels; row 0 at the top (largest y)
  double x_min_um = 0;   ///< x of the left raster edge (pixel column c has centre x_min + (c + 0.5) pitch)
  double y_max_um = 0;   ///< y of the top raster edge (pixel row r has centre y_max - (r + 0.5) pitch)
  double pixel_um = 0;   ///< pixel pitch = size_um / pixels
};

/// Analytic height h(x, y) of the grating (formula of GratingOptions), nm, at (x, y) in um.
/// Throws InputError for invalid options or a non-finite position.
double GratingHeight(const GratingOptions& options, double x_um, double y_um);

/// The grating rasterised at the pixel centres (GratingOptions). Throws InputError for invalid
/// options.
Grating MakeGrating(const GratingOptions& options = {});

/// What the two images of an AFM scan are (AfmScanOptions::passes).
enum class AfmScanPasses { kTraceRetrace, kFrames };
/// The TOML spelling of each AfmScanPasses (results.json and messages use the same).
constexpr std::array<EnumName<AfmScanPasses>, 2> EnumNames(AfmScanPasses) {
  return {{{AfmScanPasses::kTraceRetrace, "trace_retrace"}, {AfmScanPasses::kFrames, "frames"}}};
}

/// Options of the simulated scan (MakeScanLayout).
struct AfmScanOptions {
  /// Fast-axis triangle scan rate f, Hz; > 0. The period 1/(f T_s) must be a whole number of
  /// samples (to 1e-6) of at least 8.
  double scan_hz = 25.0;
  /// Scan lines (image rows), one per period; [11, 4096] (paper: 200).
  int lines = 200;
  /// Pixels per line (image columns); [11, 4096] (paper: 200).
  int pixels = 200;
  /// What the two images (passes) are: "trace_retrace" = pass 1 the trace (x_ref rising) and
  /// pass 2 the retrace (x_ref falling) stroke of the same periods 0..lines-1; "frames" = the
  /// trace strokes of periods 0..lines-1 (pass 1) and lines..2 lines-1 (pass 2, the next frame,
  /// the reading of "second pass" in the paper's text).
  AfmScanPasses passes = AfmScanPasses::kTraceRetrace;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("scan_hz", scan_hz, "Hz", "fast-axis triangle scan rate; period a whole number of samples");
    v("lines", lines, "", "scan lines = image rows, one per period, [11, 4096]");
    v("pixels", pixels, "", "pixels per line = image columns, [11, 4096]");
    v("passes", passes, "", "trace_retrace (trace and retrace of the same periods) or frames (two frames of trace lines)");
  }
};

/// Where pixel (line l, column j) of one pass is taken in time: at the instant the reference
/// x_ref crosses the pixel's position x_j in the pass's stroke direction, between samples k0 and
/// k1 with fraction f, x(t) = (1 - f) x[k0] + f x[k1].
struct PassLayout {
  Eigen::MatrixXi k0;   ///< lines x pixels, sample index before the crossing
  Eigen::MatrixXi k1;   ///< lines x pixels, sample index after it
  Eigen::MatrixXd f;    ///< lines x pixels, fraction in [0, 1)
  std::vector<int> last_stroke;  ///< samples of the stroke of the last line (steady-state error)
};

/// The scan geometry shared by every controller of one trajectory file.
struct ScanLayout {
  int period_samples = 0;    ///< N = 1 / (f T_s)
  int samples_used = 0;      ///< samples of the periods imaged (lines N or 2 lines N)
  double x_min_um = 0;       ///< left image edge = min x_ref over period 0
  double x_max_um = 0;       ///< right image edge = max x_ref over period 0
  double y_min_um = 0;       ///< bottom image edge (= x_min_um: square scan area)
  double y_max_um = 0;       ///< top image edge (= x_max_um)
  std::array<PassLayout, 2> passes;

  double PixelWidth() const { return (x_max_um - x_min_um) / static_cast<double>(passes[0].f.cols()); }
  double LineHeight() const { return (y_max_um - y_min_um) / static_cast<double>(passes[0].f.rows()); }
  /// Position of pixel centre (col, row): x_j = x_min + (j + 0.5) PixelWidth(),
  /// y_l = y_max - (l + 0.5) LineHeight() (line 0 at the top, where the scan starts).
  double PixelX(int col) const { return x_min_um + (col + 0.5) * PixelWidth(); }
  double LineY(int row) const { return y_max_um - (row + 0.5) * LineHeight(); }
};

/// The scan layout of a triangle reference x_ref (length n, um) sampled every sample_time_s:
/// period N = 1/(scan_hz T_s); line l uses period w = l (pass 2 of "frames": w = lines + l),
/// samples wN .. wN + N - 1 taken circularly (the successor of the last sample is the first, so
/// a period that does not start at a turnaround still holds one whole trace and one whole
/// retrace stroke: the reference is periodic and in steady state so is the response). The image
/// spans x in [min x_ref, max x_ref] of period 0 (and the same in y). For pixel j at
/// x_j = x_min + (j + 0.5)(x_max - x_min)/pixels, the crossing is the segment (k0, k1) of the
/// stroke (rising for trace, falling for retrace) with x_ref[k0] <= x_j < x_ref[k1] (rising) or
/// x_ref[k1] < x_j <= x_ref[k0] (falling), f = (x_j - x_ref[k0]) / (x_ref[k1] - x_ref[k0]): the
/// pass is resampled onto `pixels` equally spaced reference positions, which for a triangle are
/// equally spaced in time. Throws InputError for invalid options, non-finite samples, a period
/// that is not a whole number of samples, n < lines N (2 lines N for "frames") ("too few rows
/// for the requested lines"), x_ref not N-periodic (to 1e-4 of its range) over the periods used,
/// a zero range, or a pixel position crossed more than once by one stroke (not a triangle).
ScanLayout MakeScanLayout(const Eigen::VectorXd& x_ref_um, double sample_time_s, const AfmScanOptions& options);

/// One simulated image.
struct AfmImage {
  cv::Mat height_nm;        ///< CV_64FC1, lines x pixels
  int outside_pixels = 0;   ///< pixels sampled outside the grating raster (border value replicated)
  double max_error_um = 0;  ///< max |x - x_ref| over the stroke of the last line (steady state)
};

/// Image of pass `pass` (1 or 2) from the measured x trajectory x_um (same length as the x_ref
/// the layout was made from): pixel (l, j) = bilinear interpolation of the grating raster at
/// (x(t_lj), y_l), x(t_lj) = (1 - f) x[k0] + f x[k1] (PassLayout), by cv::remap with
/// INTER_LINEAR and BORDER_REPLICATE. Note: OpenCV's bilinear remap rounds sub-pixel positions
/// to 1/32 of a raster pixel (INTER_BITS = 5), 3 nm at the default 0.1 um pitch, where interp2
/// is exact; positions on pixel centres and inside flat areas are sampled exactly. The ideal
/// image is this with x_um = x_ref_um. Throws InputError for pass not 1 or 2, sizes that do not
/// match the layout, non-finite samples or an empty grating.
AfmImage SimulateAfmImage(const Grating& grating, const ScanLayout& layout, int pass,
                          const Eigen::VectorXd& x_ref_um, const Eigen::VectorXd& x_um);

/// Mean structural similarity (Wang, Bovik, Sheikh & Simoncelli, "Image quality assessment: from
/// error visibility to structural similarity", IEEE Trans. Image Process. 13(4), 2004, eq. (13)
/// and Sec. III-C): with local weighted statistics over an 11 x 11 Gaussian window w
/// (sigma 1.5, sum 1; cv::GaussianBlur),
///   mu_a = w * a,  sigma_a^2 = w * a^2 - mu_a^2,  sigma_ab = w * (a b) - mu_a mu_b,
///   SSIM = ((2 mu_a mu_b + C1)(2 sigma_ab + C2)) / ((mu_a^2 + mu_b^2 + C1)(sigma_a^2 + sigma_b^2 + C2)),
///   C1 = (K1 L)^2, C2 = (K2 L)^2, K1 = 0.01, K2 = 0.03, L = data_range,
/// averaged over the windows that lie wholly inside the image (the "valid" region of the
/// authors' ssim_index.m: rows and columns 5 .. size - 6). a, b: CV_64FC1 of equal size, at least
/// 11 x 11. Returns 1 for identical images. Throws InputError for other types or sizes,
/// non-finite pixels or data_range <= 0.
double Ssim(const cv::Mat& a, const cv::Mat& b, double data_range);

/// Distortion of an image against the ideal one.
struct ImageDistortion {
  double rms_nm = 0;  ///< sqrt(mean (image - ideal)^2), nm
  double ssim = 1;    ///< Ssim(ideal, image, L) with L = max(ideal) - min(ideal)
};

/// RMS difference and SSIM of `image` against `ideal` (CV_64FC1, equal size >= 11 x 11, heights
/// in nm). Throws InputError as Ssim, or for an ideal image of zero range.
ImageDistortion CompareImages(const cv::Mat& ideal, const cv::Mat& image);

}  // namespace spm::sim
