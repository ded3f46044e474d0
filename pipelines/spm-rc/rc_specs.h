#pragma once
// Config sections of spm-rc that are not a library's options (the library's own options structs
// - RcPlantOptions, PidOptions, RcOptions, RcStabilityOptions, RcPlantTargets, the actuator
// options - are bound directly).
#include <cmath>
#include <string>
#include <vector>

#include "spm/ident/frf.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/cvode_simulator.h"
#include "spm/sim/errors.h"
#include "spm/sim/resample.h"

namespace spm::rc_stage {

/// [tracking]: the triangle scans of Table 2 / Fig. 12 and the trajectories for the images.
struct TrackingSpec {
  std::vector<double> scan_hz = {5.0, 10.0, 25.0};  ///< scan rates (Hz); each period a whole number of samples
  double amplitude_um = 25.0;          ///< triangle amplitude (um): +-25 um in Table 2
  double prefilter_cutoff_hz = 250.0;  ///< two-pole zero-phase prefilter cutoff (Hz; sec. 4.5); 0 = none
  int periods = 20;                    ///< periods simulated per case; >= error_periods + 1
  int error_periods = 2;               ///< last periods over which e_max, e_rms are taken (paper: 2); >= 1
  bool truth = true;                   ///< also run the truth plant (CVODE with hysteresis and creep)
  double trajectory_scan_hz = 25.0;    ///< scan rate of tracking_trajectories_<f>hz.csv (Hz; Fig. 14)
  int trajectory_periods = 200;        ///< periods of that file (Fig. 14: 200 lines); 0 = no file
  double offset_um = 10.0;             ///< offset of the Fig. 13 scan (um, at trajectory_scan_hz, truth plant); 0 = none

  template <class V>
  void VisitFields(V&& v) {
    v("scan_hz", scan_hz, "Hz", "scan rates of the tracking table; whole number of samples per period");
    v("amplitude_um", amplitude_um, "um", "triangle amplitude, > 0 (Table 2: 25)");
    v("prefilter_cutoff_hz", prefilter_cutoff_hz, "Hz", "zero-phase two-pole prefilter cutoff; 0 = none");
    v("periods", periods, "", "periods simulated per case; > error_periods");
    v("error_periods", error_periods, "", "last periods for e_max, e_rms (paper: 2); >= 1");
    v("truth", truth, "", "also simulate the truth plant (CVODE, hysteresis, creep)");
    v("trajectory_scan_hz", trajectory_scan_hz, "Hz", "scan rate of the trajectory file for spm-image");
    v("trajectory_periods", trajectory_periods, "", "periods in the trajectory file (Fig. 14: 200); 0 = none");
    v("offset_um", offset_um, "um", "offset of the Fig. 13 scan at trajectory_scan_hz (truth plant); 0 = none");
  }
  void Validate() const {
    Require(!scan_hz.empty(), "TrackingSpec::scan_hz", scan_hz.size(), "at least one scan rate");
    for (double f : scan_hz) Require(std::isfinite(f) && f > 0.0, "TrackingSpec::scan_hz", f, "scan rates > 0");
    Require(std::isfinite(amplitude_um) && amplitude_um > 0.0, "TrackingSpec::amplitude_um", amplitude_um,
            "amplitude_um > 0");
    Require(std::isfinite(prefilter_cutoff_hz) && prefilter_cutoff_hz >= 0.0, "TrackingSpec::prefilter_cutoff_hz",
            prefilter_cutoff_hz, "prefilter_cutoff_hz >= 0");
    Require(error_periods >= 1, "TrackingSpec::error_periods", error_periods, "error_periods >= 1");
    Require(periods > error_periods, "TrackingSpec::periods", periods, "periods > error_periods");
    Require(std::isfinite(trajectory_scan_hz) && trajectory_scan_hz > 0.0, "TrackingSpec::trajectory_scan_hz",
            trajectory_scan_hz, "trajectory_scan_hz > 0");
    Require(trajectory_periods >= 0, "TrackingSpec::trajectory_periods", trajectory_periods, "trajectory_periods >= 0");
    Require(std::isfinite(offset_um), "TrackingSpec::offset_um", offset_um, "finite");
  }
};

/// [analysis]: frequency checks (Fig. 8, eqs. (9), (12)).
struct AnalysisSpec {
  int grid_points = 4000;   ///< points of the uniform 0..Nyquist grid; >= 100
  int m2_max = 12;          ///< crossover_hz for m2 = 0..m2_max; >= 0
  double gamma = 0.2;       ///< uncertainty bound gamma of eq. (12); >= 0
  double scan_hz = 25.0;    ///< scan rate that sets N for the stability table and krc bounds (Hz)
  int phase_m2_step = 2;    ///< phase_theta_t.csv holds m2 = 0, step, 2 step, ... <= m2_max; >= 1

