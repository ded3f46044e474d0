#include "spm/sim/afm_topography.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace spm::sim {

namespace {

// A plane fit whose QR has |R_22| below this fraction of |R_00| is rank deficient (the valid
// pixels lie on one line or column); centred coordinates of a real image give ratios near 1.
constexpr double kRankTol = 1e-10;

void RequireSameSize(const Eigen::MatrixXd& a, const Eigen::MatrixXi& mask, const std::string& where) {
  Require(a.rows() == mask.rows() && a.cols() == mask.cols(), where,
          fmt::format("{}x{} vs {}x{}", a.rows(), a.cols(), mask.rows(), mask.cols()), "mask of the image's size");
}

// Nearest valid column of row l to column j (smallest distance, the left one on a tie); -1 if none.
Eigen::Index NearestValid(const Eigen::MatrixXi& missing, Eigen::Index l, Eigen::Index j) {
  const Eigen::Index cols = missing.cols();
  for (Eigen::Index d = 1; d < cols; ++d) {
    if (j - d >= 0 && missing(l, j - d) == 0) return j - d;
    if (j + d < cols && missing(l, j + d) == 0) return j + d;
  }
  return -1;
}

}  // namespace

PlaneFit FitPlane(const Eigen::MatrixXd& counts, const Eigen::MatrixXi& missing) {
  RequireSameSize(counts, missing, "FitPlane: missing");
  const Eigen::Index rows = counts.rows(), cols = counts.cols();
  const Eigen::Index n = (missing.array() == 0).count();
  Require(n >= 3, "FitPlane: valid pixels", n, "at least 3 valid pixels");
  const double jc = 0.5 * static_cast<double>(cols - 1), lc = 0.5 * static_cast<double>(rows - 1);
  Eigen::MatrixXd X(n, 3);
  Eigen::VectorXd h(n);
  Eigen::Index k = 0;
  for (Eigen::Index l = 0; l < rows; ++l) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (missing(l, j) != 0) continue;
      X.row(k) << 1.0, static_cast<double>(j) - jc, static_cast<double>(l) - lc;
      h(k++) = counts(l, j);
    }
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(3, 3).template triangularView<Eigen::Upper>();
  const double r_max = std::abs(R(0, 0)), r_min = std::abs(R(2, 2));
  if (!(r_min > kRankTol * r_max)) {
    throw InputError("valid pixels do not span a plane (all on one line or column)", "FitPlane: valid pixels",
                     ErrorValue(n));
  }
  const Eigen::Vector3d c = qr.solve(h);
  PlaneFit fit;
  fit.offset_counts = c(0);
  fit.slope_col_counts = c(1);
  fit.slope_row_counts = c(2);
  fit.residual_rms_counts = std::sqrt((h - X * c).squaredNorm() / static_cast<double>(n));
  fit.condition = r_max / r_min;
  return fit;
}

double Percentile(Eigen::VectorXd values, double p) {
  Require(values.size() > 0, "Percentile: values", values.size(), "at least one value");
  Require(p >= 0.0 && p <= 100.0, "Percentile: p", p, "0 <= p <= 100");
  std::sort(values.data(), values.data() + values.size());
  const double q = p / 100.0 * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<Eigen::Index>(std::floor(q));
  const Eigen::Index hi = std::min<Eigen::Index>(lo + 1, values.size() - 1);
  return values(lo) + (q - static_cast<double>(lo)) * (values(hi) - values(lo));
}

Topography PrepareTopography(const Eigen::MatrixXd& counts, const TopographyOptions& options) {
  options.Validate();
  const Eigen::Index rows = counts.rows(), cols = counts.cols();
  Require(rows >= 2 && cols >= 2, "PrepareTopography: image", fmt::format("{}x{}", rows, cols), "at least 2 x 2");
  Topography t;
  t.missing = (counts.array() == options.saturated_count).cast<int>();
  for (Eigen::Index l = 0; l < rows; ++l) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (!std::isfinite(counts(l, j))) {
        throw InputError("non-finite pixel", fmt::format("image row {} column {}", l, j), ErrorValue(counts(l, j)));
      }
    }
    if (t.missing.row(l).sum() == cols) {
      throw InputError("a line with no valid pixel", fmt::format("image row {}", l), "all saturated");
    }
  }
  t.missing_pixels = t.missing.sum();
  t.plane = FitPlane(counts, t.missing);
  const double jc = 0.5 * static_cast<double>(cols - 1), lc = 0.5 * static_cast<double>(rows - 1);
  Eigen::MatrixXd h(rows, cols);
  Eigen::VectorXd valid(rows * cols - t.missing_pixels);
  Eigen::Index k = 0;
  for (Eigen::Index l = 0; l < rows; ++l) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      h(l, j) = counts(l, j) - (t.plane.offset_counts + t.plane.slope_col_counts * (static_cast<double>(j) - jc) +
                                t.plane.slope_row_counts * (static_cast<double>(l) - lc));
      if (t.missing(l, j) == 0) valid(k++) = h(l, j);
    }
  }
  t.valley_counts = Percentile(valid, options.low_percentile);
  t.peak_counts = Percentile(valid, options.high_percentile);
  const double pv = t.peak_counts - t.valley_counts;
  if (!(pv > 0.0)) throw InputError("zero peak-to-valley after levelling", "PrepareTopography: image", ErrorValue(pv));
  t.peak_to_valley_nm = pv * options.height_nm_per_count;
  t.pixel_um = options.scan_size_um / static_cast<double>(cols);
  t.height_pct = 100.0 * (h.array() - t.valley_counts) / pv;
  for (Eigen::Index l = 0; l < rows; ++l) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (t.missing(l, j) != 0) t.height_pct(l, j) = t.height_pct(l, NearestValid(t.missing, l, j));
    }
  }
  return t;
}

LineChange LineToLineChange(const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing) {
  RequireSameSize(height, missing, "LineToLineChange: missing");
  Require(height.rows() >= 2, "LineToLineChange: image", height.rows(), "at least 2 lines");
  double sum_sq = 0.0, sum_abs = 0.0;
  LineChange c;
  for (Eigen::Index l = 1; l < height.rows(); ++l) {
    for (Eigen::Index j = 0; j < height.cols(); ++j) {
      if (missing(l, j) != 0 || missing(l - 1, j) != 0) continue;
      const double d = height(l, j) - height(l - 1, j);
      sum_sq += d * d;
      sum_abs += std::abs(d);
      ++c.pairs;
    }
  }
  Require(c.pairs > 0, "LineToLineChange: image", c.pairs, "at least one pair of valid pixels on adjacent lines");
  c.rms = std::sqrt(sum_sq / c.pairs);
  c.mean_abs = sum_abs / c.pairs;
  return c;
}

}  // namespace spm::sim
