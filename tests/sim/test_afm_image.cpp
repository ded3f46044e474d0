// Simulated AFM images along a measured x trajectory (Aridogan, Shan & Leang 2009, Sec. 5.1,
// Fig. 14): the calibration grating against its formula, the remap sampling against the
// analytic heights where the samples fall on raster pixel centres, images of an offset and a
// delayed trajectory against the shifted grating, and SSIM (Wang et al. 2004) against closed
// forms and a direct windowed sum.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <random>

#include "spm/sim/afm_image.h"

namespace spm::sim {
namespace {

// The scan of the paper at 25 Hz sampled at 10 kHz: N = 400 samples per period, a +-25 um
// triangle rising and falling 0.25 um per sample.
constexpr double kTs = 1e-4;
constexpr int kN = 400;
constexpr double kAmp = 25.0;
constexpr double kStep = 4.0 * kAmp / kN;  // um per sample
// Positions and heights are sums of a few exactly representable numbers (multiples of 0.25 um,
// heights 0 and -200 nm): rounding of one or two operations on values up to 200.
constexpr double kRoundTol = 1e-12;
constexpr double kRmsTol = 1e-9;  // sqrt of a mean of 10^4 squares of 200 nm steps

// Triangle x_ref[k] of period kN through -kAmp at k = phase (rising first), for any integer k.
double Tri(long k, long phase) {
  long m = (k - phase) % kN;
  if (m < 0) m += kN;
  return m <= kN / 2 ? -kAmp + kStep * m : kAmp - kStep * (m - kN / 2);
}
Eigen::VectorXd Triangle(int periods, long phase, long delay = 0, double offset = 0.0) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(periods) * kN);
  for (Eigen::Index k = 0; k < x.size(); ++k) x(k) = Tri(k - delay, phase) + offset;
  return x;
}

// Independent pit indicator of the default grating (pits of side 5 um centred on the 10 um
// lattice through the origin, 200 nm deep): nm.
double Pit(double x, double y) {
  auto in = [](double u) { return std::abs(u - 10.0 * std::round(u / 10.0)) < 2.5; };
  return in(x) && in(y) ? -200.0 : 0.0;
}
// Distance from (x, y) to the nearest pit wall line (x or y = +-2.5 mod 10), um.
double WallDistance(double x, double y) {
  auto d = [](double u) {
    const double m = u - 10.0 * std::floor(u / 10.0);  // [0, 10)
    return std::min({std::abs(m - 2.5), std::abs(m - 7.5), std::abs(m + 2.5), std::abs(m - 12.5)});
  };
  return std::min(d(x), d(y));
}

// With 100 x 100 pixels over +-25 um the pixel centres x_j = -24.75 + 0.5 j and line centres
// y_l = 24.75 - 0.5 l fall on the centres of the default raster (0.1 um from -25.6), so bilinear
// sampling there returns raster values, which are the formula's (point sampled).
AfmScanOptions OnRasterCentres() {
  AfmScanOptions o;
  o.lines = 100;
  o.pixels = 100;
  return o;
}
double PixelX(int j) { return -24.75 + 0.5 * j; }
double LineY(int l) { return 24.75 - 0.5 * l; }

