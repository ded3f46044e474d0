// Preparation of a measured AFM height image (afm_topography.h) on synthetic images with closed
// forms: a tilted plane with pits placed symmetrically about the image centre (so the pits are
// orthogonal to the centred plane coordinates and the least-squares plane is the tilt itself)
// is levelled to exactly two heights, 0 % (pits) and 100 % (plateau); saturated pixels are left
// out of the fit and filled from their line; percentiles against hand-computed order
// statistics; the line-to-line change of a staircase image.
#include <gtest/gtest.h>

#include <cmath>

#include "spm/sim/afm_topography.h"

namespace spm::sim {
namespace {

constexpr double kSat = -32767.0;
// Heights are sums of a few integers up to ~1e4 counts through one QR solve of a 3-column
// least-squares problem: rounding only.
constexpr double kRoundTol = 1e-9;

constexpr int kRows = 20, kCols = 24;
constexpr double kOffset = 1000.0, kSlopeCol = 3.0, kSlopeRow = -2.0, kPitDepth = 500.0;

// Pits: rows 4..7 and 12..15, columns 5..8 and 15..18, symmetric under l -> 19 - l, j -> 23 - j.
bool InPit(int l, int j) {
  const bool row = (l >= 4 && l <= 7) || (l >= 12 && l <= 15);
  const bool col = (j >= 5 && j <= 8) || (j >= 15 && j <= 18);
  return row && col;
}

Eigen::MatrixXd TiltedGrating() {
  Eigen::MatrixXd c(kRows, kCols);
  for (int l = 0; l < kRows; ++l) {
    for (int j = 0; j < kCols; ++j) {
      c(l, j) = kOffset + kSlopeCol * j + kSlopeRow * l - (InPit(l, j) ? kPitDepth : 0.0);
    }
  }
  return c;
}

TopographyOptions MinMax() {
  TopographyOptions o;
  o.low_percentile = 0.0;
  o.high_percentile = 100.0;
  return o;
}

TEST(PrepareTopography, RemovesTheTiltOfASymmetricPitGratingExactly) {
  const Topography t = PrepareTopography(TiltedGrating(), MinMax());
  EXPECT_NEAR(t.plane.slope_col_counts, kSlopeCol, kRoundTol);
  EXPECT_NEAR(t.plane.slope_row_counts, kSlopeRow, kRoundTol);
  EXPECT_EQ(t.missing_pixels, 0);
  EXPECT_NEAR(t.peak_counts - t.valley_counts, kPitDepth, kRoundTol);
  for (int l = 0; l < kRows; ++l) {
    for (int j = 0; j < kCols; ++j) EXPECT_NEAR(t.height_pct(l, j), InPit(l, j) ? 0.0 : 100.0, kRoundTol);
  }
  // 64 pit pixels of 480 at -500 relative to the plateau: the plane's centre height.
  const double pit_fraction = 64.0 / (kRows * kCols);
  EXPECT_NEAR(t.plane.offset_counts, kOffset + kSlopeCol * 11.5 + kSlopeRow * 9.5 - kPitDepth * pit_fraction,
              kRoundTol);
  // Residual rms of a two-level image: depth sqrt(f (1 - f)).
  EXPECT_NEAR(t.plane.residual_rms_counts, kPitDepth * std::sqrt(pit_fraction * (1.0 - pit_fraction)), kRoundTol);
}

TEST(PrepareTopography, LeavesSaturatedPixelsOutAndFillsThemFromTheirLine) {
  Eigen::MatrixXd c = TiltedGrating();
  // Saturate the centre columns 6..7 of every pit row of the first pit column pair and the
  // mirrored 16..17: the valid set stays symmetric, so the plane is still the tilt.
  for (int l : {4, 5, 6, 7, 12, 13, 14, 15}) {
    for (int j : {6, 7, 16, 17}) c(l, j) = kSat;
  }
  const Topography t = PrepareTopography(c, MinMax());
  EXPECT_EQ(t.missing_pixels, 32);
  EXPECT_NEAR(t.plane.slope_col_counts, kSlopeCol, kRoundTol);
  EXPECT_NEAR(t.plane.slope_row_counts, kSlopeRow, kRoundTol);
  for (int l = 0; l < kRows; ++l) {
    for (int j = 0; j < kCols; ++j) {
      EXPECT_EQ(t.missing(l, j), c(l, j) == kSat ? 1 : 0);
      // A saturated pit pixel's nearest valid neighbour on its line is a pit pixel (0 %).
      EXPECT_NEAR(t.height_pct(l, j), InPit(l, j) ? 0.0 : 100.0, kRoundTol);
    }
  }
}

TEST(PrepareTopography, FillsFromTheNearestValidPixelAndTheLeftOneOnATie) {
  // Row 0: 10 S S 40 50 -> column 1 from 10 (distance 1), column 2 from 40 (distance 1 < 2).
  // Row 1: 10 20 S 40 50 -> column 2 ties (20 and 40): the left one.
  Eigen::MatrixXd c(2, 5);
  c << 10, kSat, kSat, 40, 50, 10, 20, kSat, 40, 50;
  const Topography t = PrepareTopography(c, MinMax());
  EXPECT_DOUBLE_EQ(t.height_pct(0, 1), t.height_pct(0, 0));
  EXPECT_DOUBLE_EQ(t.height_pct(0, 2), t.height_pct(0, 3));
  EXPECT_DOUBLE_EQ(t.height_pct(1, 2), t.height_pct(1, 1));
}

TEST(PrepareTopography, RejectsALineWithoutValidPixelsAndANonFinitePixel) {
  Eigen::MatrixXd c = TiltedGrating();
  c.row(3).setConstant(kSat);
  EXPECT_THROW(PrepareTopography(c, MinMax()), InputError);
  c = TiltedGrating();
  c(2, 2) = std::nan("");
  EXPECT_THROW(PrepareTopography(c, MinMax()), InputError);
}

TEST(FitPlane, RejectsValidPixelsThatLieOnOneLine) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Constant(4, 4, 1.0);
  Eigen::MatrixXi missing = Eigen::MatrixXi::Ones(4, 4);
  missing.row(1).setZero();
  EXPECT_THROW(FitPlane(c, missing), InputError);
}

TEST(Percentile, InterpolatesBetweenOrderStatistics) {
  // Sorted 1 2 3 4: position q = p/100 * 3; p = 25 -> q = 0.75 -> 1.75; p = 50 -> 2.5.
  const Eigen::VectorXd v = (Eigen::VectorXd(4) << 4, 1, 3, 2).finished();
  EXPECT_DOUBLE_EQ(Percentile(v, 25.0), 1.75);
  EXPECT_DOUBLE_EQ(Percentile(v, 50.0), 2.5);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 100.0), 4.0);
  EXPECT_THROW(Percentile(v, 101.0), InputError);
}

TEST(LineToLineChange, IsTheStepOfAStaircaseAndSkipsMissingPairs) {
  // h(l, j) = 2 l + (j odd ? 1 : 0): every vertical difference is 2.
  Eigen::MatrixXd h(5, 6);
  for (int l = 0; l < 5; ++l) {
    for (int j = 0; j < 6; ++j) h(l, j) = 2.0 * l + (j % 2);
  }
  Eigen::MatrixXi missing = Eigen::MatrixXi::Zero(5, 6);
  missing(2, 3) = 1;  // removes the pairs (1,2)-(2,3)... i.e. rows 1-2 and 2-3 of column 3
  const LineChange c = LineToLineChange(h, missing);
  EXPECT_EQ(c.pairs, 4 * 6 - 2);
  EXPECT_DOUBLE_EQ(c.rms, 2.0);
  EXPECT_DOUBLE_EQ(c.mean_abs, 2.0);
}

}  // namespace
}  // namespace spm::sim
