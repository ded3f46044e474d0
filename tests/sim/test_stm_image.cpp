// Simulated constant-height STM images of HOPG (Zou & Devasia 2004, Secs. III-B and IV-C): the
// surface model, image formation at the desired positions, and the atom spacing of eq. (31)
// measured on images of raster scans tracked perfectly, with an x gain error, and of a rotated
// lattice, against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compare_matrices.h"
#include "spm/sim/lattice_analysis.h"
#include "spm/sim/stm_image.h"

namespace spm::sim {
namespace {

constexpr double kD = 2.46;  // HOPG atom spacing, paper Sec. IV-C
const double kRowHeight = kD * std::sqrt(3.0) / 2.0;
// Pixel size of the raster images below: 30 A over 121 pixel centres = 0.25 A.
constexpr double kScan = 30.0;
constexpr int kPixels = 121;
// Atom centres are found to about 0.03 A (0.12 pixel; test_lattice_analysis measures < 0.01 A on
// rendered images), so a spacing is within 2 x 0.03 A of its true value and the mean over the
// ~400 pairs of an image within 0.02 A.
constexpr double kCentreTol = 0.03;
constexpr double kSpacingTol = 2.0 * kCentreTol;
constexpr double kMeanTol = 0.02;

// A raster over [0, L] x [0, L] (paper Fig. 2(b)): `lines` forward scans from the top line down,
// each with `samples` forward samples from x = 0 to x = L, one turnaround sample past L, and
// `back` return samples during which y steps to the next line; the return ends where the next
// forward scan starts, so the forward samples are exactly those of ForwardScanMask.
struct Raster {
  Eigen::VectorXd x, y;
};
Raster MakeRaster(double size, int lines, int samples, int back = 30) {
  std::vector<double> xs, ys;
  const double dx = size / (samples - 1), dy = size / (lines - 1);
  for (int l = 0; l < lines; ++l) {
    const double y = size - l * dy;
    for (int s = 0; s < samples; ++s) { xs.push_back(s * dx); ys.push_back(y); }
    xs.push_back(size + dx); ys.push_back(y);  // turnaround
    if (l + 1 == lines) {  // one return sample, so that the turnaround is not a forward sample
      xs.push_back(size); ys.push_back(y);
      break;
    }
    for (int b = 1; b <= back; ++b) {  // strictly between the turnaround and the next x = 0
      xs.push_back((size + dx) * (1.0 - static_cast<double>(b) / (back + 1)));
      ys.push_back(b <= back / 2 ? y : y - dy);
    }
  }
  Raster r;
  r.x = Eigen::Map<Eigen::VectorXd>(xs.data(), static_cast<Eigen::Index>(xs.size()));
  r.y = Eigen::Map<Eigen::VectorXd>(ys.data(), static_cast<Eigen::Index>(ys.size()));
  return r;
}

ImageOptions RasterImageOptions() {
  ImageOptions o;
  o.pixels_x = kPixels;
  o.pixels_y = kPixels;
  return o;
}

// Raster with three forward samples per pixel (at the centre and +-1/3 pixel).
Raster StandardRaster() { return MakeRaster(kScan, kPixels, 3 * (kPixels - 1) + 1); }

TEST(SampleCurrent, IsPeriodicOverTheLatticeVectorsAndSixFoldSymmetricAboutAnAtom) {
  HopgSurfaceOptions s;
  s.rotation_deg = 11.0;
  s.offset_angstrom = {0.3, -0.7};
  const double t = s.rotation_deg * std::numbers::pi / 180.0;
  const Eigen::Vector2d a1 = kD * Eigen::Vector2d(std::cos(t), std::sin(t));
  const Eigen::Vector2d a2 = kD * Eigen::Vector2d(std::cos(t + std::numbers::pi / 3), std::sin(t + std::numbers::pi / 3));
  const Eigen::Vector2d o(0.3, -0.7);
  const Eigen::Rotation2Dd r60(std::numbers::pi / 3);
  for (const auto& [value, model] : EnumNames(HopgCurrentModel{})) {
    s.model = value;
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.4, 0.9), Eigen::Vector2d(-3.1, 2.2)}) {
      const double i0 = SampleCurrent(s, p(0), p(1));
      const Eigen::Vector2d q1 = p + 3.0 * a1 - 2.0 * a2, q2 = o + r60 * (p - o);
      EXPECT_NEAR(SampleCurrent(s, q1(0), q1(1)), i0, 1e-9 * i0) << model;
      EXPECT_NEAR(SampleCurrent(s, q2(0), q2(1)), i0, 1e-9 * i0) << model;
    }
  }
}

