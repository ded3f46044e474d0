#pragma once
// Config sections of spm-lqr that are not a library's options: the actuator of the "experiment",
// the simulated identification experiment, the setpoint sequence and horizon, the step sweep.
#include <cmath>
#include <string>
#include <vector>

#include "spm/design/lq/clqr.h"
#include "spm/ident/frf_csv.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/cvode_simulator.h"
#include "spm/sim/errors.h"
#include "spm/sim/resample.h"

namespace spm::lqr_stage {

/// [actuator]: the nPoint C300 input stage of the "experiment" (Sec. II, III-C).
struct ActuatorSpec {
  double u_max_v = 10.0;                 ///< saturation +-u_max_v (C300 input: +-10 V), V, > 0
  /// Slew-rate limit (Delta u)_max standing for the C300's 100 mA current limit, V per sample, > 0.
  /// The study sets the value found by the surrogate calibration (results surrogate.calibration).
  double slew_max_v_per_sample = 0.078;

  template <class V>
  void VisitFields(V&& v) {
    v("u_max_v", u_max_v, "V", "input saturation +-u_max_v, > 0");
    v("slew_max_v_per_sample", slew_max_v_per_sample, "V", "slew-rate limit per sample, > 0");
  }
  void Validate() const {
    Require(u_max_v > 0.0 && std::isfinite(u_max_v), "ActuatorSpec::u_max_v", u_max_v, "u_max_v > 0");
    Require(slew_max_v_per_sample > 0.0 && std::isfinite(slew_max_v_per_sample),
            "ActuatorSpec::slew_max_v_per_sample", slew_max_v_per_sample, "slew_max_v_per_sample > 0");
  }
};

/// [ident]: the simulated swept-sine experiment on the surrogate and ERA (Sec. II-B), or a given
/// model in its place (model_file).
struct IdentSpec {
  double freq_min_hz = 10.0;      ///< lowest excitation frequency, Hz, > 0 (paper: 10 Hz)
  double freq_max_hz = 12000.0;   ///< highest excitation frequency, Hz, below Nyquist (12.5 kHz)
  int points = 300;               ///< log-spaced frequencies, >= 2
  double amplitude_v = 1.0;       ///< sine amplitude, V, > 0
  double settle_time_s = 0.05;    ///< least settling time before each record, s, >= 0
  int num_periods = 20;           ///< periods per record, >= 1
  double noise_snr_db = 40.0;     ///< output SNR of the measurement noise, dB (inf = none)
  int seed = 7;                   ///< noise seed, >= 0
  int num_blocks = 4;             ///< sub-blocks of the FRF estimate, >= 1
  int order = 12;                 ///< n_s of ERA (paper: 12), >= 1
  int hankel_size = 200;          ///< block rows = block columns of the Hankel matrix, >= order
  bool refine = true;             ///< refine ERA's model by least squares on the measured FRF
  /// G_1 from this model file instead of the experiment and ERA (model_file "" = identify); keys
  /// model_file, model_key of [ident] (spm-lqr and spm-ident write G_1 as "model_g1"; "" = the
  /// file is the model object). A path relative to the config file's folder (also when given by
  /// --set). The file holds G_1 = {A, B, C, 0} of eq. (3), SISO, D = 0: discrete at
  /// surrogate.sample_time_s, or at another sample time or continuous, then converted to it by
  /// sim::ResampleZoh ([ident.resample]; results ident.conversion), its delay rounded to whole
  /// samples; that delay must be 0 or surrogate.delay_samples: n_d is always the surrogate's. The
  /// other [ident] keys are then unused except freq_min_hz/freq_max_hz (grid of the
  /// model-versus-truth Bode comparison). `spm-lqr design` requires it (spm-ident's
  /// results.json), `spm-lqr experiment` refuses it.
  pipeline::ModelFileSpec given;
  /// The measured FRF (spm-ident's CSV format: freq_hz, re, im / mag, phase, ...) that the given
  /// G_1 was identified from, for the loop margins against the measurement (results margins); ""
  /// = margins on the model only. With a given G_1 only (`spm-lqr run` without ident.model_file
  /// takes its own experiment's estimate; `spm-lqr design` on the afm_clqr pipeline: the
  /// experiment's frf.csv). Relative to the config file's folder.
  std::string frf_file;
  ident::FrfReadOptions frf;  ///< [ident.frf]: how frf_file is read (duplicates, limits)
  sim::ResampleOptions resample;  ///< [ident.resample]: the FRF-error grid and d2c tolerances of a conversion

