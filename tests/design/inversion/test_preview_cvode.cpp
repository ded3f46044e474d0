// CVODE cross-check of the time-domain preview engine (Zou & Devasia eqs. (19)-(21), Fig. 7):
// the outputs y_opt = G u_opt and y~(T_p) = G u~(T_p) that the engine computes by exact
// first-order-hold discretization are recomputed by integrating G with SUNDIALS CVODE (BDF,
// tight tolerances) from rest over enough periods for the transient to die out.
#include <gtest/gtest.h>

#include <iostream>

#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/sim/conversions.h"
#include "spm/sim/cvode_simulator.h"
#include "test_plants.h"

namespace spm::design {
namespace {


// Periods simulated before the compared one: the slowest pole of G_x has Re = -0.188 rad/ms
// (time constant 5.3 ms); 16 periods of 4 ms leave e^{-0.188 * 60} ~ 1e-5 of the transient.
constexpr int kSettlePeriods = 16;

// The engine holds u linearly between samples (FOH), the simulator holds it constant (ZOH). The
// input is therefore upsampled kUpsample times by linear interpolation before CVODE sees it, which
// leaves a ZOH-vs-FOH difference of about half a fine sample of delay, |dy| <= (h_fine/2) max|y'|.
// The tolerance is that bound with a factor 2 of margin plus the transient left (1e-4 of max|y|).
constexpr int kUpsample = 8;
double HoldBound(const Eigen::VectorXd& y, double h) {
  double max_slope = 0.0;
  for (Eigen::Index k = 1; k < y.size(); ++k) max_slope = std::max(max_slope, std::abs(y(k) - y(k - 1)) / h);
  return 2.0 * 0.5 * (h / kUpsample) * max_slope + 1e-4 * y.cwiseAbs().maxCoeff();
}

/// Max |y_cvode - y_engine| over the last period, y_cvode from G driven by `u` repeated.
double CvodeMismatch(const sim::StateSpace& g, const Eigen::VectorXd& u, const Eigen::VectorXd& y, double h) {
  const Eigen::Index n = u.size();
  Eigen::VectorXd u_fine(n * kUpsample);  // periodic linear interpolation of u
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int j = 0; j < kUpsample; ++j) {
      const double w = static_cast<double>(j) / kUpsample;
      u_fine(k * kUpsample + j) = (1.0 - w) * u(k) + w * u((k + 1) % n);
    }
  }
  const Eigen::Index nf = u_fine.size();
  Eigen::MatrixXd u_long(nf * (kSettlePeriods + 1), 1);
  for (int p = 0; p <= kSettlePeriods; ++p) u_long.block(p * nf, 0, nf, 1) = u_fine;
  sim::ContinuousSimulatorOptions options;
  options.rel_tol = 1e-10;
  options.abs_tol = 1e-12;
  sim::ContinuousSimulator simulator(g, nullptr, options);
  const auto r = simulator.Simulate(u_long, h / kUpsample);
  EXPECT_TRUE(r.Ok()) << r.solver_message;
  double worst = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    worst = std::max(worst, std::abs(r.y(kSettlePeriods * nf + k * kUpsample, 0) - y(k)));
  }
  return worst;
}

TEST(PreviewCvodeCrossCheck, OptimalAndFinitePreviewOutputsAgreeWithCvodeIntegration) {
  const sim::StateSpace g = sim::ZpkToStateSpace(test::StmModelX());
  const OptimalInverse inv = DesignOptimalInverse(g, ZouDevasiaWeights(WeightOptions{}), 1.0 / 400.0);
  const StableUnstableSplit split = SplitStableUnstable(inv.g_opt);
  TrajectoryOptions t;
  t.samples_per_period = 400;  // h = 10 us (x 8 upsampled for CVODE): a fast test
  const SampledSignal y_d = RasterScan(t).x;
  const PreviewEngine engine(g, split, y_d);

  const double h = y_d.h_ms;
  const double mismatch = CvodeMismatch(g, engine.UOpt(), engine.YOpt(), h);
  std::cout << "[ diag ] y_opt: CVODE mismatch " << mismatch << " A, hold bound " << HoldBound(engine.YOpt(), h)
            << " A, max |y_opt| " << engine.YOpt().cwiseAbs().maxCoeff() << " A\n";
  EXPECT_LE(mismatch, HoldBound(engine.YOpt(), h));
  for (double tp_ms : {4.0, 0.26}) {  // two of the Fig. 7 cases
    const auto finite = engine.Evaluate(tp_ms);
    EXPECT_LE(CvodeMismatch(g, finite.u, finite.y, h), HoldBound(finite.y, h)) << "T_p = " << tp_ms << " ms";
  }
}

}  // namespace
}  // namespace spm::design
