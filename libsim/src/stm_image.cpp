#include "spm/sim/stm_image.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace spm::sim {

namespace {

// Relative size of the smallest atom term kept (cut-off radius of the atom sum).
constexpr double kTermCutoff = 1e-9;

void RequireFinite(const Eigen::VectorXd& v, const std::string& name) {
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (!std::isfinite(v(k))) {
      throw InputError("non-finite sample", fmt::format("{}[{}]", name, k), ErrorValue(v(k)));
    }
  }
}

// Lattice geometry shared by the evaluation routines.
struct Lattice {
  Eigen::Matrix2d basis;      // columns a_1, a_2
  Eigen::Matrix2d inverse;    // basis^-1
  Eigen::Vector2d offset;
  bool gaussian = true;
  double inv_two_w2 = 0.0;    // 1 / (2 w^2)
  double two_kappa = 0.0;
  double h = 0.0;
  double cutoff2 = 0.0;       // squared cut-off radius
  int reach = 0;              // lattice indices searched on either side of the nearest one

  explicit Lattice(const HopgSurfaceOptions& s) {
    s.Validate();
    const double t = s.rotation_deg * std::numbers::pi / 180.0;
    const double t2 = t + std::numbers::pi / 3.0;
    const double d = s.lattice_spacing_angstrom;
    basis << d * std::cos(t), d * std::cos(t2), d * std::sin(t), d * std::sin(t2);
    inverse = basis.inverse();
    offset << s.offset_angstrom[0], s.offset_angstrom[1];
    gaussian = s.model == HopgCurrentModel::kGaussian;
    const double log_cut = -std::log(kTermCutoff);
    double cutoff = 0.0;
    if (gaussian) {
      inv_two_w2 = 1.0 / (2.0 * s.bump_width_angstrom * s.bump_width_angstrom);
      cutoff = s.bump_width_angstrom * std::sqrt(2.0 * log_cut);
    } else {
      two_kappa = 2.0 * s.decay_per_angstrom;
      h = s.tip_height_angstrom;
      const double sc = h + log_cut / two_kappa;
      cutoff = std::sqrt(sc * sc - h * h);
    }
    cutoff2 = cutoff * cutoff;
    // The lattice row spacing is d sin 60°; +1 covers the rounding to the nearest index.
    reach = static_cast<int>(std::ceil(cutoff / (d * std::sin(std::numbers::pi / 3.0)))) + 1;
  }

  double Current(double x, double y) const {
    const Eigen::Vector2d p(x - offset(0), y - offset(1));
    const Eigen::Vector2d uv = inverse * p;
    const long i0 = std::lround(uv(0)), j0 = std::lround(uv(1));
    double sum = 0.0;
    for (long i = i0 - reach; i <= i0 + reach; ++i) {
      for (long j = j0 - reach; j <= j0 + reach; ++j) {
        const double dx = p(0) - (basis(0, 0) * i + basis(0, 1) * j);
        const double dy = p(1) - (basis(1, 0) * i + basis(1, 1) * j);
        const double r2 = dx * dx + dy * dy;
        if (r2 > cutoff2) continue;
        sum += gaussian ? std::exp(-r2 * inv_two_w2)
                        : std::exp(-two_kappa * (std::sqrt(r2 + h * h) - h));
      }
    }
    return sum;
  }
};

}  // namespace

void HopgSurfaceOptions::Validate() const {
  Require(std::isfinite(lattice_spacing_angstrom) && lattice_spacing_angstrom > 0.0,
          "HopgSurfaceOptions::lattice_spacing_angstrom", lattice_spacing_angstrom,
          "lattice_spacing_angstrom > 0");
  Require(std::isfinite(rotation_deg), "HopgSurfaceOptions::rotation_deg", rotation_deg,
          "rotation_deg finite");
  Require(std::isfinite(offset_angstrom[0]) && std::isfinite(offset_angstrom[1]),
          "HopgSurfaceOptions::offset_angstrom",
          std::isfinite(offset_angstrom[0]) ? offset_angstrom[1] : offset_angstrom[0],
          "offset_angstrom finite");
  Require(bump_width_angstrom > 0.0 && bump_width_angstrom <= lattice_spacing_angstrom,
          "HopgSurfaceOptions::bump_width_angstrom", bump_width_angstrom,
          "0 < bump_width_angstrom <= lattice_spacing_angstrom");
  Require(std::isfinite(decay_per_angstrom) && decay_per_angstrom > 0.0,
          "HopgSurfaceOptions::decay_per_angstrom", decay_per_angstrom, "decay_per_angstrom > 0");
  Require(std::isfinite(tip_height_angstrom) && tip_height_angstrom > 0.0,
          "HopgSurfaceOptions::tip_height_angstrom", tip_height_angstrom, "tip_height_angstrom > 0");
}