  template <class V>
  void VisitFields(V&& v) {
    v("freq_min_hz", freq_min_hz, "Hz", "lowest excitation frequency, > 0");
    v("freq_max_hz", freq_max_hz, "Hz", "highest excitation frequency, below Nyquist");
    v("points", points, "", "number of log-spaced excitation frequencies, >= 2");
    v("amplitude_v", amplitude_v, "V", "sine amplitude, > 0");
    v("settle_time_s", settle_time_s, "s", "least settling time before each record, >= 0");
    v("num_periods", num_periods, "", "sine periods per record, >= 1");
    v("noise_snr_db", noise_snr_db, "dB", "output SNR of the measurement noise (inf = none)");
    v("seed", seed, "", "noise seed, >= 0");
    v("num_blocks", num_blocks, "", "sub-blocks of the FRF estimate, >= 1");
    v("order", order, "", "ERA model order n_s, >= 1");
    v("hankel_size", hankel_size, "", "block rows and columns of the ERA Hankel matrix, >= order");
    v("refine", refine, "", "refine the ERA model on the measured FRF");
    given.VisitFileFields(v, "G_1 from this model JSON file instead of identifying it (\"\" = identify)");
    v("frf_file", frf_file, "", "measured FRF CSV the given G_1 was identified from (margins); \"\" = none");
    v("frf", frf, "", "reader options of frf_file");
    v("resample", resample, "", "sample-time conversion of a given G_1 at another rate");
  }
  void Validate() const {
    Require(freq_min_hz > 0.0, "IdentSpec::freq_min_hz", freq_min_hz, "freq_min_hz > 0");
    Require(freq_max_hz > freq_min_hz, "IdentSpec::freq_max_hz", freq_max_hz, "freq_max_hz > freq_min_hz");
    Require(points >= 2, "IdentSpec::points", points, "points >= 2");
    Require(!std::isnan(noise_snr_db), "IdentSpec::noise_snr_db", noise_snr_db, "not NaN");
    Require(order >= 1, "IdentSpec::order", order, "order >= 1");
    Require(hankel_size >= order, "IdentSpec::hankel_size", hankel_size, "hankel_size >= order");
  }
};

/// [truth] (`spm-lqr design` only): the plant of the "experiment" columns, given by a model file
/// in place of the surrogate calibration that `spm-lqr run` and `spm-lqr experiment` do.
struct TruthSpec {
  /// The truth model file (model_file "" = none: the experiment columns run on G_1 itself behind
  /// the actuator limits); keys model_file, model_key of [truth]. A path relative to the config
  /// file's folder (also when given by --set). SISO, D = 0, either discrete at
  /// surrogate.sample_time_s with its own input delay, or continuous (s in rad/s): then the
  /// experiment columns integrate it by CVODE ([truth.cvode]) behind the actuator limits and
  /// surrogate.delay_samples whole samples of input delay (design::TrackingPlant), and the
  /// model-versus-truth comparison and the estimator check use its ZOH sampling with that delay.
  /// When it is the results.json of `spm-lqr experiment` (model_key "truth_model", the default;
  /// "" = the file is the model object, truth_model.json), that run's surrogate calibration
  /// (results surrogate) is carried into the design's surrogate table.
  pipeline::ModelFileSpec file{"", "truth_model"};
  sim::ContinuousSimulatorOptions cvode;  ///< [truth.cvode]: CVODE tolerances of a continuous truth

  template <class V>
  void VisitFields(V&& v) {
    file.VisitFileFields(v, "truth model file of the experiment columns (\"\" = G_1 behind the actuator)");
    v("cvode", cvode, "", "CVODE tolerances of a continuous truth");
  }
  void Validate() const {}  // any path and key: the file is checked when it is read (ReadGivenTruth)
};

/// [clqr]: the setpoint sequence (23) and the constrained LQR (28) of Sec. IV-V.
struct ClqrSpec {
  int horizon = 400;                             ///< N, samples (paper: 400), > 0
  std::vector<double> setpoints_um = {7.0, -7.0};  ///< sequence visited from rest at 0 (eq. (23)), um
  /// samples spent on each setpoint (Sec. III-C, V), >= 2 (a settling time needs two). A horizon
  /// longer than this is cut there: the next setpoint's trajectory starts, its QP still from the
  /// previous steady state (Sec. IV-B: x^2(0) = x^1_ss), which a cut trajectory has not quite
  /// reached; clqr.moves[] peaks are over all N planned inputs, settling.table's over the applied.
  int samples_per_setpoint = 800;
  design::ClqrFormulation formulation = design::ClqrFormulation::kSparse;  ///< QP path: sparse or dense (Ipopt), riccati (structured interior point)
  bool cross_check = true;                       ///< also solve each move by the other path (riccati <-> sparse Ipopt) and report the difference
  /// Bound each move's first step |u(0) - u(-1)| by the slew limit too, u(-1) the input applied
  /// before the move (the previous setpoint's u_ss, 0 from rest); false = the paper's (28e),
  /// k = 1..N-1 (design::ClqrOptions::slew_from_previous_input).
  bool slew_from_previous_input = false;

