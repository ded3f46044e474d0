#pragma once
// Simulated swept-sine experiment for FRF identification (Braker & Pao, Section II-B: at each
// frequency the plant is driven by a sine; after a settling period input and output are recorded).
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "spm/sim/actuators.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Options of SweptSine.
struct SweptSineOptions {
  double amplitude_v = 1.0;        ///< sine amplitude of the command u, V, > 0
  double settle_time_s = 0.0;      ///< least settling time before the record, s, >= 0
  int settle_periods = 10;         ///< least settling periods before the record, >= 0
  int num_periods = 10;            ///< periods in the record, >= 1
  /// Snap each frequency to f = num_periods / (N ts) with the integer record length
  /// N = round(num_periods / (f ts)), so that the record holds exactly num_periods periods
  /// (no leakage in the Fourier integral); false: keep f, N rounded as above.
  bool snap_to_integer_periods = true;
  /// Output SNR in dB: noise standard deviation = RMS(noise-free y over the record) /
  /// 10^(snr_db / 20); +inf = noise-free.
  double snr_db = std::numeric_limits<double>::infinity();
  int seed = 1;                    ///< seed of the std::mt19937_64 noise generator, >= 0

  void Validate() const {
    Require(amplitude_v > 0.0 && std::isfinite(amplitude_v), "SweptSineOptions::amplitude_v",
            amplitude_v, "amplitude_v > 0, finite");
    Require(settle_time_s >= 0.0 && std::isfinite(settle_time_s), "SweptSineOptions::settle_time_s",
            settle_time_s, "settle_time_s >= 0, finite");
    Require(settle_periods >= 0, "SweptSineOptions::settle_periods", settle_periods, "settle_periods >= 0");
    Require(num_periods >= 1, "SweptSineOptions::num_periods", num_periods, "num_periods >= 1");
    Require(!std::isnan(snr_db), "SweptSineOptions::snr_db", snr_db, "snr_db not NaN");
    Require(seed >= 0, "SweptSineOptions::seed", seed, "seed >= 0");
  }
  template <class V>
  void VisitFields(V&& v) {
    v("amplitude_v", amplitude_v, "V", "sine amplitude of the command, > 0");
    v("settle_time_s", settle_time_s, "s", "least settling time before each record, >= 0");
    v("settle_periods", settle_periods, "", "least settling periods before each record, >= 0");
    v("num_periods", num_periods, "", "sine periods in each record, >= 1");
    v("snap_to_integer_periods", snap_to_integer_periods, "",
      "adjust f so that the record holds exactly num_periods periods in integer samples");
    v("snr_db", snr_db, "dB", "output SNR relative to the noise-free output RMS, inf = no noise");
    v("seed", seed, "", "seed of the mt19937_64 noise generator, >= 0");
  }
};

/// One frequency of the experiment: the recorded part after settling.
struct SweptSineRecord {
  double freq_hz = 0.0;        ///< excitation frequency actually used (after snapping), Hz
  double ts_s = 0.0;           ///< sample time, s
  int settle_samples = 0;      ///< samples simulated before the record starts
  double t_start_s = 0.0;      ///< time of the record's first sample (= settle_samples ts_s), s
  Eigen::VectorXd u;           ///< command u[k] = amplitude sin(2 pi f t_k), t_k = (settle + k) ts
  Eigen::VectorXd y;           ///< measured output (noise-free output plus noise)
  Eigen::VectorXd y_clean;     ///< noise-free output
  double noise_std = 0.0;      ///< standard deviation of the added noise (0 when noise-free)
};

/// Simulated swept sine on a discrete SISO model (ts_s > 0, input delay included): for each
/// frequency f, u(t) = amplitude_v sin(2 pi f t) from t = 0 (sample 0, model at rest), simulated
/// for settle + N samples with settle = ceil(max(settle_time_s, settle_periods / f) / ts_s)
/// (rounded robustly to integers) and N = round(num_periods / (f ts_s)); only the last N samples
/// are returned. With an actuator, v[k] = actuator.Step(u[k], ts_s) (a fresh copy at rest for 0
/// per frequency) drives the model. White Gaussian noise (Box-Muller on the mt19937_64 stream
/// seeded by std::seed_seq{seed, index of the frequency}) of standard deviation
/// RMS(y_clean) / 10^(snr_db / 20) is added to y. Deterministic: same inputs, same records.
/// The frequencies run on `threads` workers (sim::ParallelFor; 0 = all cores): each record
/// depends on its own frequency and index only, so the records do not depend on the count.
/// Preconditions: 0 < f < 1 / (2 ts_s) (below Nyquist), N >= 2.
/// Throws InputError for a continuous or non-SISO model, a frequency out of range, a record
/// shorter than 2 samples (every frequency is checked before any is simulated), threads < 0, or
/// invalid options.
std::vector<SweptSineRecord> SweptSine(const StateSpace& sys, const Eigen::VectorXd& freq_hz,
                                       const SweptSineOptions& options = {},
                                       const Actuator* actuator = nullptr, int threads = 1);

}  // namespace spm::sim
