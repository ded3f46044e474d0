#pragma once
// Truth surrogate of the nPoint NPXY100A x-axis behind the nPoint C300 amplifier (Braker & Pao
// Sec. II; the paper does not publish its model): a 12-state continuous model (five lightly
// damped modes, the first two near 350 Hz and 1000 Hz, three complex zero pairs, a low-frequency
// real pole-zero pair, a real roll-off pole) sampled by ZOH at 25 kHz with n_d = 9 samples of
// input delay, and the calibration of its free parameters against the paper's published facts
// with NLopt (derivative-free BOBYQA on a least-squares mismatch).
#include <Eigen/Dense>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <memory>

#include "spm/design/lq/braker_pao_recipe.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/plants/calibration_table.h"
#include "spm/sim/actuators.h"
#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::plants {

/// Parameters of the surrogate (section "surrogate" of the study).
struct StageSurrogateParams {
  double dc_gain_um_per_v = 10.0;   ///< static gain of the stage + amplifier, um/V (100 um over +-10 V: ~5-10); != 0
  /// Natural frequencies of the five complex pole pairs, Hz (paper: resonances near 350 and 1000 Hz); > 0
  std::vector<double> mode_freq_hz = {350.0, 1000.0, 2300.0, 4200.0, 7000.0};
  std::vector<double> mode_damping = {0.02, 0.015, 0.03, 0.04, 0.05};  ///< their damping ratios, (0, 1)
  std::vector<double> zero_freq_hz = {600.0, 1800.0, 5000.0};  ///< natural frequencies of the complex zero pairs, Hz; > 0
  std::vector<double> zero_damping = {0.03, 0.03, 0.04};       ///< their damping ratios, (0, 1)
  double real_pole_hz = 30.0;       ///< low-frequency real pole, Hz (pole at -2 pi f); > 0
  double real_zero_hz = 35.0;       ///< its neighbouring real zero, Hz; > 0
  double rolloff_pole_hz = 9000.0;  ///< real roll-off pole, Hz; > 0
  double sample_time_s = 4e-5;      ///< ZOH sample time (25 kHz); > 0
  int delay_samples = 9;            ///< input delay n_d of the C300 DSP (360 us); >= 0

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("dc_gain_um_per_v", dc_gain_um_per_v, "um/V", "static gain of stage and amplifier, != 0");
    v("mode_freq_hz", mode_freq_hz, "Hz", "natural frequencies of the complex pole pairs, > 0");
    v("mode_damping", mode_damping, "", "damping ratios of the complex pole pairs, (0, 1)");
    v("zero_freq_hz", zero_freq_hz, "Hz", "natural frequencies of the complex zero pairs, > 0");
    v("zero_damping", zero_damping, "", "damping ratios of the complex zero pairs, (0, 1)");
    v("real_pole_hz", real_pole_hz, "Hz", "low-frequency real pole, > 0");
    v("real_zero_hz", real_zero_hz, "Hz", "its neighbouring real zero, > 0");
    v("rolloff_pole_hz", rolloff_pole_hz, "Hz", "real roll-off pole, > 0");
    v("sample_time_s", sample_time_s, "s", "ZOH sample time, > 0");
    v("delay_samples", delay_samples, "samples", "input delay n_d, >= 0");
  }
};

/// The surrogate: continuous ZPK G(s) = k prod(s - z) / prod(s - p) with the complex pairs
/// s = w (-zeta +- j sqrt(1 - zeta^2)), w = 2 pi f, the real pole/zero at -2 pi f and k set so that
/// G(0) = dc_gain_um_per_v; ZOH at sample_time_s, input_delay_samples = delay_samples.
/// States: 2 #modes + 2 (12 with the defaults), rescaled by a diagonal similarity so that every
/// state has equal controllability and observability Gramian diagonals (the cascade realisation
/// carries the whole gain on C, |C| ~ 1e22, which spoils the eigenvalues of closed loops built
/// from it). Throws InputError (params: sizes, ranges, more zeros than poles).
sim::StateSpace BuildStageSurrogate(const StageSurrogateParams& params);

/// Reference to one scalar of the parameters by name: "dc_gain_um_per_v", "real_pole_hz",
/// "real_zero_hz", "rolloff_pole_hz", "mode_freq_hz.<i>", "mode_damping.<i>", "zero_freq_hz.<i>",
/// "zero_damping.<i>". Throws InputError for an unknown name or index.
double& SurrogateParameter(StageSurrogateParams& params, const std::string& name);

/// The H-infinity controller D(z) of eq. (1) (Butterworth 2011), 25 kHz, as a discrete SISO model
/// acting on the position error in the units of the plant it was designed for.
sim::StateSpace HinfController(double sample_time_s = 4e-5);

