#include "spm/sim/afm_image.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace spm::sim {

namespace {

// SSIM constants and window of Wang et al. (2004), Sec. III-C.
constexpr double kSsimK1 = 0.01;
constexpr double kSsimK2 = 0.03;
constexpr int kSsimWindow = 11;
constexpr double kSsimSigma = 1.5;
// A period must be a whole number of samples to this relative tolerance.
constexpr double kWholePeriodTol = 1e-6;
// x_ref must repeat from period to period to this fraction of its range (5 nm on a 50 um scan,
// far below an image pixel; a wrong scan rate misses it by a large fraction).
constexpr double kPeriodicTol = 1e-4;

void RequireFinite(const Eigen::VectorXd& v, const std::string& name) {
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (!std::isfinite(v(k))) throw InputError("non-finite sample", fmt::format("{}[{}]", name, k), ErrorValue(v(k)));
  }
}

void RequireImage(const cv::Mat& m, const std::string& where) {
  Require(!m.empty() && m.type() == CV_64FC1, where, m.type(), "non-empty image of type CV_64FC1");
  Require(m.rows >= kSsimWindow && m.cols >= kSsimWindow, where, fmt::format("{}x{}", m.rows, m.cols),
          "image at least 11 x 11");
  Require(cv::checkRange(m), where, "NaN or Inf", "finite pixels");
}

// frac(u) < width, the 1D pit indicator of GratingOptions (u in pitches, centred on a pit).
bool InPit(double u, double half_width) {
  const double s = u + half_width;
  return s - std::floor(s) < 2.0 * half_width;
}

// h(x, y) of GratingOptions for validated options.
double HeightAt(const GratingOptions& o, double x_um, double y_um) {
  const double half = 0.5 * o.pit_width_um / o.period_um;
  const bool pit = InPit((x_um - o.pit_center_um[0]) / o.period_um, half) &&
                   InPit((y_um - o.pit_center_um[1]) / o.period_um, half);
  return pit ? -o.depth_nm : 0.0;
}

}  // namespace

void GratingOptions::Validate() const {
  Require(pixels >= 16 && pixels <= 8192, "GratingOptions::pixels", pixels, "16 <= pixels <= 8192");
  Require(std::isfinite(size_um) && size_um > 0.0, "GratingOptions::size_um", size_um, "size_um > 0");
  Require(std::isfinite(center_um[0]) && std::isfinite(center_um[1]), "GratingOptions::center_um",
          std::isfinite(center_um[0]) ? center_um[1] : center_um[0], "center_um finite");
  Require(std::isfinite(period_um) && period_um > 0.0, "GratingOptions::period_um", period_um, "period_um > 0");
  Require(std::isfinite(pit_width_um) && pit_width_um > 0.0 && pit_width_um < period_um,
          "GratingOptions::pit_width_um", pit_width_um, "0 < pit_width_um < period_um");
  Require(std::isfinite(depth_nm) && depth_nm > 0.0, "GratingOptions::depth_nm", depth_nm, "depth_nm > 0");
  Require(std::isfinite(pit_center_um[0]) && std::isfinite(pit_center_um[1]), "GratingOptions::pit_center_um",
          std::isfinite(pit_center_um[0]) ? pit_center_um[1] : pit_center_um[0], "pit_center_um finite");
}

double GratingHeight(const GratingOptions& o, double x_um, double y_um) {
  o.Validate();
  Require(std::isfinite(x_um) && std::isfinite(y_um), "GratingHeight position", std::isfinite(x_um) ? y_um : x_um,
          "finite position");
  return HeightAt(o, x_um, y_um);
}

Grating MakeGrating(const GratingOptions& o) {
  o.Validate();
  Grating g;
  g.pixel_um = o.size_um / o.pixels;
  g.x_min_um = o.center_um[0] - 0.5 * o.size_um;
  g.y_max_um = o.center_um[1] + 0.5 * o.size_um;
  g.height_nm = cv::Mat(o.pixels, o.pixels, CV_64FC1);
  for (int r = 0; r < o.pixels; ++r) {
    const double y = g.y_max_um - (r + 0.5) * g.pixel_um;
    for (int c = 0; c < o.pixels; ++c) {
      g.height_nm.at<double>(r, c) = HeightAt(o, g.x_min_um + (c + 0.5) * g.pixel_um, y);
    }
  }
  return g;
}

void AfmScanOptions::Validate() const {
  Require(std::isfinite(scan_hz) && scan_hz > 0.0, "AfmScanOptions::scan_hz", scan_hz, "scan_hz > 0");
  Require(lines >= kSsimWindow && lines <= 4096, "AfmScanOptions::lines", lines, "11 <= lines <= 4096");
  Require(pixels >= kSsimWindow && pixels <= 4096, "AfmScanOptions::pixels", pixels, "11 <= pixels <= 4096");
}

