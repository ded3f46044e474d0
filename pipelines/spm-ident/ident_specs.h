#pragma once
// Config sections of spm-ident that are not a library's options: where the FRF comes from (a
// file, or a simulated swept-sine experiment on a "truth" model) and the validation band.
#include <array>
#include <cmath>
#include <string>

#include "spm/ident/frf.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/errors.h"

namespace spm::ident_stage {

/// [frf]: the measured FRF file (CSV or MATLAB .mat by extension) and its sample time.
struct FrfSourceSpec {
  std::string file;                              ///< path, relative to the TOML's folder; "" with [experiment]
  double ts_s = 4e-5;                            ///< sample time of the experiment, s, > 0
  std::string mat_path = "modelFit.frf";         ///< .mat: variable then struct fields, '.'-separated
  std::string freq_field = "freq_s";             ///< .mat: field with the frequencies in Hz
  std::string frf_field = "G_frf";               ///< .mat: field with the complex FRF
  std::string coherence_field = "S_coherence";   ///< .mat: field with the coherence ("" = none)
  ident::DuplicatePolicy duplicates = ident::DuplicatePolicy::kError;  ///< repeated frequencies
  int max_points = ident::FrfReadOptions{}.max_points;        ///< rows the reader accepts
  double max_file_mib = ident::FrfReadOptions{}.max_file_mib;  ///< file size the reader accepts, MiB

  template <class V>
  void VisitFields(V&& v) {
    v("file", file, "", "FRF data file (.csv: freq_hz,re,im[,coherence]; .mat via matio)");
    v("ts_s", ts_s, "s", "sample time, > 0");
    v("mat_path", mat_path, "", ".mat struct path, e.g. modelFit.frf");
    v("freq_field", freq_field, "", ".mat field of the frequencies (Hz)");
    v("frf_field", frf_field, "", ".mat field of the complex FRF");
    v("coherence_field", coherence_field, "", ".mat field of the coherence, empty = none");
    v("duplicates", duplicates, "", "repeated frequencies: error, average or first");
    v("max_points", max_points, "", "FRF rows accepted (more are refused while reading); >= 1");
    v("max_file_mib", max_file_mib, "MiB", "FRF file size accepted before reading; > 0");
  }
  /// The reader's options of this section.
  ident::FrfReadOptions ReadOptions() const {
    ident::FrfReadOptions read;
    read.duplicates = duplicates;
    read.max_points = max_points;
    read.max_file_mib = max_file_mib;
    return read;
  }
  void Validate() const {
    Require(ts_s > 0.0 && std::isfinite(ts_s), "FrfSourceSpec::ts_s", ts_s, "ts_s > 0");
    try {
      ReadOptions().Validate();  // the reader's own rules, named by this section's keys
    } catch (const InputError& e) {
      const auto colons = e.Where().find("::");
      throw e.WithWhere("FrfSourceSpec::" + (colons == std::string::npos ? e.Where() : e.Where().substr(colons + 2)));
    }
  }
};

/// [experiment]: a simulated swept-sine experiment on a truth model (instead of a file).
struct ExperimentSpec {
  bool enabled = false;          ///< simulate instead of reading [frf].file
  int delay_samples = 9;         ///< input delay of the truth plant, samples, >= 0
  double freq_min_hz = 10.0;     ///< lowest excitation frequency, Hz, > 0
  double freq_max_hz = 12000.0;  ///< highest excitation frequency, Hz, < Nyquist
  int points = 300;              ///< log-spaced excitation frequencies, >= 2
  bool even_grid = false;        ///< true: k / (N ts) for k = 1..points-... (dense even grid) instead of log

  template <class V>
  void VisitFields(V&& v) {
    v("enabled", enabled, "", "simulate the swept-sine experiment on [experiment.truth]");
    v("delay_samples", delay_samples, "samples", "input delay of the truth plant, >= 0");
    v("freq_min_hz", freq_min_hz, "Hz", "lowest excitation frequency, > 0");
    v("freq_max_hz", freq_max_hz, "Hz", "highest excitation frequency, below Nyquist");
    v("points", points, "", "number of excitation frequencies, >= 2");
    v("even_grid", even_grid, "", "evenly spaced frequencies instead of log-spaced");
  }
  void Validate() const {
    Require(delay_samples >= 0, "ExperimentSpec::delay_samples", delay_samples, "delay_samples >= 0");
    Require(freq_min_hz > 0.0, "ExperimentSpec::freq_min_hz", freq_min_hz, "freq_min_hz > 0");
    Require(freq_max_hz > freq_min_hz, "ExperimentSpec::freq_max_hz", freq_max_hz, "freq_max_hz > freq_min_hz");
    Require(points >= 2, "ExperimentSpec::points", points, "points >= 2");
  }
};

/// [fit]: the band and weighting of the validation figures.
struct FitSpec {
  std::array<double, 2> band_hz = {0.0, 0.0};   ///< [lo, hi] Hz; hi = 0: up to the highest point
  bool weight_by_coherence = true;             ///< weight each point by its coherence when given

  template <class V>
  void VisitFields(V&& v) {
    v("band_hz", band_hz, "Hz", "[lo, hi] band of the fit figures; hi = 0: all data");
    v("weight_by_coherence", weight_by_coherence, "", "weight points by coherence when the data have one");
  }
  void Validate() const {
    Require(band_hz[0] >= 0.0, "FitSpec::band_hz", band_hz[0], "band_hz[0] >= 0");
    Require(band_hz[1] == 0.0 || band_hz[1] > band_hz[0], "FitSpec::band_hz", band_hz[1],
            "band_hz[1] > band_hz[0] (or 0 for all data)");
  }
};

/// [refine] switch beside the library's RefineOptions.
struct RefineSwitch {
  bool enabled = true;  ///< refine ERA's model on the measured points (the written model then)
  template <class V>
  void VisitFields(V&& v) {
    v("enabled", enabled, "", "refine the ERA model by nonlinear least squares on the measured points");
  }
};

}  // namespace spm::ident_stage
