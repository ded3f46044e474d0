#pragma once
// The integral controller of a z-axis feedback loop designed by a gain-margin rule (issue 15
// part 7, method `feedback` of spm-image zscan):
//   C(z) = K_i T_s z / (z - 1)      (the PID of repetitive/pid.h with K_p = K_d = 0: the
//                                    backward-Euler integral of the error, no extra delay),
// with K_i = K_max / 10^(GM / 20), K_max the smallest gain at which the loop r -> y of
// C and the plant G (its input delay included) is no longer stable, GM the asked gain margin
// (6 dB: the gain may double before the loop goes unstable). K_max is found on the state-space
// closed loop (spectral radius of its A = 1), by doubling from a stable gain and bisection in
// log K; the classical gain margin of the loop L = C G on the model's FRF is reported beside it
// as the check (equal to GM when the first -180 deg crossing is the critical one).
#include <optional>

#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// Options of DesignIntegralGain (section [zscan.feedback] of a study).
struct IntegralGainOptions {
  /// Gain margin to keep, dB: K_i = K_max 10^(-GM/20); > 0 and <= 40.
  double gain_margin_db = 6.0;
  /// Relative width of the final bisection bracket on K_max; (0, 1e-3].
  double rel_tol = 1e-10;

  void Validate() const {
    Require(gain_margin_db > 0.0 && gain_margin_db <= 40.0, "IntegralGainOptions::gain_margin_db", gain_margin_db,
            "0 < gain_margin_db <= 40");
    Require(rel_tol > 0.0 && rel_tol <= 1e-3, "IntegralGainOptions::rel_tol", rel_tol, "0 < rel_tol <= 1e-3");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("gain_margin_db", gain_margin_db, "dB", "gain margin of the integral loop, K_i = K_max 10^(-GM/20), (0, 40]");
    v("rel_tol", rel_tol, "", "relative width of the bisection bracket on K_max, (0, 1e-3]");
  }
};

/// The designed integral gain and how it was found.
struct IntegralGainDesign {
  double ki_per_s = 0.0;             ///< K_i, 1/s (multiplies T_s z/(z-1))
  double ki_max_per_s = 0.0;         ///< K_max: the loop is unstable at and beyond it, 1/s
  double gain_margin_db = 0.0;       ///< 20 log10(K_max / K_i), dB (the rule's margin)
  double spectral_radius = 0.0;      ///< of the closed loop at K_i (< 1)
  int iterations = 0;                ///< doublings and bisection steps
  std::optional<double> frf_gain_margin_db;  ///< gain margin of C G at K_i on the FRF (check)
  std::optional<double> frf_phase_crossover_hz;  ///< where the FRF's phase crosses -180 deg
};

/// K_i of the rule above (the loop built with PidToStateSpace{K_p = 0, K_i, K_d = 0, T_s} and
/// sim::TrackingLoop) for the discrete SISO plant G (stable: spectral radius < 1, DC gain
/// G(1) > 0 so that positive integral action is negative feedback). Throws InputError for a
/// continuous, non-SISO or unstable plant or G(1) <= 0, invalid options; NumericalError when no
/// destabilizing gain is found below 1e12 / (T_s |G(1)|).
IntegralGainDesign DesignIntegralGain(const sim::StateSpace& plant, const IntegralGainOptions& options = {});

}  // namespace spm::design