ScanLayout MakeScanLayout(const Eigen::VectorXd& x_ref, double sample_time_s, const AfmScanOptions& o) {
  o.Validate();
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "MakeScanLayout sample_time_s", sample_time_s,
          "sample_time_s > 0");
  RequireFinite(x_ref, "x_ref_um");
  const double period = 1.0 / (o.scan_hz * sample_time_s);
  const long n_period = std::lround(period);
  Require(std::abs(period - static_cast<double>(n_period)) <= kWholePeriodTol * period && n_period >= 8,
          "AfmScanOptions::scan_hz", o.scan_hz,
          fmt::format("1 / (scan_hz sample_time_s) a whole number >= 8 of samples (sample_time_s {} s: period {} samples)",
                      ErrorValue(sample_time_s), ErrorValue(period)));
  const int N = static_cast<int>(n_period);
  const bool frames = o.passes == AfmScanPasses::kFrames;
  const long needed = static_cast<long>(frames ? 2 : 1) * o.lines * N;
  if (x_ref.size() < needed) {
    throw InputError(fmt::format("too few rows for the requested lines: need {} x {} = {} samples ({} periods of {})",
                                 frames ? 2 * o.lines : o.lines, N, needed, frames ? 2 * o.lines : o.lines, N),
                     "x_ref_um", ErrorValue(x_ref.size()));
  }

  ScanLayout L;
  L.period_samples = N;
  L.samples_used = static_cast<int>(needed);
  const Eigen::VectorXd first = x_ref.head(N);
  L.x_min_um = first.minCoeff();
  L.x_max_um = first.maxCoeff();
  const double range = L.x_max_um - L.x_min_um;
  Require(range > 0.0, "x_ref_um period 0", range, "x_ref range > 0");
  for (long k = N; k < needed; ++k) {
    if (std::abs(x_ref(k) - x_ref(k % N)) > kPeriodicTol * range) {
      throw InputError(fmt::format("Violated constraint: x_ref periodic with the scan period ({} samples)", N),
                       fmt::format("x_ref_um[{}]", k), ErrorValue(x_ref(k)));
    }
  }
  L.y_min_um = L.x_min_um;
  L.y_max_um = L.x_max_um;
  const double dx = range / o.pixels;

  // The crossings are found by hand: OpenCV has no inverse of a 1D piecewise-linear function;
  // the 2D sampling itself is cv::remap (SimulateAfmImage).
  for (int p = 0; p < 2; ++p) {
    PassLayout& P = L.passes[p];
    P.k0.resize(o.lines, o.pixels);
    P.k1.resize(o.lines, o.pixels);
    P.f.resize(o.lines, o.pixels);
    const double dir = (frames || p == 0) ? 1.0 : -1.0;  // +1 trace (rising), -1 retrace (falling)
    Eigen::MatrixXi found = Eigen::MatrixXi::Zero(o.lines, o.pixels);
    for (int l = 0; l < o.lines; ++l) {
      const long start = static_cast<long>(frames && p == 1 ? o.lines + l : l) * N;
      for (int i = 0; i < N; ++i) {
        const long ka = start + i, kb = start + (i + 1) % N;
        const double a = x_ref(ka), b = x_ref(kb);
        if (dir * (b - a) <= 0.0) continue;
        if (l + 1 == o.lines) P.last_stroke.push_back(static_cast<int>(ka));
        // Candidate pixels whose centre lies in [min(a, b), max(a, b)], then the exact test.
        const double lo = std::min(a, b), hi = std::max(a, b);
        const int j0 = std::max(0, static_cast<int>(std::floor((lo - L.x_min_um) / dx - 0.5)) - 1);
        const int j1 = std::min(o.pixels - 1, static_cast<int>(std::ceil((hi - L.x_min_um) / dx - 0.5)) + 1);
        for (int j = j0; j <= j1; ++j) {
          const double xj = L.PixelX(j);
          const bool hit = dir > 0 ? (a <= xj && xj < b) : (b < xj && xj <= a);
          if (!hit) continue;
          if (++found(l, j) > 1) {
            throw InputError("Violated constraint: one crossing of each pixel position per stroke (a triangle scan)",
                             fmt::format("x_ref_um, period {} {}", start / N, dir > 0 ? "trace" : "retrace"),
                             ErrorValue(xj));
          }
          P.k0(l, j) = static_cast<int>(ka);
          P.k1(l, j) = static_cast<int>(kb);
          P.f(l, j) = (xj - a) / (b - a);
        }
      }
    }
    // A periodic sequence with min x_min and max x_max crosses every level strictly between
    // them upwards and downwards; pixel centres lie at least half a pixel (>= 1.2e-4 of the
    // range) inside, beyond the periodicity tolerance, so a miss means an inconsistent input.
    for (int l = 0; l < o.lines; ++l) {
      for (int j = 0; j < o.pixels; ++j) {
        if (found(l, j) == 0) {
          throw InputError("Violated constraint: one crossing of each pixel position per stroke (a triangle scan)",
                           fmt::format("x_ref_um, line {} {}", l, dir > 0 ? "trace" : "retrace"),
                           ErrorValue(L.PixelX(j)));
        }
      }
    }
  }
  return L;
}