TEST(SampleCurrent, OnTopOfAnAtomEqualsTheDirectSumOverAWideLatticePatch) {
  HopgSurfaceOptions s;
  for (const auto& [value, model] : EnumNames(HopgCurrentModel{})) {
    s.model = value;
    double sum = 0.0;  // sum over |i|, |j| <= 20 (terms beyond ~10 A are < 1e-9)
    for (int i = -20; i <= 20; ++i) {
      for (int j = -20; j <= 20; ++j) {
        const double r = std::hypot(i * kD + j * kD / 2.0, j * kRowHeight);
        sum += model == "gaussian"
                   ? std::exp(-r * r / (2.0 * s.bump_width_angstrom * s.bump_width_angstrom))
                   : std::exp(-2.0 * s.decay_per_angstrom *
                              (std::hypot(r, s.tip_height_angstrom) - s.tip_height_angstrom));
      }
    }
    // Terms left out by the cut-off are < 1e-9 each, a few hundred of them at most.
    EXPECT_NEAR(SampleCurrent(s, 0.0, 0.0), sum, 1e-6) << model;
    // An atom site is a maximum, the hollow site (triangle centre) the minimum.
    const double bridge = SampleCurrent(s, kD / 2.0, 0.0);
    const double hollow = SampleCurrent(s, kD / 2.0, kRowHeight / 3.0);
    EXPECT_GT(sum, bridge) << model;
    EXPECT_GT(bridge, hollow) << model;
  }
}

TEST(ForwardScanMask, MarksTheSamplesWhereDesiredXIncreases) {
  Eigen::VectorXd x(8);
  x << 0, 1, 2, 3, 2, 1, 0, 1;
  const std::vector<bool> expected = {true, true, true, false, false, false, true, true};
  EXPECT_EQ(ForwardScanMask(x), expected);
  EXPECT_THROW(ForwardScanMask(Eigen::VectorXd::Zero(1)), InputError);
}

TEST(FormImage, AveragesThePixelSamplesAndFillsEmptyPixelsFromTheNearestOne) {
  // One forward line along the top row of an 8 x 8 grid over [0, 8]^2, two samples per pixel
  // with currents c and c + 1 in column c: mean c + 0.5; the 7 empty rows copy the row above.
  Eigen::VectorXd x(16), y = Eigen::VectorXd::Constant(16, 7.5), cur(16);
  for (int k = 0; k < 16; ++k) {
    x(k) = 0.25 + 0.5 * k;
    cur(k) = (k / 2) + (k % 2);
  }
  x(15) = 7.9;  // still increasing; the last sample counts as forward
  ImageOptions o;
  o.pixels_x = 8;
  o.pixels_y = 8;
  o.auto_area = false;
  o.area_x_angstrom = {0.0, 8.0};
  o.area_y_angstrom = {0.0, 8.0};
  const StmImage img = FormImage(x, y, cur, o);
  EXPECT_EQ(img.samples_used, 16);
  EXPECT_EQ(img.filled_pixels, 56);
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 8; ++c) {
      EXPECT_DOUBLE_EQ(img.current.at<double>(r, c), c + 0.5) << r << "," << c;
      EXPECT_EQ(img.counts.at<int>(r, c), r == 0 ? 2 : 0);
    }
  }
  EXPECT_DOUBLE_EQ(img.PixelToDesired(0, 0)(0), 0.5);
  EXPECT_DOUBLE_EQ(img.PixelToDesired(0, 0)(1), 7.5);
}

