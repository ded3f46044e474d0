#pragma once
// Surrogate of the PicoPlus piezotube x axis of Aridogan, Shan & Leang (ASME JDSMC 2009), whose
// 12th-order G(s) (Fig. 6) is not published: a parametric G(s) (DC gain, a delay as a Pade
// all-pass, resonant pole pairs, zero pairs), ZOH-sampled at 10 kHz, and its calibration with
// NLopt against the facts the paper does publish (Fig. 8 crossovers, Fig. 7 PID errors, Table 1).
//
//   G(s) = K  P_n(s tau)  prod_i w_i^2 / (s^2 + 2 zeta_i w_i s + w_i^2)
//               prod_j (s^2 + 2 zeta_zj w_zj s + w_zj^2) / w_zj^2,
// P_n the [n/n] Pade approximant of e^{-s tau} (all-pass: n right-half-plane zeros mirroring n
// left-half-plane poles), so G(0) = K. Output in sensor volts (96 um/V, section 4.1), input in V.
#include <limits>
#include <string>
#include <vector>

#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/actuators.h"
#include "spm/sim/solver_report.h"
#include "spm/plants/calibration_table.h"
#include "spm/sim/state_space.h"

namespace spm::plants {

/// Parameters of the surrogate G(s) (section "plant" of a study).
struct RcPlantOptions {
  double dc_gain = 0.5;          ///< G(0), sensor V per input V; > 0
  double delay_s = 6e-4;         ///< delay tau of the Pade all-pass (s); >= 0 (0: no all-pass)
  int pade_order = 6;            ///< order n of the [n/n] Pade approximant; 1..10 (ignored when delay_s = 0)
  std::vector<double> pole_freq_hz = {1200.0, 2600.0, 4000.0};  ///< natural frequencies of the pole pairs (Hz); > 0
  std::vector<double> pole_zeta = {0.08, 0.1, 0.3};   ///< damping of each pole pair; (0, 1)
  std::vector<double> zero_freq_hz = {2400.0};        ///< natural frequencies of the zero pairs (Hz); > 0
  std::vector<double> zero_zeta = {0.1};              ///< damping of each zero pair; (-1, 1), < 0 right half plane
  double sample_time_s = 1e-4;   ///< ZOH sample time T_s of G_p(z) (s); > 0 (paper: 10 kHz)
  double sensor_um_per_v = 96.0; ///< inductive sensor gain of the x axis (um/V, section 4.1); > 0

  /// Throws InputError "Violated constraint: ..." naming RcPlantOptions::<field>.
  void Validate() const;
  /// Number of poles of G(s): pade_order (when delay_s > 0) + 2 #pole pairs.
  int Order() const;

