#include "spm/sim/resample.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::sim {

namespace {

// Two sample times are the same to this relative tolerance (a JSON round trip keeps 17 digits;
// 1e-12 also accepts 4e-5 typed against 1 / 25000).
constexpr double kSameSampleTimeRel = 1e-12;

// Refuses the first eigenvalue of A that is real and <= 0 (or 0), naming it.
void RequireLogarithmicPoles(const Eigen::MatrixXd& A, double pole_tol) {
  if (A.size() == 0) return;
  const Eigen::VectorXcd z = A.eigenvalues();
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const double mag = std::abs(z(i));
    const bool zero = mag <= pole_tol;
    const bool negative_real = std::abs(z(i).imag()) <= pole_tol * std::max(1.0, mag) && z(i).real() <= 0.0;
    if (zero || negative_real) {
      throw InputError("pole at z <= 0 on the real axis: no ZOH inverse (matrix logarithm not real)",
                       "D2cZoh(discrete).a", fmt::format("z = {:.9g}{:+.9g}i", z(i).real(), z(i).imag()));
    }
  }
}

// The relative FRF error of `to` against `from` on f_k = k f_max / n, k = 1..n (SISO: entry (0,0);
// MIMO: the Frobenius norms of the difference and of `from`).
void MeasureFrfError(const StateSpace& from, const StateSpace& to, double f_max_hz, int n, ResampleResult& r) {
  Eigen::VectorXd omega(n);
  for (int k = 0; k < n; ++k) omega(k) = 2.0 * std::numbers::pi * f_max_hz * (k + 1) / n;
  const std::vector<Eigen::MatrixXcd> ga = FrequencyResponse(from, omega);
  const std::vector<Eigen::MatrixXcd> gb = FrequencyResponse(to, omega);
  double sum_sq = 0.0;
  r.frf_error_max_rel = 0.0;
  for (int k = 0; k < n; ++k) {
    const double e = (gb[k] - ga[k]).norm() / ga[k].norm();
    sum_sq += e * e;
    if (!(e <= r.frf_error_max_rel)) {  // NaN / inf become the maximum
      r.frf_error_max_rel = e;
      r.frf_error_max_at_hz = omega(k) / (2.0 * std::numbers::pi);
    }
  }
  r.frf_error_rms_rel = std::sqrt(sum_sq / n);
  r.grid_max_hz = f_max_hz;
  r.grid_points = n;
}

}  // namespace

void ResampleOptions::Validate() const {
  Require(grid_points >= 2, "ResampleOptions::grid_points", grid_points, "grid_points >= 2");
  Require(std::isfinite(pole_tol) && pole_tol > 0.0 && pole_tol <= 1e-3, "ResampleOptions::pole_tol", pole_tol,
          "0 < pole_tol <= 1e-3");
  Require(std::isfinite(log_residual_max) && log_residual_max > 0.0 && log_residual_max < 1.0,
          "ResampleOptions::log_residual_max", log_residual_max, "0 < log_residual_max < 1");
}

StateSpace D2cZoh(const StateSpace& discrete, const ResampleOptions& options, double* log_residual) {
  options.Validate();
  Validate(discrete, "D2cZoh(discrete)");
  if (!discrete.IsDiscrete()) {
    throw InputError("D2cZoh needs a discrete model", "D2cZoh(discrete).ts_s", ErrorValue(discrete.ts_s));
  }
  const int n = discrete.NumStates(), m = discrete.NumInputs();
  StateSpace out;
  out.C = discrete.C;
  out.D = discrete.D;
  out.ts_s = 0.0;
  out.input_delay_samples = 0;
  if (log_residual) *log_residual = 0.0;
  if (n == 0) {
    out.A.resize(0, 0);
    out.B.resize(0, m);
    return out;
  }
  RequireLogarithmicPoles(discrete.A, options.pole_tol);
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n + m, n + m);
  M.topLeftCorner(n, n) = discrete.A;
  M.topRightCorner(n, m) = discrete.B;
  const Eigen::MatrixXd L = M.log();
  const Eigen::MatrixXd back = L.exp();
  const double residual = (back - M).norm() / M.norm();
  if (log_residual) *log_residual = residual;
  if (!L.allFinite() || !(residual <= options.log_residual_max)) {
    throw NumericalError("matrix logarithm of [A B; 0 I] inaccurate (d2c)", "D2cZoh",
                         fmt::format("residual {:.3g} > {:.3g}", residual, options.log_residual_max));
  }
  // The bottom block rows of L are zero in exact arithmetic (log of [I] is 0); they are dropped.
  out.A = L.topLeftCorner(n, n) / discrete.ts_s;
  out.B = L.topRightCorner(n, m) / discrete.ts_s;
  return out;
}

ResampleResult ResampleZoh(const StateSpace& model, double target_ts_s, const ResampleOptions& options) {
  options.Validate();
  Validate(model, "ResampleZoh(model)");
  Require(std::isfinite(target_ts_s) && target_ts_s > 0.0, "ResampleZoh(target_ts_s)", target_ts_s,
          "target_ts_s > 0 and finite");
  ResampleResult r;
  const double ts_a = model.ts_s;
  r.delay.delay_s = model.input_delay_samples * ts_a;
  if (model.IsDiscrete() && std::abs(ts_a - target_ts_s) <= kSameSampleTimeRel * target_ts_s) {
    r.model = model;
    r.delay.delay_samples = model.input_delay_samples;
    return r;
  }
  r.converted = true;
  const StateSpace continuous = model.IsDiscrete() ? D2cZoh(model, options, &r.log_residual) : model;
  r.model = C2dZoh(continuous, target_ts_s);
  r.delay.delay_samples = static_cast<int>(std::lround(r.delay.delay_s / target_ts_s));
  r.delay.residual_delay_s = r.delay.delay_s - r.delay.delay_samples * target_ts_s;
  r.model.input_delay_samples = r.delay.delay_samples;
  const double f_max_hz = 0.5 / std::max(ts_a, target_ts_s);
  MeasureFrfError(model, r.model, f_max_hz, options.grid_points, r);
  return r;
}

}  // namespace spm::sim
