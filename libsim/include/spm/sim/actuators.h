#pragma once
// Actuator nonlinearities v = N[u] between a commanded input u (V) and the input v of a linear
// plant: saturation, slew-rate limit, Bouc-Wen and Prandtl-Ishlinskii hysteresis, creep.
//
// One interface serves two uses:
//  - a sample loop: Reset(u0), then v[k] = Step(u[k], ts_s) for k = 0, 1, ... (the input is held
//    constant over each sample interval, zero-order hold);
//  - a continuous simulation (ContinuousSimulator, inside the CVODE right-hand side): the element
//    owns NumStates() ODE states z (Bouc-Wen h, creep modes) that the integrator carries, plus
//    "anchor" states (play operators, slew output) updated only at the sample edges by
//    BeginInterval. Within an interval the integrator calls Output / OutputRate / Derivatives,
//    which are const (pure functions of t, u, u_dot, z and the anchor).
// Each object is SISO and stateful; use Clone() for one copy per input channel.
//
// Exactness in the continuous mode: the closed forms of SlewRateLimit (input constant within an
// interval) and PrandtlIshlinskiiHysteresis (input monotone within an interval) hold for a
// zero-order-hold command fed through Saturation / SlewRateLimit. In an ActuatorChain put the
// elements in the order saturation -> slew -> hysteresis -> creep.
//
// Exact sampled-data mode (ContinuousIntegrator::kExactZoh): over an interval with the input held,
// an element either keeps its output and ODE states constant (HeldIntervalForm::kConstant:
// saturation, slew without a rate limit, both hysteresis models, whose derivatives vanish for
// du/dt = 0) or is linear time-invariant (kLinear: creep, LinearRealization). A chain of constant
// elements followed by linear ones is then, between two edges, a constant s into a linear system,
// whose sampled state is the ZOH discretization (SplitForZeroOrderHold).
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::sim {

/// How an element behaves over a sample interval with its input held (zero-order hold).
enum class HeldIntervalForm {
  kNone,      ///< neither below (a finite slew rate: the output ramps within the interval)
  kConstant,  ///< output and ODE states constant over the interval (z' = 0 for du/dt = 0)
  kLinear,    ///< linear time-invariant from its input to its output (LinearRealization)
};

/// Common interface of the actuator elements (see the file comment for the two uses).
class Actuator {
 public:
  virtual ~Actuator() = default;
  virtual std::unique_ptr<Actuator> Clone() const = 0;

  /// Rest state for a constant input u0 held forever (plays centred at u0, slew output u0,
  /// Bouc-Wen h = 0, creep modes at u0). Used by both modes.
  virtual void Reset(double u0) = 0;
  /// The output at that rest state (used to chain rest states).
  virtual double RestOutput(double u0) const = 0;

  /// Sample loop: the output v[k] for the input u[k] (after the jump from u[k-1] to u[k]); then
  /// advances the internal state over one sample of length ts_s (> 0, s) with u[k] held.
  virtual double Step(double u, double ts_s) = 0;

  /// Continuous mode: number of ODE states z carried by the integrator (>= 0).
  virtual int NumStates() const { return 0; }
  /// Continuous mode: z at rest for the constant input u0 (writes NumStates() values).
  virtual void InitialStates(double u0, double* z) const { (void)u0; (void)z; }
  /// Continuous mode, at a sample edge t0 (s): the input reached u_before at the end of the
  /// previous interval and jumps to u_after. Commits the anchor states to u_before, then applies
  /// the jump (may change z, e.g. Bouc-Wen h over the jump's input path).
  virtual void BeginInterval(double t0, double u_before, double u_after, double* z) = 0;
  /// Continuous mode: v(t) for the input value u = u(t) within the current interval.
  virtual double Output(double t, double u, const double* z) const = 0;
  /// Continuous mode: dv/dt for u(t) = u with du/dt = u_dot (for elements further down a chain).
  virtual double OutputRate(double t, double u, double u_dot, const double* z) const = 0;
  /// Continuous mode: dz/dt (writes NumStates() values).
  virtual void Derivatives(double t, double u, double u_dot, const double* z, double* z_dot) const {
    (void)t; (void)u; (void)u_dot; (void)z; (void)z_dot;
  }

  /// Exact sampled-data mode: the element's form over a held interval (default kNone).
  virtual HeldIntervalForm HeldForm() const { return HeldIntervalForm::kNone; }
  /// For HeldForm() == kLinear: the continuous SISO realization z' = A z + B u, v = C z + D u
  /// with the NumStates() states in the order of z. Throws InputError for other elements.
  virtual StateSpace LinearRealization() const;
  /// The elements in series order: {this} for an element, the flattened chain for ActuatorChain
  /// (pointers into this object, valid while it lives).
  virtual std::vector<const Actuator*> Elements() const { return {this}; }
  /// A short name for messages ("saturation", "creep", ...).
  virtual std::string Name() const = 0;
};

/// The zero-order-hold split of one actuator (SplitForZeroOrderHold): a held-constant prefix of
/// elements (output s constant over a held interval, their states frozen), then a linear suffix
///   z_l' = A z_l + B s,  v = C z_l + D s      (`linear`, continuous SISO)
/// whose states z_l are the last linear.NumStates() entries of the actuator's z.
struct ZeroOrderHoldSplit {
  std::vector<const Actuator*> held;   ///< the prefix in series order (empty: s = u)
  std::vector<int> held_offsets;       ///< z offset of each prefix element
  int held_states = 0;                 ///< ODE states of the prefix (z[0, held_states))
  StateSpace linear;                   ///< the suffix; 0 states and D = 1 without one

  /// s for the input u held from time t (after the edge's BeginInterval): the prefix's output.
  double HeldOutput(double t, double u, const double* z) const;
};

/// Splits `actuator` (its Elements()) for the exact sampled-data integrator. The result's
/// pointers refer into `actuator`. Throws InputError naming the element when one is kNone (e.g.
/// a finite max_rate_v_per_s) or when a kConstant element follows a kLinear one.
ZeroOrderHoldSplit SplitForZeroOrderHold(const Actuator& actuator);

// ---------------------------------------------------------------------------------------------
/// Options of Saturation.
struct SaturationOptions {
  double u_max_v = 10.0;  ///< symmetric limit |v| <= u_max_v, V, > 0 (nPoint C300: +-10 V)

  void Validate() const {
    Require(u_max_v > 0.0, "SaturationOptions::u_max_v", u_max_v, "u_max_v > 0");
  }
  template <class V>
  void VisitFields(V&& v) {
    v("u_max_v", u_max_v, "V", "symmetric input limit |v| <= u_max_v, > 0");
  }
};

/// v = clamp(u, -u_max_v, u_max_v). No state.
class Saturation final : public Actuator {
 public:
  /// Throws InputError for invalid options.
  explicit Saturation(const SaturationOptions& options = {});
  std::unique_ptr<Actuator> Clone() const override { return std::make_unique<Saturation>(*this); }
  void Reset(double) override {}
  double RestOutput(double u0) const override;
  double Step(double u, double) override;
  void BeginInterval(double, double, double, double*) override {}
  double Output(double t, double u, const double* z) const override;
  double OutputRate(double t, double u, double u_dot, const double* z) const override;
  HeldIntervalForm HeldForm() const override { return HeldIntervalForm::kConstant; }
  std::string Name() const override { return "saturation"; }

 private:
  SaturationOptions options_;
};

// ---------------------------------------------------------------------------------------------
/// Options of SlewRateLimit. Both limits may be given; +inf = no limit.
struct SlewRateLimitOptions {
  /// Largest change per sample |v[k] - v[k-1]| in the sample loop (Braker & Pao (Delta u)_max),
  /// V/sample, > 0 (inf: only max_rate_v_per_s applies).
  double max_delta_v_per_sample = std::numeric_limits<double>::infinity();
  /// Largest rate |dv/dt|, V/s, > 0: continuous mode; in the sample loop it limits the change
  /// per sample to max_rate_v_per_s * ts_s as well (inf: no rate limit).
  double max_rate_v_per_s = std::numeric_limits<double>::infinity();

  void Validate() const {
    Require(max_delta_v_per_sample > 0.0, "SlewRateLimitOptions::max_delta_v_per_sample",
            max_delta_v_per_sample, "max_delta_v_per_sample > 0");
    Require(max_rate_v_per_s > 0.0, "SlewRateLimitOptions::max_rate_v_per_s", max_rate_v_per_s,
            "max_rate_v_per_s > 0");
  }
  template <class V>
  void VisitFields(V&& v) {
    v("max_delta_v_per_sample", max_delta_v_per_sample, "V",
      "largest change per sample in the sample loop, > 0, inf = none");
    v("max_rate_v_per_s", max_rate_v_per_s, "V/s",
      "largest rate |dv/dt| (continuous; also rate * ts per sample in the loop), > 0, inf = none");
  }
};

/// Slew-rate limit. Sample loop: v[k] = v[k-1] + clamp(u[k] - v[k-1], -D, D) with
/// D = min(max_delta_v_per_sample, max_rate_v_per_s * ts_s). Continuous (input constant within
/// the interval, zero-order hold): v moves from its value at the edge toward u at the rate
/// max_rate_v_per_s and stays at u once reached (exact closed form, no ODE state).
class SlewRateLimit final : public Actuator {
 public:
  /// Throws InputError for invalid options.
  explicit SlewRateLimit(const SlewRateLimitOptions& options = {});
  std::unique_ptr<Actuator> Clone() const override { return std::make_unique<SlewRateLimit>(*this); }
  void Reset(double u0) override;
  double RestOutput(double u0) const override;
  double Step(double u, double ts_s) override;
  void BeginInterval(double t0, double u_before, double u_after, double* z) override;
  double Output(double t, double u, const double* z) const override;
  double OutputRate(double t, double u, double u_dot, const double* z) const override;
  /// kConstant without a rate limit (max_rate_v_per_s = inf: v = u), else kNone (v ramps).
  HeldIntervalForm HeldForm() const override;
  std::string Name() const override { return "slew-rate limit"; }

 private:
  SlewRateLimitOptions options_;
  double v_anchor_ = 0.0;                                        // v at the last edge / sample
  double t_anchor_ = -std::numeric_limits<double>::infinity();   // time of the last edge
};

// ---------------------------------------------------------------------------------------------
/// Options of BoucWenHysteresis (Low & Guo's piezo form with exponent n).
struct BoucWenOptions {
  double d = 1.0;             ///< linear gain of the element, output per V (V/V), > 0
  double alpha = 0.25;        ///< hysteresis amplitude, dimensionless, > 0
  double beta = 0.02;         ///< loop shape, 1/V^n, beta + gamma > 0
  double gamma = 0.01;        ///< loop shape, 1/V^n, |gamma| <= beta
  double n = 1.0;             ///< exponent of the loop shape, >= 1
  double path_step_v = 1e-3;  ///< largest input increment of one RK4 step along a jump (n > 1), V, > 0

  void Validate() const {
    Require(d > 0.0, "BoucWenOptions::d", d, "d > 0");
    Require(alpha > 0.0, "BoucWenOptions::alpha", alpha, "alpha > 0");
    Require(beta + gamma > 0.0, "BoucWenOptions::beta", beta, "beta + gamma > 0");
    Require(std::abs(gamma) <= beta, "BoucWenOptions::gamma", gamma, "|gamma| <= beta");
    Require(n >= 1.0, "BoucWenOptions::n", n, "n >= 1");
    Require(path_step_v > 0.0, "BoucWenOptions::path_step_v", path_step_v, "path_step_v > 0");
  }
  template <class V>
  void VisitFields(V&& v) {
    v("d", d, "", "linear gain of the element (output per V), > 0");
    v("alpha", alpha, "", "hysteresis amplitude, > 0");
    v("beta", beta, "1/V^n", "loop shape, beta + gamma > 0");
    v("gamma", gamma, "1/V^n", "loop shape, |gamma| <= beta");
    v("n", n, "", "loop-shape exponent, >= 1");
    v("path_step_v", path_step_v, "V", "largest input increment of one RK4 step across a jump, > 0");
  }
};

/// Bouc-Wen hysteresis: v = d u - h with the ODE state h,
///   dh/dt = alpha d du/dt - beta |du/dt| h |h|^(n-1) - gamma du/dt |h|^n,
/// which is rate independent: along an input path, dh/du = alpha d - (beta sgn(du) h |h|^(n-1)
/// + gamma |h|^n). A jump of u (zero-order hold; every sample of the sample loop) is applied by
/// integrating dh/du over the jump: in closed form for n = 1 (the ODE is linear on each side of
/// h = 0), by RK4 in u with steps <= path_step_v for n > 1. Within an interval of the continuous
/// mode h is a CVODE state. |h| stays below (alpha d / (beta + gamma))^(1/n) when started at 0.
class BoucWenHysteresis final : public Actuator {
 public:
  /// Throws InputError for invalid options.
  explicit BoucWenHysteresis(const BoucWenOptions& options = {});
  std::unique_ptr<Actuator> Clone() const override { return std::make_unique<BoucWenHysteresis>(*this); }
  void Reset(double u0) override;
  double RestOutput(double u0) const override;
  double Step(double u, double ts_s) override;
  int NumStates() const override { return 1; }
  void InitialStates(double u0, double* z) const override;
  void BeginInterval(double t0, double u_before, double u_after, double* z) override;
  double Output(double t, double u, const double* z) const override;
  double OutputRate(double t, double u, double u_dot, const double* z) const override;
  void Derivatives(double t, double u, double u_dot, const double* z, double* z_dot) const override;
  /// kConstant: dh/dt = 0 for du/dt = 0 (the jump is applied at the edge).
  HeldIntervalForm HeldForm() const override { return HeldIntervalForm::kConstant; }
  std::string Name() const override { return "Bouc-Wen hysteresis"; }

  /// Sample-loop state h after the last Step.
  double HysteresisState() const { return h_; }
  /// h after the input moves monotonically from u_from to u_to starting at h (exact for n = 1,
  /// RK4 in u for n > 1).
  double IntegratePath(double h, double u_from, double u_to) const;

 private:
  double Slope(double h, double direction) const;  // dh/du
  BoucWenOptions options_;
  double h_ = 0.0;
  double u_prev_ = 0.0;
};

// ---------------------------------------------------------------------------------------------
/// Options of PrandtlIshlinskiiHysteresis.
struct PrandtlIshlinskiiOptions {
  /// Play thresholds r_i, V, >= 0, strictly increasing (r_0 = 0 gives the linear part).
  std::vector<double> thresholds_v = {0.0, 1.0, 2.0, 3.0, 4.0};
  /// Weights w_i of the plays, output per V, one per threshold, finite (>= 0 for a monotone loop).
  std::vector<double> weights = {1.0, 0.1, 0.08, 0.06, 0.04};

  void Validate() const {
    Require(!thresholds_v.empty(), "PrandtlIshlinskiiOptions::thresholds_v", thresholds_v.size(),
            "at least one play operator");
    Require(weights.size() == thresholds_v.size(), "PrandtlIshlinskiiOptions::weights",
            weights.size(), "one weight per threshold");
    for (size_t i = 0; i < thresholds_v.size(); ++i) {
      Require(thresholds_v[i] >= 0.0 && std::isfinite(thresholds_v[i]),
              "PrandtlIshlinskiiOptions::thresholds_v", thresholds_v[i], "thresholds >= 0, finite");
      Require(i == 0 || thresholds_v[i] > thresholds_v[i - 1], "PrandtlIshlinskiiOptions::thresholds_v",
              thresholds_v[i], "thresholds strictly increasing");
      Require(std::isfinite(weights[i]), "PrandtlIshlinskiiOptions::weights", weights[i], "finite weights");
    }
  }
  template <class V>
  void VisitFields(V&& v) {
    v("thresholds_v", thresholds_v, "V", "play thresholds r_i, >= 0, strictly increasing");
    v("weights", weights, "", "play weights w_i, one per threshold");
  }
};

/// Prandtl-Ishlinskii hysteresis: v = sum_i w_i p_i with the play operators
///   p_i = max(u - r_i, min(u + r_i, p_i_prev)),
/// exact for any monotone input path between evaluations (so rate independent). Rest at u0:
/// p_i = u0. Continuous mode: the plays are anchor states updated at the sample edges and
/// evaluated in closed form within an interval (no ODE state).
class PrandtlIshlinskiiHysteresis final : public Actuator {
 public:
  /// Throws InputError for invalid options.
  explicit PrandtlIshlinskiiHysteresis(const PrandtlIshlinskiiOptions& options = {});
  std::unique_ptr<Actuator> Clone() const override {
    return std::make_unique<PrandtlIshlinskiiHysteresis>(*this);
  }
  void Reset(double u0) override;
  double RestOutput(double u0) const override;
  double Step(double u, double ts_s) override;
  void BeginInterval(double t0, double u_before, double u_after, double* z) override;
  double Output(double t, double u, const double* z) const override;
  double OutputRate(double t, double u, double u_dot, const double* z) const override;
  /// kConstant: the plays do not move for a constant input.
  HeldIntervalForm HeldForm() const override { return HeldIntervalForm::kConstant; }
  std::string Name() const override { return "Prandtl-Ishlinskii hysteresis"; }

 private:
  void Advance(double u);
  PrandtlIshlinskiiOptions options_;
  std::vector<double> plays_;
};

// ---------------------------------------------------------------------------------------------
/// Options of LogCreep.
struct LogCreepOptions {
  double gamma_per_decade = 0.01;  ///< creep per decade of time, fraction of the input, >= 0
  double tau_min_s = 0.01;         ///< shortest mode time constant, s, > 0
  double tau_max_s = 100.0;        ///< longest mode time constant, s, >= tau_min_s
  int modes_per_decade = 3;        ///< modes per decade of time constants, >= 1

  void Validate() const {
    Require(gamma_per_decade >= 0.0 && std::isfinite(gamma_per_decade),
            "LogCreepOptions::gamma_per_decade", gamma_per_decade, "gamma_per_decade >= 0, finite");
    Require(tau_min_s > 0.0 && std::isfinite(tau_min_s), "LogCreepOptions::tau_min_s", tau_min_s,
            "tau_min_s > 0, finite");
    Require(tau_max_s >= tau_min_s && std::isfinite(tau_max_s), "LogCreepOptions::tau_max_s",
            tau_max_s, "tau_max_s >= tau_min_s, finite");
    Require(modes_per_decade >= 1, "LogCreepOptions::modes_per_decade", modes_per_decade,
            "modes_per_decade >= 1");
  }
  template <class V>
  void VisitFields(V&& v) {
    v("gamma_per_decade", gamma_per_decade, "", "creep per decade of time, fraction of the input, >= 0");
    v("tau_min_s", tau_min_s, "s", "shortest creep-mode time constant, > 0");
    v("tau_max_s", tau_max_s, "s", "longest creep-mode time constant, >= tau_min_s");
    v("modes_per_decade", modes_per_decade, "", "creep modes per decade of time constants, >= 1");
  }
};

/// Creep as a sum of first-order modes (a linear model; not the step-only law itself):
///   v = u + sum_i g w_i,   dw_i/dt = (u - w_i) / tau_i,
/// tau_i = tau_min_s 10^(i / modes_per_decade), i = 0..M with M = round(modes_per_decade
/// log10(tau_max_s / tau_min_s)), and g = gamma_per_decade / modes_per_decade. For a step of u
/// from rest, v(t) = u (1 + g sum_i (1 - e^(-t/tau_i))), which for tau_min << t << tau_max
/// follows the logarithmic law v(t) ~ u (1 + const + gamma_per_decade log10(t / tau_min)):
/// gamma_per_decade per decade of time. DC gain 1 + (M + 1) g, instantaneous gain 1.
/// Sample loop: exact ZOH of the modes (w <- e^(-T/tau) w + (1 - e^(-T/tau)) u).
class LogCreep final : public Actuator {
 public:
  /// Throws InputError for invalid options.
  explicit LogCreep(const LogCreepOptions& options = {});
  std::unique_ptr<Actuator> Clone() const override { return std::make_unique<LogCreep>(*this); }
  void Reset(double u0) override;
  double RestOutput(double u0) const override;
  double Step(double u, double ts_s) override;
  int NumStates() const override { return static_cast<int>(tau_s_.size()); }
  void InitialStates(double u0, double* z) const override;
  void BeginInterval(double, double, double, double*) override {}
  double Output(double t, double u, const double* z) const override;
  double OutputRate(double t, double u, double u_dot, const double* z) const override;
  void Derivatives(double t, double u, double u_dot, const double* z, double* z_dot) const override;
  HeldIntervalForm HeldForm() const override { return HeldIntervalForm::kLinear; }
  /// z' = diag(-1/tau_i) z + (1/tau_i) u, v = g 1' z + u (M + 1 states, the modes w_i).
  StateSpace LinearRealization() const override;
  std::string Name() const override { return "creep"; }

  /// Mode time constants tau_i (s) and the common mode gain g.
  const std::vector<double>& ModeTimeConstants() const { return tau_s_; }
  double ModeGain() const { return gain_; }

 private:
  LogCreepOptions options_;
  std::vector<double> tau_s_;
  double gain_ = 0.0;
  std::vector<double> w_;
};

// ---------------------------------------------------------------------------------------------
/// Series connection v = N_k[... N_1[u]] of actuator elements (states concatenated in order).
class ActuatorChain final : public Actuator {
 public:
  /// Takes ownership. Throws InputError when an element is null.
  explicit ActuatorChain(std::vector<std::unique_ptr<Actuator>> elements);
  ActuatorChain(const ActuatorChain& other);
  ActuatorChain& operator=(const ActuatorChain&) = delete;
  std::unique_ptr<Actuator> Clone() const override { return std::make_unique<ActuatorChain>(*this); }
  void Reset(double u0) override;
  double RestOutput(double u0) const override;
  double Step(double u, double ts_s) override;
  int NumStates() const override { return num_states_; }
  void InitialStates(double u0, double* z) const override;
  void BeginInterval(double t0, double u_before, double u_after, double* z) override;
  double Output(double t, double u, const double* z) const override;
  double OutputRate(double t, double u, double u_dot, const double* z) const override;
  void Derivatives(double t, double u, double u_dot, const double* z, double* z_dot) const override;
  /// kConstant when every element is, kLinear when every element is, else kNone.
  HeldIntervalForm HeldForm() const override;
  /// The series realization of the elements (all kLinear; throws InputError otherwise).
  StateSpace LinearRealization() const override;
  /// The elements, nested chains flattened.
  std::vector<const Actuator*> Elements() const override;
  std::string Name() const override { return "actuator chain"; }

 private:
  std::vector<std::unique_ptr<Actuator>> elements_;
  std::vector<int> offsets_;
  int num_states_ = 0;
};

/// Saturation (+-u_max_v) followed by the slew-rate limit (V per sample): e.g. the C300 amplifier of Braker & Pao Sec. II-III.
/// Throws InputError (limits <= 0).
std::unique_ptr<Actuator> MakeSaturationSlewChain(double u_max_v, double slew_max_v_per_sample);

}  // namespace spm::sim
