#pragma once
// Discrete PID controller of Aridogan, Shan & Leang (ASME JDSMC 2009), eq. (14):
//   G_c(z) = K_p + K_i (z / (z - 1)) + K_d ((z - 1) / z),
// read with the sample time T_s made explicit (the reading this project uses everywhere):
//   G_c(z) = K_p + K_i T_s z / (z - 1) + K_d (z - 1) / (T_s z).
// Why: the paper's gains K_i = 1450 and K_d = 0.0002 come from the Ziegler-Nichols rules, which
// give continuous-time gains K_i = K_p / T_i (1/s) and K_d = K_p T_d (s); with them T_i = 0.69 ms
// and T_d = 0.2 ms, T_d / T_i = 0.29, close to the rule's 1/4. The integrator z/(z-1) and the
// difference (z-1)/z of eq. (14) are then the backward-Euler integral T_s z/(z-1) (an integrating
// sum including the current error, no extra delay) and the backward difference (z-1)/(T_s z).
// The literal reading (per-sample gain 1450) puts an integrator gain of 1450 per sample in the
// loop; the reading with T_s gives |1 / (1 + G_c)| of 2.2 % and 10.6 % at 5 and 25 Hz for a unit
// plant, the size of the PID errors the paper reports (2.01 % and 9.16-10.7 %).
#include <string>

#include "spm/sim/state_space.h"

namespace spm::design {

/// Gains and sample time of the PID of eq. (14) (section "pid" of a study).
struct PidOptions {
  double kp = 1.0;               ///< proportional gain K_p (dimensionless); finite
  double ki_per_s = 1450.0;      ///< integral gain K_i (1/s), multiplies T_s z/(z-1); finite, >= 0
  double kd_s = 0.0002;          ///< derivative gain K_d (s), multiplies (z-1)/(T_s z); finite, >= 0
  double sample_time_s = 1e-4;   ///< T_s (s); > 0 (10 kHz in the paper)

  /// Throws InputError "Violated constraint: ..." naming the field (pid.<field>).
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("kp", kp, "", "proportional gain K_p of eq. (14)");
    v("ki_per_s", ki_per_s, "1/s", "integral gain K_i of eq. (14), multiplies T_s z/(z-1); >= 0");
    v("kd_s", kd_s, "s", "derivative gain K_d of eq. (14), multiplies (z-1)/(T_s z); >= 0");
    v("sample_time_s", sample_time_s, "s", "controller sample time T_s; > 0");
  }
};

/// G_c(z) of eq. (14) as a discrete state-space model (ts_s = T_s, 2 states, SISO):
///   state x = [I; e_prev], I[k] = T_s (e[0] + ... + e[k-1]), e_prev[k] = e[k-1];
///   A = diag(1, 0), B = [T_s; 1], C = [K_i, -K_d/T_s], D = K_p + K_i T_s + K_d/T_s.
/// Transfer function K_p + K_i T_s z/(z-1) + K_d (z-1)/(T_s z) (the integrator pole z = 1 is kept
/// even when K_i = 0, the difference pole z = 0 even when K_d = 0: the realization is fixed).
/// Throws InputError when the options are invalid.
sim::StateSpace PidToStateSpace(const PidOptions& options);

/// The same law sample by sample (class for its state):
///   I[k+1] = I[k] + T_s e[k],  u[k] = K_p e[k] + K_i (I[k] + T_s e[k]) + K_d (e[k] - e[k-1]) / T_s.
/// Identical to PidToStateSpace (same states, same arithmetic order up to rounding).
class PidController {
 public:
  /// Throws InputError when the options are invalid.
  explicit PidController(const PidOptions& options);

  /// Consumes e[k], returns u[k] and advances the state to k + 1.
  double Step(double e) {
    const double u = d_ * e + ci_ * integral_ - cd_ * e_prev_;
    integral_ += ts_ * e;
    e_prev_ = e;
    return u;
  }
  /// Zero state (I = 0, e_prev = 0).
  void Reset() {
    integral_ = 0.0;
    e_prev_ = 0.0;
  }
  /// u[k] = Feedthrough() e[k] + FreeResponse(): D = K_p + K_i T_s + K_d / T_s and the state part
  /// K_i I[k] - (K_d / T_s) e[k-1] (used to solve a loop's algebraic equation).
  double Feedthrough() const { return d_; }
  double FreeResponse() const { return ci_ * integral_ - cd_ * e_prev_; }
  double Integral() const { return integral_; }          ///< state I[k]
  double PreviousError() const { return e_prev_; }       ///< state e[k-1]

 private:
  double ts_, ci_, cd_, d_;
  double integral_ = 0.0, e_prev_ = 0.0;
};

}  // namespace spm::design