AfmImage SimulateAfmImage(const Grating& g, const ScanLayout& L, int pass, const Eigen::VectorXd& x_ref,
                          const Eigen::VectorXd& x) {
  Require(pass == 1 || pass == 2, "SimulateAfmImage pass", pass, "pass 1 or 2");
  Require(!g.height_nm.empty() && g.height_nm.type() == CV_64FC1 && g.pixel_um > 0.0, "SimulateAfmImage grating",
          g.pixel_um, "a grating raster (MakeGrating)");
  Require(x.size() == x_ref.size() && x.size() >= L.samples_used, "SimulateAfmImage x_um", x.size(),
          fmt::format("x_um and x_ref_um of equal length >= {} (the layout's)", L.samples_used));
  RequireFinite(x, "x_um");
  RequireFinite(x_ref, "x_ref_um");
  const PassLayout& P = L.passes[pass - 1];
  const int rows = static_cast<int>(P.f.rows()), cols = static_cast<int>(P.f.cols());
  // cv::remap takes the raster coordinates (pixel centres at integers) of every output pixel.
  cv::Mat map_x(rows, cols, CV_32FC1), map_y(rows, cols, CV_32FC1);
  const double last_col = g.height_nm.cols - 1.0, last_row = g.height_nm.rows - 1.0;
  AfmImage img;
  for (int l = 0; l < rows; ++l) {
    const double row = (g.y_max_um - L.LineY(l)) / g.pixel_um - 0.5;
    for (int j = 0; j < cols; ++j) {
      const double f = P.f(l, j);
      const double xt = (1.0 - f) * x(P.k0(l, j)) + f * x(P.k1(l, j));
      const double col = (xt - g.x_min_um) / g.pixel_um - 0.5;
      if (col < 0.0 || col > last_col || row < 0.0 || row > last_row) ++img.outside_pixels;
      map_x.at<float>(l, j) = static_cast<float>(col);
      map_y.at<float>(l, j) = static_cast<float>(row);
    }
  }
  cv::remap(g.height_nm, img.height_nm, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  for (int k : P.last_stroke) img.max_error_um = std::max(img.max_error_um, std::abs(x(k) - x_ref(k)));
  return img;
}

// Written out with GaussianBlur rather than cv::quality::QualitySSIM (opencv_contrib, not a
// project dependency): that one fixes the constants to an 8-bit range (L = 255) and averages the
// map over the whole image, border windows included. Its map equals this one on the valid region
// (checked to 1e-15 with L = 255 on random data).
double Ssim(const cv::Mat& a, const cv::Mat& b, double data_range) {
  RequireImage(a, "Ssim a");
  RequireImage(b, "Ssim b");
  Require(a.size() == b.size(), "Ssim b", fmt::format("{}x{} vs {}x{}", b.rows, b.cols, a.rows, a.cols),
          "images of equal size");
  Require(std::isfinite(data_range) && data_range > 0.0, "Ssim data_range", data_range, "data_range > 0");
  const double c1 = (kSsimK1 * data_range) * (kSsimK1 * data_range);
  const double c2 = (kSsimK2 * data_range) * (kSsimK2 * data_range);
  const cv::Size win(kSsimWindow, kSsimWindow);
  auto blur = [&](const cv::Mat& m) {
    cv::Mat out;
    cv::GaussianBlur(m, out, win, kSsimSigma, kSsimSigma, cv::BORDER_REPLICATE);
    return out;
  };
  const cv::Mat mu_a = blur(a), mu_b = blur(b);
  const cv::Mat mu_aa = mu_a.mul(mu_a), mu_bb = mu_b.mul(mu_b), mu_ab = mu_a.mul(mu_b);
  const cv::Mat s_aa = blur(a.mul(a)) - mu_aa;
  const cv::Mat s_bb = blur(b.mul(b)) - mu_bb;
  const cv::Mat s_ab = blur(a.mul(b)) - mu_ab;
  const cv::Mat num = (2.0 * mu_ab + c1).mul(2.0 * s_ab + c2);
  const cv::Mat den = (mu_aa + mu_bb + c1).mul(s_aa + s_bb + c2);
  cv::Mat map;
  cv::divide(num, den, map);
  // The border windows reach outside the image (whatever the blur's border rule), so only the
  // windows wholly inside count, as in the reference implementation.
  const int h = kSsimWindow / 2;
  return cv::mean(map(cv::Rect(h, h, a.cols - 2 * h, a.rows - 2 * h)))[0];
}

ImageDistortion CompareImages(const cv::Mat& ideal, const cv::Mat& image) {
  RequireImage(ideal, "CompareImages ideal");
  RequireImage(image, "CompareImages image");
  Require(ideal.size() == image.size(), "CompareImages image",
          fmt::format("{}x{} vs {}x{}", image.rows, image.cols, ideal.rows, ideal.cols), "images of equal size");
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(ideal, &lo, &hi);
  Require(hi > lo, "CompareImages ideal", hi - lo, "ideal image of nonzero range");
  ImageDistortion d;
  d.rms_nm = cv::norm(image, ideal, cv::NORM_L2) / std::sqrt(static_cast<double>(ideal.total()));
  d.ssim = Ssim(ideal, image, hi - lo);
  return d;
}

}  // namespace spm::sim