  template <class V>
  void VisitFields(V&& v) {
    v("dc_gain", dc_gain, "V/V", "G(0), sensor volts per input volt; > 0");
    v("delay_s", delay_s, "s", "delay of the Pade all-pass factor; >= 0");
    v("pade_order", pade_order, "", "order of the [n/n] Pade approximant of the delay; 1..10");
    v("pole_freq_hz", pole_freq_hz, "Hz", "natural frequencies of the resonant pole pairs; > 0");
    v("pole_zeta", pole_zeta, "", "damping ratios of the pole pairs; (0, 1)");
    v("zero_freq_hz", zero_freq_hz, "Hz", "natural frequencies of the zero pairs; > 0");
    v("zero_zeta", zero_zeta, "", "damping ratios of the zero pairs; (-1, 1), negative = right half plane");
    v("sample_time_s", sample_time_s, "s", "ZOH sample time of G_p(z); > 0");
    v("sensor_um_per_v", sensor_um_per_v, "um/V", "sensor gain of the x axis; > 0");
  }
};

/// G(s) as a continuous ZPK (s in rad/s) with G(0) = dc_gain (the gain is dc_gain times
/// prod(-p) / prod(-z), real). Throws InputError (invalid options).
sim::Zpk RcPlantZpk(const RcPlantOptions& plant);

/// G(s) as a continuous state-space model (sim::ZpkToStateSpace of RcPlantZpk).
sim::StateSpace RcPlantContinuous(const RcPlantOptions& plant);

/// G_p(z): sim::C2dZoh of RcPlantContinuous at plant.sample_time_s (the paper's c2d).
sim::StateSpace RcPlantDiscrete(const RcPlantOptions& plant);

/// The published facts the surrogate is calibrated against (section "calibration.targets").
/// Paper values: no defaults (NaN, -1 or empty); the study TOML sets each with its source, and
/// Validate() rejects a field left unset.
struct RcPlantTargets {
  /// theta_T crosses -90 deg at m2 = 0 (Hz; calibration.targets.crossover_m2_0_hz, sec. 4.4); > 0
  double crossover_m2_0_hz = std::numeric_limits<double>::quiet_NaN();
  /// crossover at m2 = 7 (Hz; calibration.targets.crossover_m2_7_hz, sec. 4.4, Fig. 8 inset); > 0
  double crossover_m2_7_hz = std::numeric_limits<double>::quiet_NaN();
  /// the crossover stops growing at this m2 (calibration.targets.crossover_peak_m2, Fig. 8 caption); >= 1
  int crossover_peak_m2 = -1;
  int crossover_m2_max = 12;           ///< m2 = 0..crossover_m2_max are evaluated; > crossover_peak_m2, >= 7
  /// PID triangle e_max at 1 Hz (%; calibration.targets.pid_emax_1hz_pct, sec. 4.3, Fig. 7(c)); > 0
  double pid_emax_1hz_pct = std::numeric_limits<double>::quiet_NaN();
  /// PID triangle e_max at 25 Hz (%; calibration.targets.pid_emax_25hz_pct, sec. 4.3, Fig. 7(c)); > 0
  double pid_emax_25hz_pct = std::numeric_limits<double>::quiet_NaN();
  /// Table 1 rows m2 (samples; calibration.targets.table1_m2); non-empty, >= 0
  std::vector<int> table1_m2;
  /// Table 1 columns, Q cutoff (Hz; calibration.targets.table1_cutoff_hz); non-empty, > 0
  std::vector<double> table1_cutoff_hz;
  /// Table 1 stable (1) / unstable (0), row-major (m2 rows, cutoff columns;
  /// calibration.targets.table1_stable); one flag per cell
  std::vector<int> table1_stable;
  /// k_rc of Table 1 (calibration.targets.table1_krc, sec. 4.4); > 0
  double table1_krc = std::numeric_limits<double>::quiet_NaN();
  /// scan rate giving N for Table 1 (Hz; calibration.targets.table1_scan_hz; not printed: an
  /// assumption of the study); > 0
  double table1_scan_hz = std::numeric_limits<double>::quiet_NaN();

  /// Throws InputError "Violated constraint: ..." naming RcPlantTargets::<field> (unset included).
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("crossover_m2_0_hz", crossover_m2_0_hz, "Hz", "theta_T -90 deg crossover at m2 = 0 (sec. 4.4); required, > 0");
    v("crossover_m2_7_hz", crossover_m2_7_hz, "Hz", "crossover at m2 = 7 (sec. 4.4, Fig. 8 inset); required, > 0");
    v("crossover_peak_m2", crossover_peak_m2, "",
      "m2 where the crossover stops growing (Fig. 8 caption); required, >= 1");
    v("crossover_m2_max", crossover_m2_max, "", "largest m2 evaluated for the peak; > crossover_peak_m2");
    v("pid_emax_1hz_pct", pid_emax_1hz_pct, "%", "PID triangle e_max at 1 Hz (sec. 4.3, Fig. 7(c)); required, > 0");
    v("pid_emax_25hz_pct", pid_emax_25hz_pct, "%", "PID triangle e_max at 25 Hz (sec. 4.3, Fig. 7(c)); required, > 0");
    v("table1_m2", table1_m2, "samples", "Table 1 rows m2; required");
    v("table1_cutoff_hz", table1_cutoff_hz, "Hz", "Table 1 columns, Q cutoff; required");
    v("table1_stable", table1_stable, "", "Table 1 stable (1) / unstable (0), row-major; required");
    v("table1_krc", table1_krc, "", "k_rc of Table 1 (sec. 4.4); required, > 0");
    v("table1_scan_hz", table1_scan_hz, "Hz", "scan rate that sets N for Table 1 (assumption); required, > 0");
  }
};