void ImageOptions::Validate() const {
  Require(pixels_x >= 8, "ImageOptions::pixels_x", pixels_x, "pixels_x >= 8");
  Require(pixels_y >= 8, "ImageOptions::pixels_y", pixels_y, "pixels_y >= 8");
  Require(pixels_x <= 16384 && pixels_y <= 16384, "ImageOptions::pixels_x",
          std::max(pixels_x, pixels_y), "pixels_x, pixels_y <= 16384");
  if (!auto_area) {
    Require(std::isfinite(area_x_angstrom[0]) && std::isfinite(area_x_angstrom[1]) &&
                area_x_angstrom[0] < area_x_angstrom[1],
            "ImageOptions::area_x_angstrom", area_x_angstrom[1] - area_x_angstrom[0],
            "area_x_angstrom = [min, max] with min < max");
    Require(std::isfinite(area_y_angstrom[0]) && std::isfinite(area_y_angstrom[1]) &&
                area_y_angstrom[0] < area_y_angstrom[1],
            "ImageOptions::area_y_angstrom", area_y_angstrom[1] - area_y_angstrom[0],
            "area_y_angstrom = [min, max] with min < max");
  }
}

Eigen::Matrix2Xd LatticeAtoms(const HopgSurfaceOptions& surface, double x_min, double x_max,
                              double y_min, double y_max) {
  const Lattice lat(surface);
  Require(std::isfinite(x_min) && std::isfinite(x_max) && x_min <= x_max, "LatticeAtoms x range",
          x_max - x_min, "finite x_min <= x_max");
  Require(std::isfinite(y_min) && std::isfinite(y_max) && y_min <= y_max, "LatticeAtoms y range",
          y_max - y_min, "finite y_min <= y_max");
  // Index bounds from the lattice coordinates of the rectangle's corners.
  double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
  for (double x : {x_min, x_max}) {
    for (double y : {y_min, y_max}) {
      const Eigen::Vector2d uv = lat.inverse * (Eigen::Vector2d(x, y) - lat.offset);
      u_lo = std::min(u_lo, uv(0)); u_hi = std::max(u_hi, uv(0));
      v_lo = std::min(v_lo, uv(1)); v_hi = std::max(v_hi, uv(1));
    }
  }
  std::vector<Eigen::Vector2d> atoms;
  for (long i = static_cast<long>(std::floor(u_lo)) - 1; i <= static_cast<long>(std::ceil(u_hi)) + 1; ++i) {
    for (long j = static_cast<long>(std::floor(v_lo)) - 1; j <= static_cast<long>(std::ceil(v_hi)) + 1; ++j) {
      const Eigen::Vector2d r = lat.offset + lat.basis * Eigen::Vector2d(double(i), double(j));
      if (r(0) >= x_min && r(0) <= x_max && r(1) >= y_min && r(1) <= y_max) atoms.push_back(r);
    }
  }
  Eigen::Matrix2Xd out(2, static_cast<Eigen::Index>(atoms.size()));
  for (size_t k = 0; k < atoms.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = atoms[k];
  return out;
}

double SampleCurrent(const HopgSurfaceOptions& surface, double x_actual, double y_actual) {
  Require(std::isfinite(x_actual) && std::isfinite(y_actual), "SampleCurrent position",
          std::isfinite(x_actual) ? y_actual : x_actual, "finite position");
  return Lattice(surface).Current(x_actual, y_actual);
}

Eigen::VectorXd SampleCurrent(const HopgSurfaceOptions& surface, const Eigen::VectorXd& x_actual,
                              const Eigen::VectorXd& y_actual) {
  Require(x_actual.size() == y_actual.size(), "SampleCurrent y_actual size", y_actual.size(),
          fmt::format("size == x_actual size ({})", x_actual.size()));
  RequireFinite(x_actual, "SampleCurrent x_actual");
  RequireFinite(y_actual, "SampleCurrent y_actual");
  const Lattice lat(surface);
  Eigen::VectorXd current(x_actual.size());
  for (Eigen::Index k = 0; k < x_actual.size(); ++k) current(k) = lat.Current(x_actual(k), y_actual(k));
  return current;
}

std::vector<bool> ForwardScanMask(const Eigen::VectorXd& x_des) {
  const Eigen::Index n = x_des.size();
  Require(n >= 2, "ForwardScanMask x_des size", n, "at least 2 samples");
  RequireFinite(x_des, "ForwardScanMask x_des");
  std::vector<bool> forward(static_cast<size_t>(n));
  for (Eigen::Index k = 0; k + 1 < n; ++k) forward[static_cast<size_t>(k)] = x_des(k + 1) > x_des(k);
  forward[static_cast<size_t>(n - 1)] = x_des(n - 1) > x_des(n - 2);
  return forward;
}

StmImage FormImage(const Eigen::VectorXd& x_des, const Eigen::VectorXd& y_des,
                   const Eigen::VectorXd& current, const ImageOptions& options) {
  options.Validate();
  const Eigen::Index n = x_des.size();
  Require(y_des.size() == n, "FormImage y_des size", y_des.size(), fmt::format("size == x_des size ({})", n));
  Require(current.size() == n, "FormImage current size", current.size(),
          fmt::format("size == x_des size ({})", n));
  RequireFinite(y_des, "FormImage y_des");
  RequireFinite(current, "FormImage current");
  const std::vector<bool> forward = ForwardScanMask(x_des);  // checks n >= 2, finite x_des

  StmImage img;
  if (options.auto_area) {
    img.x_min = img.y_min = 1e300;
    img.x_max = img.y_max = -1e300;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (!forward[static_cast<size_t>(k)]) continue;
      img.x_min = std::min(img.x_min, x_des(k)); img.x_max = std::max(img.x_max, x_des(k));
      img.y_min = std::min(img.y_min, y_des(k)); img.y_max = std::max(img.y_max, y_des(k));
    }
    Require(img.x_max > img.x_min, "FormImage auto area x extent", img.x_max - img.x_min,
            "forward-scan samples with x extent > 0");
    Require(img.y_max > img.y_min, "FormImage auto area y extent", img.y_max - img.y_min,
            "forward-scan samples with y extent > 0 (more than one scan line)");
    // The outermost pixel centres lie on the extreme samples (one scan line per row when the
    // lines are evenly spaced and pixels_y equals their count).
    const double hx = 0.5 * (img.x_max - img.x_min) / (options.pixels_x - 1);
    const double hy = 0.5 * (img.y_max - img.y_min) / (options.pixels_y - 1);
    img.x_min -= hx; img.x_max += hx;
    img.y_min -= hy; img.y_max += hy;
  } else {
    img.x_min = options.area_x_angstrom[0]; img.x_max = options.area_x_angstrom[1];
    img.y_min = options.area_y_angstrom[0]; img.y_max = options.area_y_angstrom[1];
  }
  const int cols = options.pixels_x, rows = options.pixels_y;
  cv::Mat sum = cv::Mat::zeros(rows, cols, CV_64F);
  img.counts = cv::Mat::zeros(rows, cols, CV_32S);
  const double px = (img.x_max - img.x_min) / cols, py = (img.y_max - img.y_min) / rows;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!forward[static_cast<size_t>(k)]) continue;
    const double x = x_des(k), y = y_des(k);
    if (x < img.x_min || x > img.x_max || y < img.y_min || y > img.y_max) continue;
    const int c = std::min(cols - 1, static_cast<int>(std::floor((x - img.x_min) / px)));
    const int r = std::min(rows - 1, static_cast<int>(std::floor((img.y_max - y) / py)));
    sum.at<double>(r, c) += current(k);
    img.counts.at<int>(r, c) += 1;
    ++img.samples_used;
  }
  Require(img.samples_used > 0, "FormImage scan area", img.x_min,
          "forward-scan samples inside the scan area");

  img.current = cv::Mat::zeros(rows, cols, CV_64F);
  cv::Mat empty(rows, cols, CV_8U);  // distanceTransform: distance to the nearest zero pixel
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int cnt = img.counts.at<int>(r, c);
      empty.at<uchar>(r, c) = cnt > 0 ? 0 : 1;
      if (cnt > 0) img.current.at<double>(r, c) = sum.at<double>(r, c) / cnt;
    }
  }
  img.filled_pixels = cv::countNonZero(empty);
  if (img.filled_pixels > 0) {
    cv::Mat dist, labels;
    cv::distanceTransform(empty, dist, labels, cv::DIST_L2, 5, cv::DIST_LABEL_PIXEL);
    // Label -> pixel from the valid (zero) pixels themselves: no assumption on label order.
    std::vector<std::pair<int, int>> where;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        if (empty.at<uchar>(r, c)) continue;
        const int l = labels.at<int>(r, c);
        if (l >= static_cast<int>(where.size())) where.resize(static_cast<size_t>(l) + 1, {-1, -1});
        where[static_cast<size_t>(l)] = {r, c};
      }
    }
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        if (!empty.at<uchar>(r, c)) continue;
        const int l = labels.at<int>(r, c);
        assert(l >= 0 && l < static_cast<int>(where.size()) && where[static_cast<size_t>(l)].first >= 0);
        const auto [sr, sc] = where[static_cast<size_t>(l)];
        img.current.at<double>(r, c) = img.current.at<double>(sr, sc);
      }
    }
  }
  return img;
}

StmImage SimulateStmImage(const Eigen::VectorXd& x_des, const Eigen::VectorXd& y_des,
                          const Eigen::VectorXd& x_actual, const Eigen::VectorXd& y_actual,
                          const HopgSurfaceOptions& surface, const ImageOptions& options) {
  Require(x_actual.size() == x_des.size(), "SimulateStmImage x_actual size", x_actual.size(),
          fmt::format("size == x_des size ({})", x_des.size()));
  return FormImage(x_des, y_des, SampleCurrent(surface, x_actual, y_actual), options);
}

}  // namespace spm::sim