// The image equals h(x_j + shift, y_l) at every pixel.
::testing::AssertionResult EqualsShiftedGrating(const cv::Mat& img, double shift) {
  for (int l = 0; l < img.rows; ++l) {
    for (int j = 0; j < img.cols; ++j) {
      const double want = Pit(PixelX(j) + shift, LineY(l));
      if (img.at<double>(l, j) != want) {
        return ::testing::AssertionFailure() << "pixel (" << l << ", " << j << ") = " << img.at<double>(l, j)
                                             << ", h = " << want;
      }
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(Grating, TheRasterHoldsTheFormulaAtEveryPixelCentre) {
  const GratingOptions o;
  const Grating g = MakeGrating(o);
  ASSERT_EQ(g.height_nm.rows, 512);
  ASSERT_EQ(g.height_nm.cols, 512);
  EXPECT_DOUBLE_EQ(g.pixel_um, 0.1);
  EXPECT_DOUBLE_EQ(g.x_min_um, -25.6);
  EXPECT_DOUBLE_EQ(g.y_max_um, 25.6);
  int pits = 0;
  for (int r = 0; r < 512; ++r) {
    for (int c = 0; c < 512; ++c) {
      const double x = -25.55 + 0.1 * c, y = 25.55 - 0.1 * r;
      ASSERT_EQ(g.height_nm.at<double>(r, c), Pit(x, y)) << r << ", " << c;
      ASSERT_EQ(GratingHeight(o, x, y), Pit(x, y));
      pits += Pit(x, y) < 0.0;
    }
  }
  // In each axis the pit intervals inside +-25.6 um are (-22.5, -17.5), ..., (17.5, 22.5): five
  // of 5 um, 50 pixel centres each (none on a wall), so 250 x 250 raster pixels lie in pits.
  EXPECT_EQ(pits, 250 * 250);
}

TEST(Grating, InvalidOptionsAreRejected) {
  GratingOptions o;
  o.pit_width_um = 10.0;
  EXPECT_THROW(MakeGrating(o), InputError);
  o = {};
  o.depth_nm = 0.0;
  EXPECT_THROW(MakeGrating(o), InputError);
  EXPECT_THROW(GratingHeight(GratingOptions{}, std::nan(""), 0.0), InputError);
}

TEST(AfmImage, TheIdealImageIsTheGratingAtThePixelPositions) {
  const Grating g = MakeGrating();
  const Eigen::VectorXd x_ref = Triangle(100, 0);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, OnRasterCentres());
  EXPECT_EQ(L.period_samples, kN);
  EXPECT_DOUBLE_EQ(L.x_min_um, -25.0);
  EXPECT_DOUBLE_EQ(L.x_max_um, 25.0);
  for (int p : {1, 2}) {
    const AfmImage ideal = SimulateAfmImage(g, L, p, x_ref, x_ref);
    EXPECT_TRUE(EqualsShiftedGrating(ideal.height_nm, 0.0)) << "pass " << p;
    EXPECT_EQ(ideal.outside_pixels, 0);
    EXPECT_EQ(ideal.max_error_um, 0.0);
  }
}

TEST(AfmImage, AtThePaperSizeTheIdealImageIsTheGratingAwayFromThePitWalls) {
  // 200 x 200 pixels of 0.25 um do not fall on raster centres; bilinear sampling mixes the four
  // neighbouring raster pixels (within 0.1 um), so further than 0.1 um from a wall the value is
  // the formula's.
  const Grating g = MakeGrating();
  const Eigen::VectorXd x_ref = Triangle(200, 0);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, AfmScanOptions{});
  const AfmImage ideal = SimulateAfmImage(g, L, 1, x_ref, x_ref);
  ASSERT_EQ(ideal.height_nm.rows, 200);
  ASSERT_EQ(ideal.height_nm.cols, 200);
  int checked = 0;
  for (int l = 0; l < 200; ++l) {
    for (int j = 0; j < 200; ++j) {
      const double x = -24.875 + 0.25 * j, y = 24.875 - 0.25 * l;
      if (WallDistance(x, y) <= 0.1 + kRoundTol) continue;
      ASSERT_EQ(ideal.height_nm.at<double>(l, j), Pit(x, y)) << l << ", " << j;
      ++checked;
    }
  }
  EXPECT_GT(checked, 200 * 200 / 2);
}

TEST(AfmImage, AnIdealTrajectoryReproducesTheIdealImageExactly) {
  const Grating g = MakeGrating();
  const Eigen::VectorXd x_ref = Triangle(200, 0);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, AfmScanOptions{});
  const Eigen::VectorXd x = x_ref;  // a controller that tracks perfectly
  for (int p : {1, 2}) {
    const AfmImage ideal = SimulateAfmImage(g, L, p, x_ref, x_ref);
    const AfmImage img = SimulateAfmImage(g, L, p, x_ref, x);
    EXPECT_EQ(cv::norm(img.height_nm, ideal.height_nm, cv::NORM_INF), 0.0);
    const ImageDistortion d = CompareImages(ideal.height_nm, img.height_nm);
    EXPECT_EQ(d.rms_nm, 0.0);
    EXPECT_EQ(d.ssim, 1.0);
  }
}