  template <class V>
  void VisitFields(V&& v) {
    v("grid_points", grid_points, "", "points of the 0..Nyquist frequency grid; >= 100");
    v("m2_max", m2_max, "samples", "crossover_hz for m2 = 0..m2_max; >= 0");
    v("gamma", gamma, "", "uncertainty bound of eq. (12); >= 0");
    v("scan_hz", scan_hz, "Hz", "scan rate that sets N for the stability table; > 0");
    v("phase_m2_step", phase_m2_step, "samples", "m2 step of the phase curves in phase_theta_t.csv; >= 1");
  }
  void Validate() const {
    Require(grid_points >= 100, "AnalysisSpec::grid_points", grid_points, "grid_points >= 100");
    Require(m2_max >= 0, "AnalysisSpec::m2_max", m2_max, "m2_max >= 0");
    Require(std::isfinite(gamma) && gamma >= 0.0, "AnalysisSpec::gamma", gamma, "gamma >= 0");
    Require(std::isfinite(scan_hz) && scan_hz > 0.0, "AnalysisSpec::scan_hz", scan_hz, "scan_hz > 0");
    Require(phase_m2_step >= 1, "AnalysisSpec::phase_m2_step", phase_m2_step, "phase_m2_step >= 1");
  }
};

/// [m1_sweep]: Fig. 10, e_max versus m1 on the linear model.
struct M1SweepSpec {
  int m1_max = 12;        ///< m1 = 0..m1_max; >= 0
  double scan_hz = 25.0;  ///< scan rate (Hz; Fig. 10: 25)
  int periods = 40;       ///< periods simulated; >= 3

  template <class V>
  void VisitFields(V&& v) {
    v("m1_max", m1_max, "samples", "m1 = 0..m1_max; >= 0");
    v("scan_hz", scan_hz, "Hz", "scan rate of the m1 sweep (Fig. 10: 25)");
    v("periods", periods, "", "periods simulated per m1; >= 3");
  }
  void Validate() const {
    Require(m1_max >= 0, "M1SweepSpec::m1_max", m1_max, "m1_max >= 0");
    Require(std::isfinite(scan_hz) && scan_hz > 0.0, "M1SweepSpec::scan_hz", scan_hz, "scan_hz > 0");
    Require(periods >= 3, "M1SweepSpec::periods", periods, "periods >= 3");
  }
};

/// [fig9]: the simulated RC cases of Fig. 9 (linear model, +-amplitude triangle of [tracking],
/// prefiltered as there): one case per index of the arrays. Paper values in [paper.fig9].
struct Fig9Spec {
  std::vector<std::string> cases;      ///< row labels, e.g. "a1"; empty = no Fig. 9 table
  std::vector<int> m1;                 ///< m1 of each case (samples); >= 0
  std::vector<int> m2;                 ///< m2 of each case (samples); >= 0
  std::vector<double> krc;             ///< k_rc of each case; > 0
  std::vector<double> q_cutoff_hz;     ///< Q(z) cutoff of each case (Hz); > 0
  double scan_hz = 25.0;               ///< scan rate (Hz; Fig. 9: 25)
  int periods = 40;                    ///< periods simulated per case; > tracking.error_periods

