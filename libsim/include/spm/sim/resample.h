#pragma once
// Sample-time conversion of LTI models: the ZOH inverse (d2c by the matrix logarithm), then ZOH
// at the new sample time, with the FRF error of the conversion and what became of the input delay.
#include <Eigen/Dense>
#include <string>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// Options of ResampleZoh (section "resample" where a stage exposes it).
struct ResampleOptions {
  /// Points of the uniform FRF-error grid f_k = k f_max / grid_points, k = 1..grid_points, with
  /// f_max the lower of the two Nyquist frequencies (the target's for a continuous source); >= 2.
  int grid_points = 512;
  /// A discrete pole z with |Im z| <= pole_tol max(1, |z|) and Re z <= 0 counts as a real pole at
  /// z <= 0 (no real logarithm: refused); |z| <= pole_tol counts as z = 0; in (0, 1e-3].
  double pole_tol = 1e-9;
  /// Relative residual ||expm(L) - M|| / ||M|| of the matrix logarithm above which d2c is refused
  /// (NumericalError); in (0, 1).
  double log_residual_max = 1e-8;

  /// Throws InputError "Violated constraint: ..." naming ResampleOptions::<field>.
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("grid_points", grid_points, "", "points of the FRF-error grid up to the lower Nyquist; >= 2");
    v("pole_tol", pole_tol, "", "tolerance deciding a pole is real at z <= 0 (refused); (0, 1e-3]");
    v("log_residual_max", log_residual_max, "", "relative residual of the matrix logarithm accepted; (0, 1)");
  }
};

/// ZOH inverse of a discrete model (d2c): with M = [[A, B], [0, I_m]] ((n+m) x (n+m)),
///   L = logm(M) / ts_s = [[A_c, B_c], [0, 0]],  so that C2dZoh({A_c, B_c, C, D}, ts_s) = the input,
/// L the principal logarithm (Eigen's Schur-Parlett MatrixLogarithm). The principal log is the ZOH
/// inverse when no eigenvalue of A is real and <= 0 (a pole at z <= 0 has no real continuous
/// pre-image: z = e^{s ts} > 0 for real s, and a pole at -|z| would need Im s = pi / ts, a complex
/// s without its conjugate). C, D are kept; the result is continuous (ts_s = 0, in seconds) and
/// carries no delay: input_delay_samples of the input is ignored (ResampleZoh handles it).
/// `log_residual` (optional out) receives ||expm(L ts) - M||_F / ||M||_F.
/// Throws InputError (not discrete, invalid model, a pole at z <= 0: where "D2cZoh(discrete).a"
/// and the pole as value) and NumericalError (residual above options.log_residual_max, or L not
/// real).
StateSpace D2cZoh(const StateSpace& discrete, const ResampleOptions& options = {}, double* log_residual = nullptr);

/// What ResampleZoh did with the input delay. A source delay of n_d samples at ts_a is
/// tau = n_d ts_a seconds; at ts_b it becomes round(tau / ts_b) whole samples (nearest, halves
/// away from zero) and the rest, tau - round(tau / ts_b) ts_b (in [-ts_b/2, ts_b/2]), is dropped:
/// no fractional element is added. The dropped delay is part of the FRF error below.
struct DelayConversion {
  double delay_s = 0.0;           ///< tau = n_d ts_a of the source (s)
  int delay_samples = 0;          ///< whole samples at the target sample time
  double residual_delay_s = 0.0;  ///< tau - delay_samples ts_b (s): dropped
};

/// The converted model and how good the conversion is.
struct ResampleResult {
  StateSpace model;            ///< at the target sample time, delay_samples as input_delay_samples
  bool converted = false;      ///< false when the source is already at the target sample time
  DelayConversion delay;
  double log_residual = 0.0;   ///< of D2cZoh (0 for a continuous source or no conversion)
  double grid_max_hz = 0.0;    ///< f_max of the error grid (Hz)
  int grid_points = 0;         ///< points of the error grid
  /// Relative FRF error |G_b(f) - G_a(f)| / |G_a(f)| on the grid (delays included, both models'
  /// own responses: the discrete ones at e^{j 2 pi f ts}, a continuous source at j 2 pi f): its
  /// maximum and its root mean square over the points; 0 when not converted.
  double frf_error_max_rel = 0.0;
  double frf_error_rms_rel = 0.0;
  double frf_error_max_at_hz = 0.0;  ///< where the maximum is (Hz)
};

/// Converts a SISO or MIMO model to the sample time target_ts_s (> 0, s):
///  - discrete at ts_a != target: D2cZoh, then C2dZoh at the target; the delay per DelayConversion;
///  - continuous (seconds): C2dZoh at the target, delay 0;
///  - discrete at the target (to 1e-12 relative): returned as is (converted = false).
/// The FRF error is measured on the grid of ResampleOptions (up to the lower Nyquist).
/// Throws InputError (invalid model or options, target_ts_s not > 0, D2cZoh's refusals) and
/// NumericalError (D2cZoh).
ResampleResult ResampleZoh(const StateSpace& model, double target_ts_s, const ResampleOptions& options = {});

}  // namespace spm::sim
