// Atom centres, Delaunay adjacent pairs and the atom-spacing statistics of eq. (31) (Zou &
// Devasia 2004, Sec. IV-C), checked against closed forms on exact lattices and on images
// rendered directly from the surface model.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "compare_matrices.h"
#include "spm/sim/lattice_analysis.h"
#include "spm/sim/stm_image.h"

namespace spm::sim {
namespace {

constexpr double kD = 2.46;  // HOPG atom spacing, paper Sec. IV-C
// Distances are recomputed in double from the given centres: only round-off remains.
constexpr double kExactTol = 1e-12;
const double kRowHeight = kD * std::sqrt(3.0) / 2.0;

// Parallelogram patch r_ij = i a_1 + j a_2 of N x M points (a_1 = (d, 0), a_2 at 60 degrees),
// the x coordinates multiplied by `sx`.
Eigen::Matrix2Xd ParallelogramPatch(int n, int m, double sx = 1.0) {
  Eigen::Matrix2Xd p(2, n * m);
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) p.col(j * n + i) << sx * (i * kD + j * kD / 2.0), j * kRowHeight;
  }
  return p;
}

// Rectangular patch: M rows of N points, odd rows shifted by d/2 (the shape a raster image cuts).
Eigen::Matrix2Xd RectangularPatch(int n, int m) {
  Eigen::Matrix2Xd p(2, n * m);
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) p.col(j * n + i) << i * kD + (j % 2) * kD / 2.0, j * kRowHeight;
  }
  return p;
}

// Nearest-neighbour edge count of an N x M patch: M(N-1) along a_1, N(M-1) along a_2 and
// (N-1)(M-1) along a_2 - a_1 (parallelogram), = 3NM - 2N - 2M + 1; the rectangular patch has
// M(N-1) in its rows and 2N-1 between each pair of rows, the same total.
int ClosedFormEdgeCount(int n, int m) { return 3 * n * m - 2 * n - 2 * m + 1; }

TEST(AdjacentPairs, APerfectParallelogramPatchGivesTheClosedFormEdgeCountAllOfLengthD) {
  for (auto [n, m] : {std::pair{5, 4}, std::pair{12, 9}, std::pair{2, 2}}) {
    const auto pairs = AdjacentPairs(ParallelogramPatch(n, m));
    EXPECT_EQ(static_cast<int>(pairs.size()), ClosedFormEdgeCount(n, m)) << n << "x" << m;
    for (const auto& p : pairs) EXPECT_NEAR(p.distance, kD, kExactTol);
  }
}

TEST(AdjacentPairs, ARectangularPatchDropsTheHullBridgesByTheMedianRule) {
  const int n = 10, m = 8;
  const auto pts = RectangularPatch(n, m);
  const auto pairs = AdjacentPairs(pts);
  EXPECT_EQ(static_cast<int>(pairs.size()), ClosedFormEdgeCount(n, m));
  for (const auto& p : pairs) EXPECT_NEAR(p.distance, kD, kExactTol);
  // Without the rule the Delaunay triangulation also holds the convex-hull edges bridging the
  // indented rows: floor((M-1)/2) on the left, floor((M-2)/2) on the right (M - 2 for even M),
  // each of length sqrt(3) d.
  LatticePairOptions keep_all;
  keep_all.max_edge_ratio = 1e9;
  const auto all = AdjacentPairs(pts, keep_all);
  ASSERT_EQ(static_cast<int>(all.size()), ClosedFormEdgeCount(n, m) + (m - 1) / 2 + (m - 2) / 2);
  int bridges = 0;
  for (const auto& p : all) {
    if (p.distance > 1.5 * kD) {
      ++bridges;
      EXPECT_NEAR(p.distance, std::sqrt(3.0) * kD, kExactTol);
    }
  }
  EXPECT_EQ(bridges, (m - 1) / 2 + (m - 2) / 2);
}

TEST(AtomSpacingStatistics, APerfectLatticeHasMeanDAndZeroDeviation) {
  const auto s = AtomSpacingStatistics(RectangularPatch(9, 7));
  EXPECT_EQ(s.atoms, 63);
  EXPECT_EQ(s.pairs, ClosedFormEdgeCount(9, 7));
  EXPECT_NEAR(s.mu_d_angstrom, kD, kExactTol);
  EXPECT_NEAR(s.sigma_d_angstrom, 0.0, kExactTol);
  EXPECT_NEAR(s.delta_max_angstrom, 0.0, kExactTol);
  EXPECT_NEAR(s.delta_max_ratio, 0.0, kExactTol);
}