  template <class V>
  void VisitFields(V&& v) {
    v("horizon", horizon, "", "constrained-LQR horizon N in samples, > 0");
    v("setpoints_um", setpoints_um, "um", "setpoints visited in order from rest at 0");
    v("samples_per_setpoint", samples_per_setpoint, "", "samples spent on each setpoint, >= 2 (a longer horizon is cut there)");
    v("formulation", formulation, "", "QP formulation: sparse or dense (Ipopt), riccati (structured interior point)");
    v("cross_check", cross_check, "", "solve each move by the other path too (riccati <-> sparse) and report the difference");
    v("slew_from_previous_input", slew_from_previous_input, "",
      "also bound the first step |u(0) - u(-1)| by the slew limit (u(-1): the previous setpoint's u_ss); false = the paper's (28e), k = 1..N-1");
  }
  void Validate() const {
    Require(horizon > 0, "ClqrSpec::horizon", horizon, "horizon > 0");
    Require(!setpoints_um.empty(), "ClqrSpec::setpoints_um", setpoints_um.size(), "at least one setpoint");
    for (double s : setpoints_um) Require(std::isfinite(s), "ClqrSpec::setpoints_um", s, "finite setpoints");
    Require(samples_per_setpoint >= 2, "ClqrSpec::samples_per_setpoint", samples_per_setpoint,
            "samples_per_setpoint >= 2");
  }
};

/// [sweep]: the first-step sweep of Fig. 5 (linear feedback, "experiment").
struct SweepSpec {
  double step_min_um = 1.0;        ///< smallest first step, um, > 0
  double step_max_um = 10.0;       ///< largest first step, um, >= step_min_um
  double step_inc_um = 0.25;       ///< increment, um, > 0
  double breakdown_factor = 2.0;   ///< broken: settles later than this times the smallest step's time (or never), > 1

  template <class V>
  void VisitFields(V&& v) {
    v("step_min_um", step_min_um, "um", "smallest first step, > 0");
    v("step_max_um", step_max_um, "um", "largest first step, >= step_min_um");
    v("step_inc_um", step_inc_um, "um", "increment of the sweep, > 0");
    v("breakdown_factor", breakdown_factor, "", "settling-time factor over the smallest step that counts as breakdown, > 1");
  }
  void Validate() const {
    Require(step_min_um > 0.0, "SweepSpec::step_min_um", step_min_um, "step_min_um > 0");
    Require(step_max_um >= step_min_um, "SweepSpec::step_max_um", step_max_um, "step_max_um >= step_min_um");
    Require(step_inc_um > 0.0, "SweepSpec::step_inc_um", step_inc_um, "step_inc_um > 0");
    Require(breakdown_factor > 1.0, "SweepSpec::breakdown_factor", breakdown_factor, "breakdown_factor > 1");
  }
};

/// [fitted_offline]: the Table I rows (settling.table labels) that a surrogate parameter was
/// tuned to outside the run, by a scan (studies/afm_clqr/README.md). Their computed values are
/// fitted, not predictions (issue 13): results mark them kind "fitted" with `parameter` as the key.
struct OfflineFitSpec {
  std::string parameter;            ///< the config key that was tuned, e.g. "surrogate.real_zero_hz"
  std::vector<std::string> rows;    ///< settling.table labels it was tuned to, e.g. "clqr_sim_1"

  template <class V>
  void VisitFields(V&& v) {
    v("parameter", parameter, "", "config key of the surrogate parameter tuned by an offline scan");
    v("rows", rows, "", "Table I rows (settling.table labels) it was tuned to");
  }
  void Validate() const {
    Require(rows.empty() || !parameter.empty(), "OfflineFitSpec::parameter", "\"\"", "named when rows are given");
  }
};

/// [estimator_check]: the long simulation comparing the estimators (13) and (19)-(20).
struct EstimatorCheckSpec {
  int samples = 20000;   ///< samples of the random-input record, >= 1
  int seed = 3;          ///< seed of the input, >= 0
  template <class V>
  void VisitFields(V&& v) {
    v("samples", samples, "", "samples of the comparison record, >= 1");
    v("seed", seed, "", "seed of the random input, >= 0");
  }
  void Validate() const {
    Require(samples >= 1, "EstimatorCheckSpec::samples", samples, "samples >= 1");
    Require(seed >= 0, "EstimatorCheckSpec::seed", seed, "seed >= 0");
  }
};

}  // namespace spm::lqr_stage