/// Settings of the calibration (section "calibration").
struct RcPlantCalibrationOptions {
  int max_evaluations = 1500;    ///< NLopt evaluation budget; >= 1
  double xtol_rel = 1e-4;        ///< NLopt relative tolerance on the parameters; >= 0
  double freq_range = 1.6;       ///< each frequency (and the delay, the DC gain) may move by this factor; > 1
  int grid_points = 3000;        ///< points of the uniform 0..Nyquist grid of the frequency checks; >= 100
  int pid_periods = 4;           ///< periods simulated for the PID errors (last 2 measured); >= 3
  double prefilter_cutoff_hz = 250.0;  ///< zero-phase prefilter of the PID triangles (Hz, assumption)
  double weight_crossover = 1.0;    ///< weight of the crossover residuals
  double weight_peak = 1.0;         ///< weight of the crossover-peak residual
  double weight_pid_1hz = 0.05;     ///< weight of the 1 Hz PID residual (a linear loop cannot reach it)
  double weight_pid_25hz = 1.0;     ///< weight of the 25 Hz PID residual
  double weight_table1 = 1.0;       ///< weight of the Table 1 small-gain hinge residuals
  double table1_margin = 0.02;      ///< small-gain margin asked of each Table 1 cell (hinge); >= 0
  /// The parameters the calibration moves, by RcPlantParameterNames ("dc_gain", "delay_s",
  /// "pole_freq_hz.0", "pole_zeta.0", ...); empty = every parameter. The others stay as given
  /// (assumed). CalibrateRcPlant asks for no more free parameters than fitted facts.
  std::vector<std::string> free;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("max_evaluations", max_evaluations, "", "NLopt evaluation budget; >= 1");
    v("xtol_rel", xtol_rel, "", "NLopt relative parameter tolerance; >= 0");
    v("freq_range", freq_range, "", "factor by which frequencies, delay and DC gain may move; > 1");
    v("grid_points", grid_points, "", "points of the 0..Nyquist grid for the frequency checks; >= 100");
    v("pid_periods", pid_periods, "", "periods simulated for the PID errors; >= 3");
    v("prefilter_cutoff_hz", prefilter_cutoff_hz, "Hz", "zero-phase prefilter of the PID triangles");
    v("weight_crossover", weight_crossover, "", "weight of the crossover residuals; >= 0");
    v("weight_peak", weight_peak, "", "weight of the crossover-peak residual; >= 0");
    v("weight_pid_1hz", weight_pid_1hz, "", "weight of the 1 Hz PID residual; >= 0");
    v("weight_pid_25hz", weight_pid_25hz, "", "weight of the 25 Hz PID residual; >= 0");
    v("weight_table1", weight_table1, "", "weight of the Table 1 hinge residuals; >= 0");
    v("table1_margin", table1_margin, "", "small-gain margin asked of each Table 1 cell; >= 0");
    v("free", free, "", "parameters the calibration moves (dc_gain, delay_s, pole_freq_hz.<i>, ...); empty = all");
  }
};

/// Names of the calibration parameters of `plant`, in the calibration's order: "dc_gain",
/// "delay_s", "pole_freq_hz.<i>", "pole_zeta.<i>", "zero_freq_hz.<i>", "zero_zeta.<i>".
std::vector<std::string> RcPlantParameterNames(const RcPlantOptions& plant);

/// The values of those parameters, in the same order (plain units: V/V, s, Hz, damping).
std::vector<double> RcPlantParameterValues(const RcPlantOptions& plant);

/// The number of published facts the calibration is fitted on: the two crossovers
/// (weight_crossover > 0), the peak (weight_peak), each PID error, and every Table 1 cell
/// (weight_table1). A calibration with more free parameters than this is underdetermined.
int FittedFactCount(const RcPlantCalibrationOptions& options, const RcPlantTargets& targets);

/// Whether the calibration is fitted on a published fact (its weight in RcPlantObjective is > 0),
/// by the fact's key in calibration.targets: "crossover_m2_0_hz" and "crossover_m2_7_hz"
/// (weight_crossover), "crossover_peak_m2" (weight_peak), "pid_emax_1hz_pct", "pid_emax_25hz_pct",
/// "table1_stable" (weight_table1). A fact of weight 0 is held out: what the surrogate gives for
/// it is a prediction. Throws InputError for any other key.
bool IsFittedRcFact(const RcPlantCalibrationOptions& options, const std::string& target_key);

/// What the surrogate achieves on each published fact.
struct RcPlantFacts {
  std::vector<double> crossover_hz;   ///< crossover for m2 = 0..m2_max (Hz; Nyquist when none)
  int crossover_peak_m2 = 0;          ///< argmax of crossover_hz (first maximum within 1e-9 relative)
  double pid_emax_1hz_pct = 0.0;      ///< linear PID loop, 1 Hz triangle
  double pid_emax_25hz_pct = 0.0;     ///< linear PID loop, 25 Hz triangle
  std::vector<double> table1_margin;  ///< small-gain margin min(1 - |Q||1 - k z^m2 T|) per cell
  std::vector<int> table1_exact_stable;  ///< exact stability per cell (ExactStability)
  std::vector<double> table1_spectral_radius;  ///< spectral radius per cell
  int table1_small_gain_matches = 0;  ///< cells where (margin > 0) equals the paper's stable flag
  int table1_exact_matches = 0;       ///< cells where exact stability equals the paper's flag
  bool pid_loop_stable = false;       ///< Assumption 2
};

