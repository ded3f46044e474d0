#include "spm/sim/lattice_analysis.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace spm::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void RequireImage(const StmImage& image, const std::string& where) {
  Require(!image.current.empty(), where, 0, "non-empty image");
  Require(image.current.type() == CV_64FC1, where, image.current.type(), "image of type CV_64FC1");
  Require(std::isfinite(image.x_min) && std::isfinite(image.x_max) && image.x_max > image.x_min,
          where + " x range", image.x_max - image.x_min, "x_min < x_max");
  Require(std::isfinite(image.y_min) && std::isfinite(image.y_max) && image.y_max > image.y_min,
          where + " y range", image.y_max - image.y_min, "y_min < y_max");
}

// Elliptic neighbourhood of radius `radius_angstrom` in pixels of size px x py.
cv::Mat EllipseKernel(double radius_angstrom, double px, double py) {
  const int rx = std::max(1, static_cast<int>(std::ceil(radius_angstrom / px - 1e-9)));
  const int ry = std::max(1, static_cast<int>(std::ceil(radius_angstrom / py - 1e-9)));
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * rx + 1, 2 * ry + 1));
}

// Sub-pixel centroid of the peak near pixel (c, r) of `smooth` (see DetectAtoms, step 4).
Eigen::Vector2d PeakCentroid(const cv::Mat& smooth, int c, int r, double rx, double ry, double level) {
  Eigen::Vector2d centre(c, r);
  int cc = c, rr = r;
  for (int iter = 0; iter < 3; ++iter) {
    const int wx = static_cast<int>(std::floor(rx)), wy = static_cast<int>(std::floor(ry));
    const int c0 = std::max(0, cc - wx), c1 = std::min(smooth.cols - 1, cc + wx);
    const int r0 = std::max(0, rr - wy), r1 = std::min(smooth.rows - 1, rr + wy);
    cv::Mat in_window = cv::Mat::zeros(r1 - r0 + 1, c1 - c0 + 1, CV_8U);
    double lo = 1e300, hi = -1e300;
    for (int y = r0; y <= r1; ++y) {
      for (int x = c0; x <= c1; ++x) {
        const double ex = (x - cc) / rx, ey = (y - rr) / ry;
        if (ex * ex + ey * ey > 1.0 + 1e-12) continue;
        in_window.at<uchar>(y - r0, x - c0) = 1;
        const double v = smooth.at<double>(y, x);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    const double cut = lo + level * (hi - lo);
    cv::Mat w = cv::Mat::zeros(in_window.size(), CV_64F);
    for (int y = r0; y <= r1; ++y) {
      for (int x = c0; x <= c1; ++x) {
        if (!in_window.at<uchar>(y - r0, x - c0)) continue;
        w.at<double>(y - r0, x - c0) = std::max(0.0, smooth.at<double>(y, x) - cut);
      }
    }
    const cv::Moments m = cv::moments(w, false);
    if (!(m.m00 > 0.0)) break;  // flat window: keep the pixel centre
    centre << c0 + m.m10 / m.m00, r0 + m.m01 / m.m00;
    const int nc = static_cast<int>(std::lround(centre(0))), nr = static_cast<int>(std::lround(centre(1)));
    if (nc == cc && nr == rr) break;
    cc = nc;
    rr = nr;
  }
  return centre;
}

}  // namespace

void AtomDetectionOptions::Validate() const {
  Require(std::isfinite(blur_sigma_angstrom) && blur_sigma_angstrom >= 0.0,
          "AtomDetectionOptions::blur_sigma_angstrom", blur_sigma_angstrom, "blur_sigma_angstrom >= 0");
  Require(std::isfinite(min_separation_angstrom) && min_separation_angstrom > 0.0,
          "AtomDetectionOptions::min_separation_angstrom", min_separation_angstrom,
          "min_separation_angstrom > 0");
  Require(threshold >= 0.0 && threshold < 1.0, "AtomDetectionOptions::threshold", threshold,
          "0 <= threshold < 1");
  Require(std::isfinite(centroid_radius_angstrom) && centroid_radius_angstrom > 0.0,
          "AtomDetectionOptions::centroid_radius_angstrom", centroid_radius_angstrom,
          "centroid_radius_angstrom > 0");
  Require(centroid_level >= 0.0 && centroid_level < 1.0, "AtomDetectionOptions::centroid_level",
          centroid_level, "0 <= centroid_level < 1");
  Require(std::isfinite(border_margin_angstrom) && border_margin_angstrom >= 0.0,
          "AtomDetectionOptions::border_margin_angstrom", border_margin_angstrom,
          "border_margin_angstrom >= 0");
}

void LatticePairOptions::Validate() const {
  Require(std::isfinite(nominal_spacing_angstrom) && nominal_spacing_angstrom > 0.0,
          "LatticePairOptions::nominal_spacing_angstrom", nominal_spacing_angstrom,
          "nominal_spacing_angstrom > 0");
  Require(std::isfinite(max_edge_ratio) && max_edge_ratio > 1.0, "LatticePairOptions::max_edge_ratio",
          max_edge_ratio, "max_edge_ratio > 1");
}

void PngOptions::Validate() const {
  Require(scale >= 1 && scale <= 16, "PngOptions::scale", scale, "1 <= scale <= 16");
}

Eigen::Matrix2Xd DetectAtoms(const StmImage& image, const AtomDetectionOptions& options) {
  options.Validate();
  RequireImage(image, "DetectAtoms image");
  const double px = image.PixelWidth(), py = image.PixelHeight();

  cv::Mat smooth;
  if (options.blur_sigma_angstrom > 0.0) {
    const double sx = options.blur_sigma_angstrom / px, sy = options.blur_sigma_angstrom / py;
    // Kernel half-width 4 sigma (odd size), reflected border.
    const int kx = 2 * static_cast<int>(std::ceil(4.0 * sx)) + 1;
    const int ky = 2 * static_cast<int>(std::ceil(4.0 * sy)) + 1;
    cv::GaussianBlur(image.current, smooth, cv::Size(kx, ky), sx, sy, cv::BORDER_REFLECT101);
  } else {
    smooth = image.current.clone();
  }
  double vmin = 0.0, vmax = 0.0;
  cv::minMaxLoc(smooth, &vmin, &vmax);
  if (!(vmax > vmin)) return Eigen::Matrix2Xd(2, 0);  // flat image: no atoms
  const double level = vmin + options.threshold * (vmax - vmin);

  cv::Mat dilated;
  cv::dilate(smooth, dilated, EllipseKernel(options.min_separation_angstrom, px, py));
  struct Peak { double value; int c, r; };
  std::vector<Peak> peaks;
  for (int r = 0; r < smooth.rows; ++r) {
    for (int c = 0; c < smooth.cols; ++c) {
      const double v = smooth.at<double>(r, c);
      if (v >= level && v >= dilated.at<double>(r, c)) peaks.push_back({v, c, r});
    }
  }
  // Strongest first; ties by position so that the order is deterministic.
  std::stable_sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.value > b.value; });

  const double rx = options.centroid_radius_angstrom / px, ry = options.centroid_radius_angstrom / py;
  const double sep2 = options.min_separation_angstrom * options.min_separation_angstrom;
  std::vector<Eigen::Vector2d> kept_peak_pos, centres;
  for (const auto& p : peaks) {
    const Eigen::Vector2d pos = image.PixelToDesired(p.c, p.r);
    bool suppressed = false;
    for (const auto& q : kept_peak_pos) {
      if ((q - pos).squaredNorm() < sep2) { suppressed = true; break; }
    }
    if (suppressed) continue;
    kept_peak_pos.push_back(pos);
    const Eigen::Vector2d sub = PeakCentroid(smooth, p.c, p.r, std::max(rx, 1.0), std::max(ry, 1.0),
                                             options.centroid_level);
    const Eigen::Vector2d xy = image.PixelToDesired(sub(0), sub(1));
    const double m = options.border_margin_angstrom;
    if (xy(0) < image.x_min + m || xy(0) > image.x_max - m || xy(1) < image.y_min + m ||
        xy(1) > image.y_max - m) {
      continue;
    }
    centres.push_back(xy);
  }
  Eigen::Matrix2Xd out(2, static_cast<Eigen::Index>(centres.size()));
  for (size_t k = 0; k < centres.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = centres[k];
  return out;
}