TEST(AtomSpacingStatistics, ALatticeScaledAlongXGivesTheClosedFormSpacings) {
  // x scaled by sx: a_1 -> (sx d, 0), a_2 -> (sx d/2, h), a_2 - a_1 -> (-sx d/2, h).
  const int n = 11, m = 9;
  const double sx = 1.0 / 1.1;
  const double l1 = sx * kD;
  const double l2 = std::hypot(sx * kD / 2.0, kRowHeight);
  const double n1 = m * (n - 1), n2 = n * (m - 1), n3 = (n - 1) * (m - 1);
  const double mu = (n1 * l1 + (n2 + n3) * l2) / (n1 + n2 + n3);
  const double var = (n1 * (l1 - mu) * (l1 - mu) + (n2 + n3) * (l2 - mu) * (l2 - mu)) / (n1 + n2 + n3 - 1);
  const auto s = AtomSpacingStatistics(ParallelogramPatch(n, m, sx));
  EXPECT_EQ(s.pairs, ClosedFormEdgeCount(n, m));
  EXPECT_NEAR(s.mu_d_angstrom, mu, kExactTol);
  EXPECT_NEAR(s.sigma_d_angstrom, std::sqrt(var), kExactTol);
  EXPECT_NEAR(s.delta_max_angstrom, std::max(std::abs(l1 - kD), std::abs(l2 - kD)), kExactTol);
  EXPECT_NEAR(s.delta_max_ratio, s.delta_max_angstrom / kD, kExactTol);
}

TEST(AtomSpacingStatistics, FewerThanThreeAtomsGiveNoPairsAndNaNStatistics) {
  Eigen::Matrix2Xd two(2, 2);
  two << 0.0, kD, 0.0, 0.0;
  const auto s = AtomSpacingStatistics(two);
  EXPECT_EQ(s.atoms, 2);
  EXPECT_EQ(s.pairs, 0);
  EXPECT_TRUE(std::isnan(s.mu_d_angstrom));
  EXPECT_TRUE(std::isnan(s.delta_max_ratio));
}

TEST(AdjacentPairs, DuplicateCentresFormNoExtraPairs) {
  Eigen::Matrix2Xd pts = ParallelogramPatch(4, 4);
  Eigen::Matrix2Xd dup(2, pts.cols() + 2);
  dup << pts, pts.col(5), pts.col(10);
  EXPECT_EQ(static_cast<int>(AdjacentPairs(dup).size()), ClosedFormEdgeCount(4, 4));
}

TEST(AdjacentPairs, BadInputThrowsInputError) {
  LatticePairOptions bad;
  bad.max_edge_ratio = 1.0;
  EXPECT_THROW(AdjacentPairs(ParallelogramPatch(3, 3), bad), InputError);
  Eigen::Matrix2Xd pts = ParallelogramPatch(3, 3);
  pts(1, 4) = std::nan("");
  EXPECT_THROW(AdjacentPairs(pts), InputError);
}

// An image rendered from the surface model at the pixel centres (no trajectory involved).
StmImage RenderImage(const HopgSurfaceOptions& surface, double size, int pixels) {
  StmImage img;
  img.x_min = 0.0; img.x_max = size; img.y_min = 0.0; img.y_max = size;
  img.current = cv::Mat(pixels, pixels, CV_64F);
  img.counts = cv::Mat::ones(pixels, pixels, CV_32S);
  for (int r = 0; r < pixels; ++r) {
    for (int c = 0; c < pixels; ++c) {
      const Eigen::Vector2d p = img.PixelToDesired(c, r);
      img.current.at<double>(r, c) = SampleCurrent(surface, p(0), p(1));
    }
  }
  return img;
}

// Sub-pixel accuracy of the level-cut centroid on Gaussian bumps (w = 0.5 A, blur 0.3 A) with
// 0.25 A pixels: measured below 0.01 A; 0.03 A leaves margin for other pixel phases.
constexpr double kCentreTol = 0.03;