/// Options of the calibration (section "surrogate.calibration" of the study).
struct SurrogateCalibrationOptions {
  bool enabled = true;          ///< run the calibration (false: the parameters as given)
  /// Parameters NLopt moves (names as SurrogateParameter), each within [lower, upper].
  std::vector<std::string> free = {"real_pole_hz", "real_zero_hz"};
  std::vector<double> lower = {20.0, 20.0};    ///< lower bounds, one per free parameter
  std::vector<double> upper = {400.0, 400.0};  ///< upper bounds, one per free parameter
  // Paper values: no defaults (NaN); the study TOML sets each with its source, Validate() rejects
  // one left unset.
  /// linear-feedback 0 -> step settling in simulation (s; surrogate.calibration.target_settling_s,
  /// Table I); > 0
  double target_settling_s = std::numeric_limits<double>::quiet_NaN();
  /// the first setpoint y_ref^1 (um; surrogate.calibration.step_um, eq. (23)); > 0
  double step_um = std::numeric_limits<double>::quiet_NaN();
  /// first-step size beyond which linear feedback breaks down (um;
  /// surrogate.calibration.target_threshold_um, Sec. III-C / Fig. 5); > 0
  double target_threshold_um = std::numeric_limits<double>::quiet_NaN();
  double breakdown_factor = 2.0;       ///< a response has broken down when it settles later than this times the linear simulation (or never); > 1
  int samples = 800;                   ///< samples per setpoint (Sec. III-C); >= 10
  int max_evaluations = 200;           ///< NLopt evaluation limit; >= 1
  double xtol_rel = 1e-4;              ///< NLopt relative parameter tolerance; > 0
  /// D(z) of eq. (1) is applied to y / hinf_output_scale (it was designed for a unit-DC-gain plant
  /// model); 0 = use dc_gain_um_per_v.
  double hinf_output_scale = 0.0;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("enabled", enabled, "", "calibrate the free parameters with NLopt");
    v("free", free, "", "names of the parameters moved by the calibration");
    v("lower", lower, "", "lower bounds of the free parameters");
    v("upper", upper, "", "upper bounds of the free parameters");
    v("target_settling_s", target_settling_s, "s",
      "target 1 % settling of the linear design, 0 -> step_um, simulation (Table I); required, > 0");
    v("step_um", step_um, "um", "first setpoint of the sequence (eq. (23)); required, > 0");
    v("target_threshold_um", target_threshold_um, "um",
      "first-step size beyond which linear feedback breaks down (Fig. 5); required, > 0");
    v("breakdown_factor", breakdown_factor, "", "settling later than this times the linear simulation counts as breakdown");
    v("samples", samples, "", "samples per setpoint");
    v("max_evaluations", max_evaluations, "", "NLopt evaluation limit");
    v("xtol_rel", xtol_rel, "", "NLopt relative parameter tolerance");
    v("hinf_output_scale", hinf_output_scale, "um", "output scale under which D(z) of eq. (1) sees the plant; 0 = DC gain");
  }
};

/// The linear design on a model used by the calibration: K_aug by the III-B recipe and PlacePoles
/// on G_3 of the model; its 0 -> step response (state feedback on the exact model, the observer
/// then reproduces the state exactly) with settling and commanded slew peak.
struct LinearDesignFacts {
  Eigen::MatrixXd K_aug;                 ///< 1 x (1 + n_s + n_d)
  std::optional<double> settling_s;      ///< 1 % settling of 0 -> step (sim)
  double max_abs_du_per_um = 0.0;        ///< commanded slew peak per um of step, V/sample/um
  double max_abs_u_per_um = 0.0;         ///< commanded input peak per um, V/um
};
LinearDesignFacts LinearDesignOn(const sim::StateSpace& g1, const design::PoleRecipeOptions& recipe, double step_um,
                                 int samples);

/// Closed loop of D(z) (eq. (1)) with the model (Fig. 3): stability and the 10-90 % rise time.
struct HinfLoopFacts {
  double max_abs_pole = 0.0;            ///< spectral radius of the closed loop (< 1: stable)
  std::optional<double> rise_time_s;    ///< 10-90 % rise of the unit-step response (nullopt if unstable)
  double overshoot_pct = 0.0;
};
HinfLoopFacts HinfLoopOn(const sim::StateSpace& g1_with_delay, double output_scale, int samples);

struct SurrogateCalibration {
  StageSurrogateParams params;       ///< calibrated parameters
  double slew_max_v_per_sample = 0;  ///< slew limit with which the limit is reached at target_threshold_um
  std::vector<double> free_values;   ///< final values of the free parameters
  /// NLopt's report (sim::RunNlopt): native_code the nlopt_result, native_name its name,
  /// iterations the objective evaluations; status kNotRun, native_name "not_run" when the
  /// calibration is disabled or has no free parameter.
  sim::SolverReport solver;
  double objective = 0.0;            ///< final squared relative settling mismatch
  /// Facts computed on the calibrated surrogate (settling, D(z) loop); fitted_field relative to
  /// SurrogateCalibrationOptions, set only when the calibration ran (enabled).
  CalibrationTable rows;
  LinearDesignFacts linear;          ///< of the calibrated surrogate
  HinfLoopFacts hinf;
  /// NLopt converged, or the calibration was not asked for (disabled, no free parameter).
  bool Ok() const { return solver.Ok() || solver.status == sim::SolverStatus::kNotRun; }
};


/// Slew limit (du)_max (V per sample) at the edge of breakdown of the first step of `threshold`:
/// bisection in log between the linear design's commanded slew peak (never limited) and 1e-3 of
/// it; broken = settles later than breakdown_factor times the unlimited response, or never
/// (SimulateSetpoints of the controller on the plant behind MakeActuatorChain(u_max_v, .); a
/// continuous plant through CVODE, design::TrackingPlant). Returns the smallest limit found not
/// to break down (to 1e-4 relative).
double CalibrateSlewLimit(const design::TrackingPlant& plant, const design::TrackingController& controller, double u_max_v,
                          double threshold, int samples, double breakdown_factor);

/// Calibrates the free parameters (NLopt LN_BOBYQA, bounds as given) to match
/// target_settling_s of the linear design on the surrogate, then finds the slew limit (du)_max by
/// bisection at which the first step of target_threshold_um is at the edge of breakdown (behind
/// saturation u_max_v) and evaluates the D(z) loop. Throws InputError (options, params, names);
/// NLopt failures are reported in solver (not thrown).
SurrogateCalibration CalibrateSurrogate(const StageSurrogateParams& initial, const design::PoleRecipeOptions& recipe,
                                        const SurrogateCalibrationOptions& options, double u_max_v);

}  // namespace spm::plants