TEST(AfmImage, AConstantOffsetShiftsBothPassesByTheOffset) {
  const Grating g = MakeGrating();
  const double offset = 0.5;  // one image pixel, five raster pixels
  const Eigen::VectorXd x_ref = Triangle(100, 0);
  const Eigen::VectorXd x = Triangle(100, 0, 0, offset);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, OnRasterCentres());
  // RMS from the formula: the pixels whose pit membership changes under the shift.
  double ss = 0.0;
  for (int l = 0; l < 100; ++l) {
    for (int j = 0; j < 100; ++j) {
      const double dh = Pit(PixelX(j) + offset, LineY(l)) - Pit(PixelX(j), LineY(l));
      ss += dh * dh;
    }
  }
  const double rms = std::sqrt(ss / (100.0 * 100.0));
  ASSERT_GT(rms, 0.0);
  for (int p : {1, 2}) {
    const AfmImage img = SimulateAfmImage(g, L, p, x_ref, x);
    EXPECT_TRUE(EqualsShiftedGrating(img.height_nm, offset)) << "pass " << p;
    EXPECT_NEAR(img.max_error_um, offset, kRoundTol);
    const AfmImage ideal = SimulateAfmImage(g, L, p, x_ref, x_ref);
    EXPECT_NEAR(CompareImages(ideal.height_nm, img.height_nm).rms_nm, rms, kRmsTol);
  }
}

TEST(AfmImage, ADelayShiftsTheTraceLeftAndTheRetraceRightBySlopeTimesDelay) {
  // x(t) = x_ref(t - d T_s): on the rising stroke x = x_ref - d kStep, on the falling one
  // x = x_ref + d kStep, except within d samples after a turnaround (pixel 0 of each pass).
  const Grating g = MakeGrating();
  const int delay = 2;
  const double shift = delay * kStep;  // 0.5 um
  const Eigen::VectorXd x_ref = Triangle(100, 0);
  const Eigen::VectorXd x = Triangle(100, 0, delay);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, OnRasterCentres());
  const AfmImage trace = SimulateAfmImage(g, L, 1, x_ref, x);
  const AfmImage retrace = SimulateAfmImage(g, L, 2, x_ref, x);
  for (int l = 0; l < 100; ++l) {
    for (int j = 1; j < 100; ++j) {
      ASSERT_EQ(trace.height_nm.at<double>(l, j), Pit(PixelX(j) - shift, LineY(l))) << l << ", " << j;
      ASSERT_EQ(retrace.height_nm.at<double>(l, j - 1), Pit(PixelX(j - 1) + shift, LineY(l))) << l << ", " << j;
    }
  }
  // The largest error of a delayed triangle is the slope times the delay (mid-stroke).
  EXPECT_NEAR(trace.max_error_um, shift, kRoundTol);
  EXPECT_NEAR(retrace.max_error_um, shift, kRoundTol);
}

TEST(AfmImage, ThePeriodNeedNotStartAtATurnaround) {
  // A record starting at x = 0 rising (as spm-rc's triangles, the paper's start at x = 0) holds
  // each stroke split across the period boundary; with periodic tracking the images equal those
  // of a record starting at the turnaround.
  const Grating g = MakeGrating();
  const long phase = -kN / 4;  // x_ref[0] = 0, rising
  const Eigen::VectorXd x_ref = Triangle(100, phase);
  ASSERT_NEAR(x_ref(0), 0.0, kRoundTol);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, OnRasterCentres());
  for (int p : {1, 2}) {
    EXPECT_TRUE(EqualsShiftedGrating(SimulateAfmImage(g, L, p, x_ref, x_ref).height_nm, 0.0));
    EXPECT_TRUE(EqualsShiftedGrating(SimulateAfmImage(g, L, p, x_ref, Triangle(100, phase, 0, -0.5)).height_nm, -0.5));
  }
}