TEST(FormImage, AutoAreaPutsTheOutermostPixelCentresOnTheExtremeSamples) {
  const Raster r = MakeRaster(10.0, 11, 31);
  ImageOptions o;
  o.pixels_x = 11;
  o.pixels_y = 11;
  const StmImage img = FormImage(r.x, r.y, Eigen::VectorXd::Ones(r.x.size()), o);
  EXPECT_DOUBLE_EQ(img.x_min, -0.5);
  EXPECT_DOUBLE_EQ(img.x_max, 10.5);
  EXPECT_DOUBLE_EQ(img.y_max, 10.5);
  EXPECT_EQ(img.filled_pixels, 0);  // one scan line per row
  EXPECT_EQ(img.samples_used, 11 * 31);
}

TEST(FormImage, BadInputThrowsInputError) {
  const Raster r = MakeRaster(10.0, 11, 31);
  Eigen::VectorXd cur = Eigen::VectorXd::Ones(r.x.size());
  EXPECT_THROW(FormImage(r.x, r.y.head(10), cur), InputError);
  cur(5) = std::nan("");
  EXPECT_THROW(FormImage(r.x, r.y, cur), InputError);
  ImageOptions o;
  o.pixels_x = 2;
  EXPECT_THROW(FormImage(r.x, r.y, Eigen::VectorXd::Ones(r.x.size()), o), InputError);
  HopgSurfaceOptions s;
  s.bump_width_angstrom = 0.0;
  EXPECT_THROW(SampleCurrent(s, 0.0, 0.0), InputError);
}

// Nearest-neighbour pairs among `atoms` (brute force: pairs at distance d).
int NeighbourPairs(const Eigen::Matrix2Xd& atoms) {
  int n = 0;
  for (Eigen::Index a = 0; a < atoms.cols(); ++a) {
    for (Eigen::Index b = a + 1; b < atoms.cols(); ++b) {
      if (std::abs((atoms.col(a) - atoms.col(b)).norm() - kD) < 1e-9) ++n;
    }
  }
  return n;
}

TEST(StmImage, PerfectTrackingGivesTheLatticeSpacingAndTheTrueAtomsAndPairs) {
  HopgSurfaceOptions surface;
  surface.offset_angstrom = {0.5, 0.5};  // no atom within kCentreTol of the margin lines
  const Raster r = StandardRaster();
  const StmImage img = SimulateStmImage(r.x, r.y, r.x, r.y, surface, RasterImageOptions());
  EXPECT_EQ(img.filled_pixels, 0);
  AtomDetectionOptions det;
  const Eigen::Matrix2Xd centres = DetectAtoms(img, det);
  const auto s = AtomSpacingStatistics(centres);
  EXPECT_NEAR(s.mu_d_angstrom, kD, kMeanTol);
  EXPECT_LT(s.sigma_d_angstrom, kCentreTol);
  EXPECT_LT(s.delta_max_angstrom, kSpacingTol);
  // Detected atoms = lattice atoms inside the border margin (with no atom near its lines).
  const double lo = img.x_min + det.border_margin_angstrom, hi = img.x_max - det.border_margin_angstrom;
  const auto truth = LatticeAtoms(surface, lo, hi, lo, hi);
  ASSERT_EQ(truth.cols(), LatticeAtoms(surface, lo + kCentreTol, hi - kCentreTol, lo + kCentreTol, hi - kCentreTol).cols());
  ASSERT_EQ(truth.cols(), LatticeAtoms(surface, lo - kCentreTol, hi + kCentreTol, lo - kCentreTol, hi + kCentreTol).cols());
  EXPECT_EQ(s.atoms, truth.cols());
  EXPECT_EQ(s.pairs, NeighbourPairs(truth));
}

