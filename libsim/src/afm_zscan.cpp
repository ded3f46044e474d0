#include "spm/sim/afm_zscan.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/simulate.h"

namespace spm::sim {

namespace {

// A line period must be a whole number of samples to this relative tolerance (the same rule as
// the x scans of MakeScanLayout).
constexpr double kWholePeriodTol = 1e-6;
// Fewest samples per line: a trace and a retrace need two each.
constexpr int kMinSamplesPerLine = 4;

void RequireLineSamples(int samples_per_line) {
  Require(samples_per_line >= kMinSamplesPerLine, "z scan: samples_per_line", samples_per_line,
          "at least 4 samples per line");
}

// Linear interpolation of v at fractional index q in [0, v.size() - 1].
double InterpolateAt(const Eigen::Ref<const Eigen::VectorXd>& v, double q) {
  const auto k = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(q)), v.size() - 2);
  const double f = q - static_cast<double>(k);
  return v(k) + f * (v(k + 1) - v(k));
}

}  // namespace

int LinePeriodSamples(double line_rate_hz, double sample_time_s) {
  Require(line_rate_hz > 0.0 && std::isfinite(line_rate_hz), "z scan: line_rate_hz", line_rate_hz, "line rate > 0");
  Require(sample_time_s > 0.0 && std::isfinite(sample_time_s), "z scan: sample_time_s", sample_time_s,
          "sample time > 0");
  const double n = 1.0 / (line_rate_hz * sample_time_s);
  const double whole = std::round(n);
  if (!(std::abs(n - whole) <= kWholePeriodTol * n)) {
    throw InputError("line period not a whole number of samples", "z scan: line_rate_hz",
                     fmt::format("{} Hz (1 / (f T_s) = {:.9g} samples at T_s = {} s)", line_rate_hz, n, sample_time_s));
  }
  Require(whole >= kMinSamplesPerLine && whole <= std::numeric_limits<int>::max(), "z scan: line_rate_hz",
          fmt::format("{} Hz ({} samples per line)", line_rate_hz, whole), "at least 4 samples per line");
  return static_cast<int>(whole);
}