TEST(AfmImage, FramesTakeTheSecondPassFromTheNextLinesPeriods) {
  // A transient that decays before period 100: frame 1 is distorted, frame 2 ideal.
  const Grating g = MakeGrating();
  AfmScanOptions o = OnRasterCentres();
  o.passes = AfmScanPasses::kFrames;
  const Eigen::VectorXd x_ref = Triangle(200, 0);
  Eigen::VectorXd x = x_ref;
  x.head(50 * kN).array() += 0.5;
  const ScanLayout L = MakeScanLayout(x_ref, kTs, o);
  EXPECT_EQ(L.samples_used, 200 * kN);
  const AfmImage first = SimulateAfmImage(g, L, 1, x_ref, x);
  const AfmImage second = SimulateAfmImage(g, L, 2, x_ref, x);
  EXPECT_TRUE(EqualsShiftedGrating(second.height_nm, 0.0));
  EXPECT_TRUE(EqualsShiftedGrating(first.height_nm(cv::Rect(0, 0, 100, 50)), 0.5));
  for (int l = 50; l < 100; ++l) {
    for (int j = 0; j < 100; ++j) ASSERT_EQ(first.height_nm.at<double>(l, j), Pit(PixelX(j), LineY(l)));
  }
  EXPECT_THROW(MakeScanLayout(Triangle(150, 0), kTs, o), InputError);  // needs 2 x 100 periods
}

TEST(AfmImage, BadScansAreRejected) {
  const Eigen::VectorXd x_ref = Triangle(200, 0);
  AfmScanOptions o;
  // Too few rows for 200 lines.
  EXPECT_THROW(MakeScanLayout(Triangle(199, 0), kTs, o), InputError);
  try {
    MakeScanLayout(Triangle(199, 0), kTs, o);
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("too few rows for the requested lines"), std::string::npos) << e.what();
  }
  // A period of 333.3 samples.
  o.scan_hz = 30.0;
  EXPECT_THROW(MakeScanLayout(x_ref, kTs, o), InputError);
  o = {};
  // x_ref not periodic.
  Eigen::VectorXd drift = x_ref;
  drift(kN * 150 + 7) += 0.1;
  EXPECT_THROW(MakeScanLayout(drift, kTs, o), InputError);
  // Not a triangle: a level crossed twice by the rising stroke (a notch in every period).
  Eigen::VectorXd notch = x_ref;
  for (int p = 0; p < 200; ++p) notch(p * kN + 100) -= 3.0;
  EXPECT_THROW(MakeScanLayout(notch, kTs, o), InputError);
  // NaN.
  Eigen::VectorXd bad = x_ref;
  bad(5) = std::nan("");
  EXPECT_THROW(MakeScanLayout(bad, kTs, o), InputError);
  const ScanLayout L = MakeScanLayout(x_ref, kTs, o);
  EXPECT_THROW(SimulateAfmImage(MakeGrating(), L, 1, x_ref, bad), InputError);
  EXPECT_THROW(SimulateAfmImage(MakeGrating(), L, 3, x_ref, x_ref), InputError);
}

// Direct SSIM of Wang et al. (2004): Gaussian weights w(u, v) = exp(-(u^2 + v^2) / (2 1.5^2)),
// normalised over the 11 x 11 window, weighted statistics per window wholly inside the image,
// mean of the index map.
double DirectSsim(const cv::Mat& a, const cv::Mat& b, double L) {
  double w[11][11], sum = 0.0;
  for (int u = 0; u < 11; ++u) {
    for (int v = 0; v < 11; ++v) sum += w[u][v] = std::exp(-((u - 5.0) * (u - 5.0) + (v - 5.0) * (v - 5.0)) / 4.5);
  }
  const double c1 = (0.01 * L) * (0.01 * L), c2 = (0.03 * L) * (0.03 * L);
  double total = 0.0;
  int windows = 0;
  for (int r = 5; r + 5 < a.rows; ++r) {
    for (int c = 5; c + 5 < a.cols; ++c) {
      double ma = 0, mb = 0;
      for (int u = 0; u < 11; ++u) {
        for (int v = 0; v < 11; ++v) {
          ma += w[u][v] / sum * a.at<double>(r + u - 5, c + v - 5);
          mb += w[u][v] / sum * b.at<double>(r + u - 5, c + v - 5);
        }
      }
      double saa = 0, sbb = 0, sab = 0;
      for (int u = 0; u < 11; ++u) {
        for (int v = 0; v < 11; ++v) {
          const double da = a.at<double>(r + u - 5, c + v - 5) - ma, db = b.at<double>(r + u - 5, c + v - 5) - mb;
          saa += w[u][v] / sum * da * da;
          sbb += w[u][v] / sum * db * db;
          sab += w[u][v] / sum * da * db;
        }
      }
      total += (2 * ma * mb + c1) * (2 * sab + c2) / ((ma * ma + mb * mb + c1) * (saa + sbb + c2));
      ++windows;
    }
  }
  return total / windows;
}