  template <class V>
  void VisitFields(V&& v) {
    v("cases", cases, "", "labels of the Fig. 9 cases (empty = none)");
    v("m1", m1, "samples", "m1 of each case; >= 0");
    v("m2", m2, "samples", "m2 of each case; >= 0");
    v("krc", krc, "", "k_rc of each case; > 0");
    v("q_cutoff_hz", q_cutoff_hz, "Hz", "Q(z) cutoff of each case; below Nyquist");
    v("scan_hz", scan_hz, "Hz", "scan rate of the Fig. 9 simulations (paper: 25)");
    v("periods", periods, "", "periods simulated per case; > tracking.error_periods");
  }
  void Validate() const {
    const size_t n = cases.size();
    Require(m1.size() == n, "Fig9Spec::m1", m1.size(), "one m1 per case");
    Require(m2.size() == n, "Fig9Spec::m2", m2.size(), "one m2 per case");
    Require(krc.size() == n, "Fig9Spec::krc", krc.size(), "one krc per case");
    Require(q_cutoff_hz.size() == n, "Fig9Spec::q_cutoff_hz", q_cutoff_hz.size(), "one q_cutoff_hz per case");
    Require(std::isfinite(scan_hz) && scan_hz > 0.0, "Fig9Spec::scan_hz", scan_hz, "scan_hz > 0");
    Require(periods >= 3, "Fig9Spec::periods", periods, "periods >= 3");
  }
};

/// [sweep]: the grid over (m1, m2, krc, Q cutoff) and scan rates, streamed to sweep.csv.
struct SweepSpec {
  bool enabled = true;                       ///< run the sweep in this invocation
  std::vector<int> m1 = {0, 3, 6, 9};        ///< grid values of m1 (samples); >= 0
  std::vector<int> m2 = {0, 4, 7};           ///< grid values of m2 (samples); >= 0
  std::vector<double> krc = {0.2, 0.4, 1.1}; ///< grid values of k_rc; > 0
  std::vector<double> q_cutoff_hz = {250.0, 500.0, 1000.0};  ///< grid values of the Q cutoff (Hz)
  std::vector<double> scan_hz = {10.0, 25.0};  ///< grid scan rates (Hz)
  int periods = 20;                          ///< periods simulated per point; > error_periods
  int error_periods = 2;                     ///< last periods for e_max, e_rms; >= 1
  double divergence_factor = 1e3;            ///< |y| > factor max|r| stops a point as diverged; > 1
  double converge_tolerance = 0.1;           ///< a cycle has converged once its max error is within this fraction of the last cycle's; > 0
  bool spectral_radius = false;              ///< also compute each point's spectral radius (25x the cost of the stability count)

  template <class V>
  void VisitFields(V&& v) {
    v("enabled", enabled, "", "run the grid sweep in this invocation");
    v("m1", m1, "samples", "grid values of m1; >= 0");
    v("m2", m2, "samples", "grid values of m2; >= 0");
    v("krc", krc, "", "grid values of k_rc; > 0");
    v("q_cutoff_hz", q_cutoff_hz, "Hz", "grid values of the Q(z) cutoff; below Nyquist");
    v("scan_hz", scan_hz, "Hz", "grid scan rates; whole number of samples per period");
    v("periods", periods, "", "periods simulated per point; > error_periods");
    v("error_periods", error_periods, "", "last periods for e_max, e_rms; >= 1");
    v("divergence_factor", divergence_factor, "", "|y| > factor * max|r| marks a point diverged; > 1");
    v("converge_tolerance", converge_tolerance, "", "cycles to converge: max error within this fraction of the last cycle's");
    v("spectral_radius", spectral_radius, "", "also compute the spectral radius of each point (slow); else nan");
  }
  void Validate() const {
    for (int m : m1) Require(m >= 0, "SweepSpec::m1", m, "m1 >= 0");
    for (int m : m2) Require(m >= 0, "SweepSpec::m2", m, "m2 >= 0");
    for (double k : krc) Require(std::isfinite(k) && k > 0.0, "SweepSpec::krc", k, "krc > 0");
    for (double f : q_cutoff_hz) Require(std::isfinite(f) && f > 0.0, "SweepSpec::q_cutoff_hz", f, "q_cutoff_hz > 0");
    for (double f : scan_hz) Require(std::isfinite(f) && f > 0.0, "SweepSpec::scan_hz", f, "scan_hz > 0");
    Require(error_periods >= 1, "SweepSpec::error_periods", error_periods, "error_periods >= 1");
    Require(periods > error_periods, "SweepSpec::periods", periods, "periods > error_periods");
    Require(std::isfinite(divergence_factor) && divergence_factor > 1.0, "SweepSpec::divergence_factor",
            divergence_factor, "divergence_factor > 1");
    Require(std::isfinite(converge_tolerance) && converge_tolerance > 0.0, "SweepSpec::converge_tolerance",
            converge_tolerance, "converge_tolerance > 0");
  }
  long Points() const {
    return static_cast<long>(m1.size() * m2.size() * krc.size() * q_cutoff_hz.size() * scan_hz.size());
  }
};

/// [plant] keys of a given design model (bound beside the surrogate's RcPlantOptions; a model file
/// and the surrogate's pole/zero keys together are refused).
struct GivenPlantSpec {
  /// The design model G_p from this model file instead of the surrogate ("" = the surrogate of
  /// [plant]): a results.json (spm-ident's, key model_key) or a bare model object (model_key = ""),
  /// continuous (s) or discrete; converted to plant.sample_time_s when it differs (sim::ResampleZoh).
  /// Keys model_file, model_key of [plant].
  pipeline::ModelFileSpec file;
  /// Measured FRF (spm-ident's CSV format: freq_hz, re, im / mag, phase, ...) the model was
  /// identified from, for the margins against the measurement; "" = margins on the model only.
  std::string frf_file;
  /// +1, or -1 for a plant whose output counts the other way (an inverting z axis, G(1) < 0):
  /// the outputs of model_file, truth.model_file and frf_file are multiplied by it, so that the
  /// PID's gains (>= 0) give negative feedback.
  int output_sign = 1;
  sim::ResampleOptions resample;  ///< [plant.resample]: the FRF-error grid and d2c tolerances
  ident::FrfReadOptions frf;      ///< [plant.frf]: how frf_file is read (duplicates, limits)