TEST(StmImage, AnXGainErrorOfTenPercentCompressesTheImageAsTheClosedFormSays) {
  // x_actual = 1.1 x_desired: an atom at actual x appears at desired x / 1.1. With a_1 along x
  // the three spacings become l1 = d / 1.1 (a_1) and l2 = hypot(d / 2.2, d sqrt(3) / 2) (a_2 and
  // a_2 - a_1), so delta_max = max(|l1 - d|, |l2 - d|) = d - l1.
  const double g = 1.1;
  const double l1 = kD / g, l2 = std::hypot(kD / (2.0 * g), kRowHeight);
  HopgSurfaceOptions surface;
  surface.offset_angstrom = {0.5, 0.5};  // no atom within kCentreTol of the margin lines
  const Raster r = StandardRaster();
  const StmImage img = SimulateStmImage(r.x, r.y, g * r.x, r.y, surface, RasterImageOptions());
  const Eigen::Matrix2Xd centres = DetectAtoms(img);
  const auto s = AtomSpacingStatistics(centres);
  ASSERT_GT(s.pairs, 300);
  // Classify pairs by direction: |dy| < d/4 is the a_1 family.
  double sum1 = 0.0, sum2 = 0.0;
  int n1 = 0, n2 = 0;
  for (const auto& p : s.pair_list) {
    const double dy = centres(1, p.j) - centres(1, p.i);
    if (std::abs(dy) < kD / 4.0) { sum1 += p.distance; ++n1; } else { sum2 += p.distance; ++n2; }
    EXPECT_NEAR(p.distance, std::abs(dy) < kD / 4.0 ? l1 : l2, kSpacingTol);
  }
  EXPECT_NEAR(sum1 / n1, l1, kMeanTol);
  EXPECT_NEAR(sum2 / n2, l2, kMeanTol);
  EXPECT_NEAR(s.mu_d_angstrom, (n1 * l1 + n2 * l2) / (n1 + n2), kMeanTol);
  EXPECT_NEAR(s.delta_max_angstrom, std::max(std::abs(l1 - kD), std::abs(l2 - kD)), kSpacingTol);
  EXPECT_NEAR(s.delta_max_ratio, s.delta_max_angstrom / kD, 1e-12);
}

TEST(StmImage, ARotatedLatticeHasTheSameMeanSpacing) {
  const Raster r = StandardRaster();
  for (double deg : {17.0, 30.0, 47.5}) {
    HopgSurfaceOptions surface;
    surface.rotation_deg = deg;
    surface.offset_angstrom = {0.2, 0.9};
    const StmImage img = SimulateStmImage(r.x, r.y, r.x, r.y, surface, RasterImageOptions());
    const auto s = AtomSpacingStatistics(DetectAtoms(img));
    EXPECT_NEAR(s.mu_d_angstrom, kD, kMeanTol) << deg;
    EXPECT_LT(s.delta_max_angstrom, kSpacingTol) << deg;
    EXPECT_GT(s.pairs, 300) << deg;
  }
}

TEST(StmImage, TheTunnelingCurrentModelGivesTheSameSpacingAsTheGaussianOne) {
  const Raster r = StandardRaster();
  HopgSurfaceOptions surface;
  surface.model = HopgCurrentModel::kTunneling;
  surface.rotation_deg = 23.0;
  const StmImage img = SimulateStmImage(r.x, r.y, r.x, r.y, surface, RasterImageOptions());
  const auto s = AtomSpacingStatistics(DetectAtoms(img));
  EXPECT_NEAR(s.mu_d_angstrom, kD, kMeanTol);
  EXPECT_LT(s.delta_max_angstrom, kSpacingTol);
  EXPECT_GT(s.pairs, 300);
}

}  // namespace
}  // namespace spm::sim