cv::Mat RandomImage(int rows, int cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 200.0);
  cv::Mat m(rows, cols, CV_64FC1);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m.at<double>(r, c) = u(gen);
  }
  return m;
}

// Rounding of the two evaluations (E[a^2] - mu^2 against sums of squared deviations) on data of
// magnitude 200: far below 1e-10.
constexpr double kSsimTol = 1e-10;

TEST(Ssim, AnImageIsPerfectlySimilarToItself) {
  const cv::Mat a = RandomImage(40, 37, 1);
  EXPECT_EQ(Ssim(a, a, 200.0), 1.0);
}

TEST(Ssim, ConstantImagesGiveTheLuminanceTermInClosedForm) {
  // sigma terms vanish: SSIM = (2 m1 m2 + C1) / (m1^2 + m2^2 + C1), C1 = (0.01 L)^2.
  const double m1 = 3.0, m2 = 4.5, L = 10.0, c1 = 0.01 * 0.01 * L * L;
  const cv::Mat a(20, 20, CV_64FC1, cv::Scalar(m1)), b(20, 20, CV_64FC1, cv::Scalar(m2));
  EXPECT_NEAR(Ssim(a, b, L), (2 * m1 * m2 + c1) / (m1 * m1 + m2 * m2 + c1), kSsimTol);
}

TEST(Ssim, EqualsADirectWindowedSumOnRandomImages) {
  const cv::Mat a = RandomImage(24, 31, 2);
  cv::Mat b = RandomImage(24, 31, 3);
  b = 0.6 * a + 0.4 * b;  // correlated
  EXPECT_NEAR(Ssim(a, b, 200.0), DirectSsim(a, b, 200.0), kSsimTol);
  const cv::Mat shifted = a + 25.0;  // constant offset: structure kept, luminance changed
  EXPECT_NEAR(Ssim(a, shifted, 200.0), DirectSsim(a, shifted, 200.0), kSsimTol);
  EXPECT_LT(Ssim(a, shifted, 200.0), 1.0);
}

TEST(Ssim, CompareImagesGivesTheOffsetAsRms) {
  const cv::Mat a = RandomImage(30, 30, 4);
  const ImageDistortion d = CompareImages(a, a - 7.5);
  EXPECT_NEAR(d.rms_nm, 7.5, kRoundTol);
  double lo, hi;
  cv::minMaxLoc(a, &lo, &hi);
  EXPECT_NEAR(d.ssim, DirectSsim(a, a - 7.5, hi - lo), kSsimTol);
}

TEST(Ssim, BadImagesAreRejected) {
  const cv::Mat a = RandomImage(20, 20, 5);
  EXPECT_THROW(Ssim(a, RandomImage(20, 21, 6), 1.0), InputError);
  EXPECT_THROW(Ssim(RandomImage(10, 20, 6), RandomImage(10, 20, 7), 1.0), InputError);
  EXPECT_THROW(Ssim(a, a, 0.0), InputError);
  cv::Mat n = a.clone();
  n.at<double>(3, 3) = std::nan("");
  EXPECT_THROW(Ssim(a, n, 1.0), InputError);
  EXPECT_THROW(CompareImages(cv::Mat(20, 20, CV_64FC1, cv::Scalar(1.0)), a), InputError);  // zero range
}

}  // namespace
}  // namespace spm::sim