StateSpace TrackingLoop(const StateSpace& plant, const StateSpace& law) {
  Require(plant.IsDiscrete() && plant.NumInputs() == 1 && plant.NumOutputs() == 1, "TrackingLoop: plant",
          fmt::format("{} inputs, {} outputs, ts_s {}", plant.NumInputs(), plant.NumOutputs(), plant.ts_s),
          "discrete SISO plant");
  Require(law.IsDiscrete() && law.NumInputs() == 2 && law.NumOutputs() == 1, "TrackingLoop: law",
          fmt::format("{} inputs, {} outputs, ts_s {}", law.NumInputs(), law.NumOutputs(), law.ts_s),
          "discrete law with inputs [r; y] and output u");
  // [r; v] -> y through K then G; v = y closes the loop (positive feedback into the y input).
  const StateSpace open = Series(law, plant);
  const StateSpace to_y_input = StaticGain((Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished(), plant.ts_s);
  StateSpace loop = Feedback(open, to_y_input, -1.0);
  loop.B = loop.B.col(0).eval();
  loop.D = loop.D.col(0).eval();
  return loop;
}

StateSpace ErrorFeedbackLaw(const StateSpace& controller) {
  Require(controller.IsDiscrete() && controller.NumInputs() == 1 && controller.NumOutputs() == 1,
          "ErrorFeedbackLaw: controller",
          fmt::format("{} inputs, {} outputs, ts_s {}", controller.NumInputs(), controller.NumOutputs(), controller.ts_s),
          "discrete SISO controller");
  return Series(StaticGain((Eigen::MatrixXd(1, 2) << 1.0, -1.0).finished(), controller.ts_s), controller);
}

double SpectralRadius(const Eigen::MatrixXd& A) {
  if (A.size() == 0) return 0.0;
  return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

Eigen::VectorXd ZScanLineReference(const Eigen::MatrixXd& height, int line, int samples_per_line) {
  RequireLineSamples(samples_per_line);
  const Eigen::Index rows = height.rows(), cols = height.cols();
  Require(cols >= 2, "z scan: image", cols, "at least 2 pixels per line");
  Require(line >= 0 && line < rows, "z scan: line", line, fmt::format("0 <= line < {}", rows));
  const double n = samples_per_line, span = static_cast<double>(cols - 1);
  Eigen::VectorXd r(samples_per_line + 1);
  // The row copied once: a row of the column-major image is strided, and the Ref<const VectorXd>
  // of InterpolateAt would copy it (allocate, copy, free) at every sample (issue 17: a fifth of
  // the afm_z_grating zscan stage).
  const Eigen::VectorXd row = height.row(line).transpose();
  for (int m = 0; m < samples_per_line; ++m) {
    const double s = m / n;
    const double u = (2 * m <= samples_per_line) ? 2.0 * s * span : (2.0 - 2.0 * s) * span;
    r(m) = InterpolateAt(row, u);
  }
  r(samples_per_line) = height(line, 0);
  return r;
}

ZScanLine ReadZScanLine(const Eigen::VectorXd& y, int cols, int samples_per_line) {
  RequireLineSamples(samples_per_line);
  Require(cols >= 2, "z scan: image", cols, "at least 2 pixels per line");
  Require(y.size() == samples_per_line + 1, "z scan: line output", y.size(), "N + 1 samples");
  const double n = samples_per_line, per_pixel = n / (2.0 * (cols - 1));
  ZScanLine line{Eigen::RowVectorXd(cols), Eigen::RowVectorXd(cols)};
  for (int j = 0; j < cols; ++j) {
    line.trace(j) = InterpolateAt(y, j * per_pixel);
    line.retrace(j) = InterpolateAt(y, n - j * per_pixel);
  }
  return line;
}

namespace {

void RequireScanInputs(const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing, int samples_per_line) {
  Require(missing.rows() == height.rows() && missing.cols() == height.cols(), "SimulateZScan: missing",
          fmt::format("{}x{}", missing.rows(), missing.cols()), "mask of the image's size");
  Require((missing.array() == 0).count() > 0, "SimulateZScan: missing", 0, "at least one valid pixel");
  RequireLineSamples(samples_per_line);
}

// The state of a loop at rest under the constant input u0: (I - A)^{-1} B u0.
Eigen::VectorXd RestState(const StateSpace& loop, const Eigen::VectorXd& u0) {
  const int n = loop.NumStates();
  if (n == 0) return Eigen::VectorXd::Zero(0);
  return (Eigen::MatrixXd::Identity(n, n) - loop.A).partialPivLu().solve(loop.B * u0);
}

// y[k] = C x[k] + D u[k], x[k+1] = A x[k] + B u[k] over the rows k = 0..K-1 of u (a loop without
// input delay: SimulateZScan appends it as states), x = x[0] on entry and x[keep_state_at] on
// return (keep_state_at <= K - 1: the next line starts from x[N] of this line's N + 1 samples).
// The expressions and Eigen types of sim::Lsim (the same kernels: bit-identical outputs, as
// tests/sim/test_afm_zscan.cpp checks) without Lsim's K x n state trajectory, its transpose and
// their allocations per line (issue 17: those were half of the zscan stage's time).
// Throws InputError for a non-finite input.
Eigen::VectorXd StepLoop(const StateSpace& loop, const Eigen::MatrixXd& u, Eigen::VectorXd& x,
                         Eigen::Index keep_state_at) {
  Require(u.allFinite(), "z scan: loop input", "non-finite", "finite inputs");
  const Eigen::MatrixXd ut = u.transpose();
  const Eigen::Index samples = u.rows();
  Eigen::VectorXd y(samples), yk(loop.NumOutputs()), x_next(loop.NumStates()), kept;
  for (Eigen::Index k = 0; k < samples; ++k) {
    if (k == keep_state_at) kept = x;
    yk.noalias() = loop.C * x + loop.D * ut.col(k);
    y(k) = yk(0);
    x_next.noalias() = loop.A * x + loop.B * ut.col(k);
    x.swap(x_next);
  }
  x = kept;
  return y;
}

ZScanResult UnstableResult(int samples_per_line, double spectral_radius) {
  ZScanResult res;
  res.samples_per_line = samples_per_line;
  res.spectral_radius = spectral_radius;
  res.stable = false;
  res.e_rms = res.e_max = std::numeric_limits<double>::quiet_NaN();
  return res;
}

}  // namespace

ZScanResult ScanWithLineSimulator(const ZScanLineSimulator& simulate_line, const Eigen::MatrixXd& height,
                                  const Eigen::MatrixXi& missing, int samples_per_line, double spectral_radius) {
  RequireScanInputs(height, missing, samples_per_line);
  const int rows = static_cast<int>(height.rows()), cols = static_cast<int>(height.cols());
  ZScanResult res;
  res.samples_per_line = samples_per_line;
  res.spectral_radius = spectral_radius;
  res.stable = true;
  res.recorded = {Eigen::MatrixXd(rows, cols), Eigen::MatrixXd(rows, cols)};
  for (int l = 0; l < rows; ++l) {
    const Eigen::VectorXd r = ZScanLineReference(height, l, samples_per_line);
    const ZScanLine line = ReadZScanLine(simulate_line(l, r), cols, samples_per_line);
    res.recorded.trace.row(l) = line.trace;
    res.recorded.retrace.row(l) = line.retrace;
  }
  res.error = {res.recorded.trace - height, res.recorded.retrace - height};
  const Eigen::Index valid = (missing.array() == 0).count();
  const Eigen::ArrayXXd w = (missing.array() == 0).cast<double>();
  const double sum_sq = (res.error.trace.array().square() * w).sum() + (res.error.retrace.array().square() * w).sum();
  res.e_rms = std::sqrt(sum_sq / (2.0 * static_cast<double>(valid)));
  res.e_max = std::max((res.error.trace.array().abs() * w).maxCoeff(), (res.error.retrace.array().abs() * w).maxCoeff());
  return res;
}

ZScanResult SimulateZScan(const StateSpace& loop_in, const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing,
                          int samples_per_line) {
  Validate(loop_in, "SimulateZScan: loop");
  Require(loop_in.IsDiscrete() && loop_in.NumInputs() == 1 && loop_in.NumOutputs() == 1, "SimulateZScan: loop",
          fmt::format("{} inputs, {} outputs", loop_in.NumInputs(), loop_in.NumOutputs()), "discrete SISO loop");
  RequireScanInputs(height, missing, samples_per_line);
  const StateSpace loop = loop_in.input_delay_samples > 0 ? AppendDelayStates(loop_in) : loop_in;
  const double radius = SpectralRadius(loop.A);
  if (!(radius < 1.0)) return UnstableResult(samples_per_line, radius);
  Eigen::VectorXd x = RestState(loop, Eigen::VectorXd::Constant(1, height(0, 0)));
  auto line = [&](int, const Eigen::VectorXd& r) -> Eigen::VectorXd { return StepLoop(loop, r, x, samples_per_line); };
  return ScanWithLineSimulator(line, height, missing, samples_per_line, radius);
}

ZScanResult SimulateZScanWithFeedforward(const StateSpace& loop_in, const Eigen::MatrixXd& height,
                                         const Eigen::MatrixXi& missing, int samples_per_line,
                                         const ZScanFeedforward& feedforward) {
  Validate(loop_in, "SimulateZScanWithFeedforward: loop");
  Require(loop_in.IsDiscrete() && loop_in.NumInputs() == 2 && loop_in.NumOutputs() == 1,
          "SimulateZScanWithFeedforward: loop", fmt::format("{} inputs, {} outputs", loop_in.NumInputs(), loop_in.NumOutputs()),
          "discrete loop with inputs [r; u_ff] and output y");
  RequireScanInputs(height, missing, samples_per_line);
  const StateSpace loop = loop_in.input_delay_samples > 0 ? AppendDelayStates(loop_in) : loop_in;
  const double radius = SpectralRadius(loop.A);
  if (!(radius < 1.0)) return UnstableResult(samples_per_line, radius);
  Eigen::VectorXd x;
  auto line = [&](int l, const Eigen::VectorXd& r) -> Eigen::VectorXd {
    const Eigen::VectorXd u_ff = feedforward(l);
    Require(u_ff.size() == r.size(), "SimulateZScanWithFeedforward: feedforward", u_ff.size(), "N + 1 samples");
    if (l == 0) x = RestState(loop, (Eigen::VectorXd(2) << r(0), u_ff(0)).finished());
    Eigen::MatrixXd u(r.size(), 2);
    u << r, u_ff;
    return StepLoop(loop, u, x, samples_per_line);
  };
  return ScanWithLineSimulator(line, height, missing, samples_per_line, radius);
}

StateSpace TrackingLoopWithFeedforward(const StateSpace& plant, const StateSpace& law) {
  Require(law.IsDiscrete() && law.NumInputs() == 2 && law.NumOutputs() == 1, "TrackingLoopWithFeedforward: law",
          fmt::format("{} inputs, {} outputs, ts_s {}", law.NumInputs(), law.NumOutputs(), law.ts_s),
          "discrete law with inputs [r; y] and output u");
  // u = [K, 1] [r; y; u_ff]: the law with a unit feedthrough from a third input.
  StateSpace law3 = law;
  law3.B = Eigen::MatrixXd::Zero(law.NumStates(), 3);
  law3.B.leftCols(2) = law.B;
  law3.D = (Eigen::MatrixXd(1, 3) << law.D(0, 0), law.D(0, 1), 1.0).finished();
  const StateSpace open = Series(law3, plant);
  const StateSpace to_y_input = StaticGain((Eigen::MatrixXd(3, 1) << 0.0, 1.0, 0.0).finished(), plant.ts_s);
  StateSpace loop = Feedback(open, to_y_input, -1.0);
  loop.B = (Eigen::MatrixXd(loop.B.rows(), 2) << loop.B.col(0), loop.B.col(2)).finished();
  loop.D = (Eigen::MatrixXd(1, 2) << loop.D(0, 0), loop.D(0, 2)).finished();
  return loop;
}

}  // namespace spm::sim
