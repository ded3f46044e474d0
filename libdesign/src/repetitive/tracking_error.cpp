#include "spm/design/repetitive/tracking_error.h"

#include <fmt/format.h>

#include <cmath>

#include "spm/sim/errors.h"

namespace spm::design {

TrackingErrors WindowErrors(const Eigen::VectorXd& y, const Eigen::VectorXd& r, int begin, int length) {
  Require(y.size() == r.size(), "WindowErrors(y, r)", fmt::format("{} vs {}", y.size(), r.size()),
          "y and r of equal length");
  Require(length >= 1, "WindowErrors(length)", length, "length >= 1");
  Require(begin >= 0 && static_cast<long>(begin) + length <= y.size(), "WindowErrors(begin)",
          fmt::format("[{}, {}) of {}", begin, static_cast<long>(begin) + length, y.size()), "window inside the record");
  const auto yw = y.segment(begin, length);
  const auto rw = r.segment(begin, length);
  TrackingErrors t;
  const Eigen::VectorXd err = yw - rw;
  t.range = yw.maxCoeff() - yw.minCoeff();
  t.max_abs_error = err.cwiseAbs().maxCoeff();
  t.rms_error = std::sqrt(err.squaredNorm() / length);
  t.e_max_pct = 100.0 * t.max_abs_error / t.range;
  t.e_rms_pct = 100.0 * t.rms_error / t.range;
  return t;
}

TrackingErrors LastPeriodsErrors(const Eigen::VectorXd& y, const Eigen::VectorXd& r, int samples_per_period,
                                 int periods) {
  Require(samples_per_period >= 1, "samples_per_period", samples_per_period, "N >= 1");
  Require(periods >= 1, "LastPeriodsErrors(periods)", periods, "periods >= 1");
  const long len = static_cast<long>(samples_per_period) * periods;
  Require(y.size() >= len, "LastPeriodsErrors(y)", y.size(), fmt::format("at least periods N = {} samples", len));
  return WindowErrors(y, r, static_cast<int>(y.size() - len), static_cast<int>(len));
}

Eigen::MatrixXd ErrorPerCycle(const Eigen::VectorXd& y, const Eigen::VectorXd& r, int samples_per_period) {
  Require(samples_per_period >= 1, "samples_per_period", samples_per_period, "N >= 1");
  const long cycles = y.size() / samples_per_period;
  Eigen::MatrixXd out(cycles, 4);
  for (long c = 0; c < cycles; ++c) {
    const TrackingErrors t = WindowErrors(y, r, static_cast<int>(c * samples_per_period), samples_per_period);
    out(c, 0) = t.e_max_pct;
    out(c, 1) = t.e_rms_pct;
    out(c, 2) = t.max_abs_error;
    out(c, 3) = t.rms_error;
  }
  return out;
}

std::vector<double> CycleMaxErrorPctOfRange(const Eigen::MatrixXd& per_cycle, double scale, double range) {
  Require(per_cycle.cols() >= 3, "CycleMaxErrorPctOfRange(per_cycle)", per_cycle.cols(),
          "the columns of ErrorPerCycle (max_abs_error is column 2)");
  std::vector<double> pct;
  pct.reserve(static_cast<size_t>(per_cycle.rows()));
  for (Eigen::Index k = 0; k < per_cycle.rows(); ++k) pct.push_back(100.0 * per_cycle(k, 2) * scale / range);
  return pct;
}

double ErrorReductionPct(double before, double after) { return 100.0 * (before - after) / before; }

}  // namespace spm::design