std::vector<AtomPair> AdjacentPairs(const Eigen::Matrix2Xd& centres, const LatticePairOptions& options) {
  options.Validate();
  const Eigen::Index k = centres.cols();
  for (Eigen::Index i = 0; i < k; ++i) {
    if (!centres.col(i).allFinite()) {
      throw InputError("non-finite atom centre", fmt::format("AdjacentPairs centres column {}", i),
                       ErrorValue(centres(0, i) + centres(1, i)));
    }
  }
  if (k < 3) return {};
  const Eigen::Vector2d lo = centres.rowwise().minCoeff(), hi = centres.rowwise().maxCoeff();
  const Eigen::Vector2d extent = hi - lo;
  Require(extent.maxCoeff() < 1e7, "AdjacentPairs centres extent", extent.maxCoeff(),
          "extent < 1e7 (Subdiv2D works in single precision on an integer rectangle)");
  // Subdiv2D works in float on an integer rectangle: shift the centres to the origin.
  cv::Subdiv2D subdiv(cv::Rect(-1, -1, static_cast<int>(std::ceil(extent(0))) + 3,
                               static_cast<int>(std::ceil(extent(1))) + 3));
  std::vector<int> index_of_vertex;  // Subdiv2D vertex id -> centre index (-1: virtual/duplicate)
  for (Eigen::Index i = 0; i < k; ++i) {
    const cv::Point2f p(static_cast<float>(centres(0, i) - lo(0)), static_cast<float>(centres(1, i) - lo(1)));
    const int id = subdiv.insert(p);
    if (id >= static_cast<int>(index_of_vertex.size())) index_of_vertex.resize(static_cast<size_t>(id) + 1, -1);
    if (index_of_vertex[static_cast<size_t>(id)] < 0) index_of_vertex[static_cast<size_t>(id)] = static_cast<int>(i);
  }
  // Edges around each real vertex; the virtual outer vertices (ids 1-3) map to -1.
  std::vector<AtomPair> edges;
  for (size_t id = 0; id < index_of_vertex.size(); ++id) {
    const int i = index_of_vertex[id];
    if (i < 0) continue;
    int first = 0;
    subdiv.getVertex(static_cast<int>(id), &first);
    if (first <= 0) continue;
    int e = first;
    do {
      const int dst_id = subdiv.edgeDst(e);
      const int j = dst_id >= 0 && dst_id < static_cast<int>(index_of_vertex.size())
                        ? index_of_vertex[static_cast<size_t>(dst_id)] : -1;
      if (j > i) edges.push_back({i, j, (centres.col(j) - centres.col(i)).norm()});
      e = subdiv.getEdge(e, cv::Subdiv2D::NEXT_AROUND_ORG);
    } while (e != first);
  }
  if (edges.empty()) return {};
  std::vector<double> lengths(edges.size());
  for (size_t m = 0; m < edges.size(); ++m) lengths[m] = edges[m].distance;
  const size_t mid = lengths.size() / 2;
  std::nth_element(lengths.begin(), lengths.begin() + static_cast<long>(mid), lengths.end());
  double median = lengths[mid];
  if (lengths.size() % 2 == 0) {
    median = 0.5 * (median + *std::max_element(lengths.begin(), lengths.begin() + static_cast<long>(mid)));
  }
  std::vector<AtomPair> pairs;
  for (const auto& e : edges) {
    if (e.distance <= options.max_edge_ratio * median) pairs.push_back(e);
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const AtomPair& a, const AtomPair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
  return pairs;
}

SpacingStatistics AtomSpacingStatistics(const Eigen::Matrix2Xd& centres, const LatticePairOptions& options) {
  SpacingStatistics s;
  s.pair_list = AdjacentPairs(centres, options);
  s.atoms = static_cast<int>(centres.cols());
  s.pairs = static_cast<int>(s.pair_list.size());
  const double da = options.nominal_spacing_angstrom;
  if (s.pairs == 0) {
    s.mu_d_angstrom = s.sigma_d_angstrom = s.delta_max_angstrom = s.delta_max_ratio = kNaN;
    return s;
  }
  double sum = 0.0, dev = 0.0;
  for (const auto& p : s.pair_list) {
    sum += p.distance;
    dev = std::max(dev, std::abs(p.distance - da));
  }
  s.mu_d_angstrom = sum / s.pairs;
  double ss = 0.0;
  for (const auto& p : s.pair_list) ss += (p.distance - s.mu_d_angstrom) * (p.distance - s.mu_d_angstrom);
  s.sigma_d_angstrom = s.pairs > 1 ? std::sqrt(ss / (s.pairs - 1)) : kNaN;
  s.delta_max_angstrom = dev;
  s.delta_max_ratio = dev / da;
  return s;
}

std::string EncodePng(const StmImage& image, const PngOptions& options, const Eigen::Matrix2Xd& centres,
                      const std::vector<AtomPair>& pairs) {
  options.Validate();
  RequireImage(image, "EncodePng image");
  for (const auto& p : pairs) {
    Require(p.i >= 0 && p.j >= 0 && p.i < centres.cols() && p.j < centres.cols(), "EncodePng pairs",
            std::max(p.i, p.j), fmt::format("pair indices in [0, {})", centres.cols()));
  }
  double vmin = 0.0, vmax = 0.0;
  cv::minMaxLoc(image.current, &vmin, &vmax);
  cv::Mat grey;
  if (vmax > vmin) {
    image.current.convertTo(grey, CV_8U, 255.0 / (vmax - vmin), -255.0 * vmin / (vmax - vmin));
  } else {
    grey = cv::Mat(image.current.size(), CV_8U, cv::Scalar(128));
  }
  const int s = options.scale;
  cv::Mat out;
  if (s > 1) {
    cv::resize(grey, out, cv::Size(grey.cols * s, grey.rows * s), 0, 0, cv::INTER_NEAREST);
  } else {
    out = grey;
  }
  if (options.overlay) {
    cv::Mat colour;
    cv::cvtColor(out, colour, cv::COLOR_GRAY2BGR);
    constexpr int kShift = 4;  // sub-pixel drawing: coordinates in 1/16 pixel
    const double px = image.PixelWidth(), py = image.PixelHeight();
    auto to_pixel = [&](Eigen::Index k) {
      const double col = (centres(0, k) - image.x_min) / px - 0.5;
      const double row = (image.y_max - centres(1, k)) / py - 0.5;
      // Pixel centre col maps to (col + 0.5) s - 0.5 in the magnified image.
      return cv::Point(static_cast<int>(std::lround(((col + 0.5) * s - 0.5) * (1 << kShift))),
                       static_cast<int>(std::lround(((row + 0.5) * s - 0.5) * (1 << kShift))));
    };
    for (const auto& p : pairs) {
      cv::line(colour, to_pixel(p.i), to_pixel(p.j), cv::Scalar(0, 200, 0), 1, cv::LINE_AA, kShift);
    }
    const int radius = std::max(1, s / 2) << kShift;
    for (Eigen::Index k = 0; k < centres.cols(); ++k) {
      cv::circle(colour, to_pixel(k), radius, cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA, kShift);
    }
    out = colour;
  }
  std::vector<uchar> buffer;
  if (!cv::imencode(".png", out, buffer)) {
    throw NumericalError("PNG encoding failed", "EncodePng", fmt::format("{}x{}", out.cols, out.rows));
  }
  return std::string(buffer.begin(), buffer.end());
}

}  // namespace spm::sim
