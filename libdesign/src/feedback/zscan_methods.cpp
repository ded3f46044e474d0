#include "spm/design/feedback/zscan_methods.h"

#include <cmath>
#include <limits>
#include <memory>

#include "spm/design/feedback/rc_predicted_radius.h"
#include "spm/design/inversion/discrete_optimal_inverse.h"
#include "spm/design/inversion/discrete_preview.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

// Constant weights Q = 1, R_o = 1 at the model's sample time.
InverseWeights ConstantWeights(double ts_s) {
  InverseWeights w;
  w.R_o = sim::StaticGain(Eigen::MatrixXd::Ones(1, 1), ts_s);
  w.Q = sim::StaticGain(Eigen::MatrixXd::Ones(1, 1), ts_s);
  return w;
}

}  // namespace

sim::ZScanFeedforward PreviewFromPreviousLine(const sim::StateSpace& plant, const ZScanPreviewOptions& options,
                                              const Eigen::MatrixXd& height, int samples_per_line,
                                              ZScanPreviewInverse* info) {
  options.Validate();
  Require(options.preview_samples >= plant.input_delay_samples, "ZScanPreviewOptions::preview_samples",
          options.preview_samples, "preview_samples >= the plant's input delay");
  const DiscreteOptimalInverse inv = DesignDiscreteOptimalInverse(plant, ConstantWeights(plant.ts_s), options.rho);
  auto split = std::make_shared<StableUnstableSplit>(SplitInsideOutsideUnitCircle(inv.g1_opt));
  if (info) *info = {inv.delay_samples, static_cast<int>(inv.unstable_poles.size()), split->sylvester_residual};
  const int n = samples_per_line, m = options.preview_samples;
  return [plant, split, height, n, m](int line) -> Eigen::VectorXd {
    Eigen::VectorXd u_ff = Eigen::VectorXd::Zero(n + 1);
    if (line == 0) return u_ff;
    SampledSignal y_d;
    y_d.h_ms = plant.ts_s;  // the engine's time unit is the model's (seconds here)
    y_d.values = sim::ZScanLineReference(height, line - 1, n).head(n);
    y_d.periodic = true;
    const DiscretePreviewEngine engine(plant, *split, y_d, /*with_output=*/false);  // u~ only
    u_ff.head(n) = engine.Input(m);
    u_ff(n) = u_ff(0);
    return u_ff;
  };
}

sim::ZScanResult SimulateRcZScan(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc,
                                 const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing, int samples_per_line) {
  rc.ValidateFor(samples_per_line, plant.ts_s);
  const sim::StateSpace T = PidLoopStateSpace(plant, pid);
  const RcStability st = ExactStabilityFromPrediction(T, MakeRcParameters(rc, samples_per_line, plant.ts_s));
  if (!st.stable) {
    sim::ZScanResult res;
    res.samples_per_line = samples_per_line;
    res.spectral_radius = st.spectral_radius;
    res.e_rms = res.e_max = std::numeric_limits<double>::quiet_NaN();
    return res;
  }
  RcLoop loop(plant, pid, rc, samples_per_line);
  const double r0 = height(0, 0);
  auto line = [&](int, const Eigen::VectorXd& r) -> Eigen::VectorXd {
    const int n = samples_per_line;
    Eigen::VectorXd y(n + 1);
    for (int k = 0; k < n; ++k) y(k) = r0 + loop.Step(r(k) - r0);
    RcLoop peek = loop;
    y(n) = r0 + peek.Step(r(n) - r0);
    return y;
  };
  return sim::ScanWithLineSimulator(line, height, missing, samples_per_line, st.spectral_radius);
}

}  // namespace spm::design