TEST(DetectAtoms, CentresOfARenderedImageMatchTheLatticeAtomsInsideTheMargin) {
  HopgSurfaceOptions surface;
  surface.offset_angstrom = {0.4, 1.0};  // no atom within kCentreTol of the margin lines
  surface.rotation_deg = 7.0;
  const double size = 30.0;
  const StmImage img = RenderImage(surface, size, 120);
  AtomDetectionOptions opt;
  const Eigen::Matrix2Xd centres = DetectAtoms(img, opt);
  const double m = opt.border_margin_angstrom;
  const Eigen::Matrix2Xd truth = LatticeAtoms(surface, m, size - m, m, size - m);
  // Precondition of the count check: no atom lies within kCentreTol of the margin lines.
  ASSERT_EQ(LatticeAtoms(surface, m - kCentreTol, size - m + kCentreTol, m - kCentreTol,
                         size - m + kCentreTol).cols(),
            LatticeAtoms(surface, m + kCentreTol, size - m - kCentreTol, m + kCentreTol,
                         size - m - kCentreTol).cols());
  ASSERT_EQ(centres.cols(), truth.cols());
  double worst = 0.0;
  for (Eigen::Index k = 0; k < centres.cols(); ++k) {
    double best = 1e300;
    for (Eigen::Index t = 0; t < truth.cols(); ++t) best = std::min(best, (truth.col(t) - centres.col(k)).norm());
    worst = std::max(worst, best);
  }
  EXPECT_LT(worst, kCentreTol);
  // The pairs of the detected centres are the nearest-neighbour pairs of the true atoms inside
  // the margin (counted by brute force: pairs at distance d).
  int expected_pairs = 0;
  for (Eigen::Index a = 0; a < truth.cols(); ++a) {
    for (Eigen::Index b = a + 1; b < truth.cols(); ++b) {
      if (std::abs((truth.col(a) - truth.col(b)).norm() - kD) < 1e-9) ++expected_pairs;
    }
  }
  const auto s = AtomSpacingStatistics(centres);
  EXPECT_EQ(s.pairs, expected_pairs);
  EXPECT_NEAR(s.mu_d_angstrom, kD, kCentreTol);
  EXPECT_LT(s.delta_max_angstrom, 2.0 * kCentreTol);
}

TEST(DetectAtoms, AFlatImageHasNoAtomsAndBadOptionsThrow) {
  StmImage img;
  img.x_min = 0.0; img.x_max = 10.0; img.y_min = 0.0; img.y_max = 10.0;
  img.current = cv::Mat(20, 20, CV_64F, cv::Scalar(1.0));
  EXPECT_EQ(DetectAtoms(img).cols(), 0);
  AtomDetectionOptions bad;
  bad.threshold = 1.0;
  EXPECT_THROW(DetectAtoms(img, bad), InputError);
  StmImage wrong = img;
  wrong.current = cv::Mat(20, 20, CV_32F, cv::Scalar(1.0f));
  EXPECT_THROW(DetectAtoms(wrong), InputError);
}

TEST(EncodePng, ThePngDecodesToTheImageSizeGreyOrWithAColourOverlay) {
  HopgSurfaceOptions surface;
  const StmImage img = RenderImage(surface, 12.0, 48);
  const std::string plain = EncodePng(img);
  ASSERT_GT(plain.size(), 8u);
  EXPECT_EQ(plain.substr(1, 3), "PNG");
  std::vector<uchar> bytes(plain.begin(), plain.end());
  const cv::Mat grey = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(grey.rows, 48);
  EXPECT_EQ(grey.cols, 48);
  EXPECT_EQ(grey.channels(), 1);
  double lo = 0, hi = 0;
  cv::minMaxLoc(grey, &lo, &hi);
  EXPECT_EQ(lo, 0.0);    // minimum current -> black
  EXPECT_EQ(hi, 255.0);  // maximum current -> white

  const Eigen::Matrix2Xd centres = DetectAtoms(img);
  const auto stats = AtomSpacingStatistics(centres);
  PngOptions overlay;
  overlay.overlay = true;
  overlay.scale = 4;
  const std::string coloured = EncodePng(img, overlay, centres, stats.pair_list);
  std::vector<uchar> cbytes(coloured.begin(), coloured.end());
  const cv::Mat colour = cv::imdecode(cbytes, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(colour.rows, 192);
  EXPECT_EQ(colour.cols, 192);
  EXPECT_EQ(colour.channels(), 3);
  std::vector<AtomPair> bad_pairs = {{0, 999, 1.0}};
  EXPECT_THROW(EncodePng(img, overlay, centres, bad_pairs), InputError);
}

}  // namespace
}  // namespace spm::sim