  template <class V>
  void VisitFields(V&& v) {
    file.VisitFileFields(v, "design model file (results.json or model object); \"\" = the surrogate");
    v("frf_file", frf_file, "", "measured FRF CSV the model was identified from (margins); \"\" = none");
    v("output_sign", output_sign, "", "+1, or -1 to negate the given model, truth and FRF outputs (inverting axis)");
    v("resample", resample, "", "sample-time conversion of the given model");
    v("frf", frf, "", "reader options of frf_file");
  }
  void Validate() const {
    Require(output_sign == 1 || output_sign == -1, "GivenPlantSpec::output_sign", output_sign, "output_sign 1 or -1");
  }
};

/// [truth] model of the simulated experiments (the hysteresis and creep of [truth.*] act on it).
struct TruthModelSpec {
  /// Continuous model file (or a discrete one without delay, converted by sim::D2cZoh) of the
  /// truth plant for CVODE; "" = the surrogate G(s), or with plant.model_file the linear design
  /// model (no hysteresis, creep) unless `surrogate`. model_key "" = the file is the model object.
  pipeline::ModelFileSpec file{"", ""};
  /// The truth is the surrogate G(s) of [plant] also with plant.model_file: the surrogate's keys
  /// then stay in [plant] beside the file, which is the design model only (the paper designs on
  /// the model fitted to the FRF measured on the plant: studies/afm_rc/study.mk).
  bool surrogate = false;
  /// How the truth runs integrate a sample interval: "cvode" (CVODE BDF to [truth.cvode]'s
  /// tolerances) or "exact_zoh" (the exact sampled-data step: the hysteresis output is constant
  /// over a held sample and creep and G(s) are linear, so one ZOH discretization is exact;
  /// [truth.cvode] then only gives rest_input_v).
  sim::ContinuousIntegrator integrator = sim::ContinuousIntegrator::kCvode;

  template <class V>
  void VisitFields(V&& v) {
    file.VisitFileFields(v, "truth plant model file for CVODE; \"\" = surrogate / design model");
    v("surrogate", surrogate, "", "the truth is the surrogate of [plant] beside a design plant.model_file");
    v("integrator", integrator, "", "truth-run integrator: cvode (BDF, [truth.cvode] tolerances) or exact_zoh (exact sampled-data step)");
  }
  /// Throws InputError (TruthModelSpec::surrogate) when both a truth file and `surrogate` are given.
  void Validate() const {
    Require(!surrogate || file.model_file.empty(), "TruthModelSpec::surrogate", "true",
            "either truth.model_file or truth.surrogate, not both");
  }
};

/// [margins]: loop margins of the PID and PID + RC loops, the same section as spm-lqr's.
using MarginsSpec = pipeline::LoopMarginsOptions;

}  // namespace spm::rc_stage