/// Evaluates every fact for a plant. exact = false skips ExactStability (calibration loop) and,
/// when options.weight_table1 is 0, the Table 1 cells altogether (table1_* empty and 0: they do
/// not enter RcPlantObjective then). `threads` workers (sim::ParallelFor: 0 = all cores) run the
/// frequency-domain facts beside the PID triangles and the exact Table 1 cells side by side; the
/// facts do not depend on the thread count (bit for bit).
/// Throws InputError (invalid options).
RcPlantFacts EvaluateRcPlantFacts(const RcPlantOptions& plant, const design::PidOptions& pid,
                                  const RcPlantTargets& targets, const RcPlantCalibrationOptions& options,
                                  bool exact = true, int threads = 1);

/// The same facts of a given discrete SISO design model G_p(z) (delay-free: its delay appended as
/// states; ts_s = pid.sample_time_s): what EvaluateRcPlantFacts computes after RcPlantDiscrete.
/// `threads` as EvaluateRcPlantFacts.
/// Throws InputError (invalid options, model not discrete SISO at the PID's sample time).
RcPlantFacts EvaluateRcModelFacts(const sim::StateSpace& gp, const design::PidOptions& pid,
                                  const RcPlantTargets& targets, const RcPlantCalibrationOptions& options,
                                  bool exact = true, int threads = 1);

/// Weighted least-squares objective of the calibration: sum of w r^2 with relative residuals of
/// the crossovers and PID errors, the peak residual sum_{m < peak} max(0, c_m - c_{m+1}) / f_N +
/// sum_{m > peak} max(0, c_m - c_peak) / f_N (c the crossover, f_N Nyquist), and the Table 1
/// hinges max(0, margin_req - margin) (stable cells) / max(0, margin + margin_req) (unstable
/// cells). An unstable PID loop (Assumption 2) gives 1e6.
double RcPlantObjective(const RcPlantFacts& facts, const RcPlantTargets& targets,
                          const RcPlantCalibrationOptions& options);

/// Result of the calibration; solver holds NLopt's report (sim::RunNlopt).
/// The calibration table of the tube (the facts of RcPlantObjective): ids are the keys of
/// calibration.targets ("crossover_m2_0_hz", "crossover_m2_7_hz", "crossover_peak_m2",
/// "pid_emax_1hz_pct", "pid_emax_25hz_pct", "table1_small_gain_matches", "table1_exact_matches"),
/// fitted_field "targets.<key>" (the two Table 1 rows: "targets.table1_stable") where
/// IsFittedRcFact says the fact is fitted. A crossover the facts lack (fewer m2 evaluated) is NaN.
CalibrationTable RcCalibrationTable(const RcPlantFacts& facts, const RcPlantTargets& targets,
                                    const RcPlantCalibrationOptions& options);

struct RcPlantCalibration {
  RcPlantOptions plant;     ///< calibrated parameters
  RcPlantFacts facts;            ///< facts of the calibrated plant (exact stability included)
  double objective_start = 0.0;    ///< objective at the start plant
  double objective = 0.0;          ///< objective at the result
  int evaluations = 0;             ///< objective evaluations used (the start's included)
  /// NLopt's report: native_code the nlopt_result, native_name its name, iterations NLopt's
  /// own evaluations (evaluations less the start's).
  sim::SolverReport solver;
  bool Ok() const { return solver.Ok(); }
};

/// Calibrates the free parameters of `start` (options.free, default all: dc_gain, delay_s, every
/// pole/zero frequency on a log scale within freq_range of the start, and damping, pole zeta in
/// [0.01, 0.9], zero zeta in [-0.9, 0.9]) by NLopt's derivative-free Sbplx (LN_SBPLX) on
/// RcPlantObjective (the PID, the targets, the structure - Pade order, numbers of pairs - and
/// the other parameters are fixed). Deterministic; each evaluation on `threads` workers as
/// EvaluateRcPlantFacts (the result does not depend on the thread count, bit for bit). Throws
/// InputError (invalid options, an unknown or repeated free parameter, more free parameters than
/// FittedFactCount); NLopt failures are returned in solver (not thrown).
RcPlantCalibration CalibrateRcPlant(const RcPlantOptions& start, const design::PidOptions& pid,
                                    const RcPlantTargets& targets, const RcPlantCalibrationOptions& options,
                                    int threads = 1);

}  // namespace spm::plants
