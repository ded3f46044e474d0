#pragma once
// Model specifications as they appear in study TOML files.
#include <complex>
#include <string>
#include <vector>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::pipeline {

/// A SISO model given by zeros, poles and gain: G(s) = gain prod(s - z) / prod(s - p).
/// Units are the study's (the STM models: s in rad/ms, output angstrom per volt).
struct ZpkSpec {
  double gain = 1.0;                          ///< K in G = K prod(s - z)/prod(s - p), nonzero
  std::vector<std::complex<double>> zeros;    ///< [re, im] pairs, conjugates complete
  std::vector<std::complex<double>> poles;    ///< [re, im] pairs, conjugates complete, #poles >= #zeros
  double ts_s = 0.0;                          ///< 0 = continuous

  template <class V>
  void VisitFields(V&& v) {
    v("gain", gain, "", "K of the ZPK form, nonzero");
    v("zeros", zeros, "", "zeros as [re, im] pairs");
    v("poles", poles, "", "poles as [re, im] pairs");
    v("ts_s", ts_s, "s", "sample time, 0 = continuous");
  }
  void Validate() const {
    Require(gain != 0.0, "ZpkSpec::gain", gain, "gain != 0");
    Require(zeros.size() <= poles.size(), "ZpkSpec::zeros", zeros.size(), "#zeros <= #poles (proper model)");
    Require(ts_s >= 0.0, "ZpkSpec::ts_s", ts_s, "ts_s >= 0");
    // Realizability (conjugates complete, finite values) is checked here, at binding time, so
    // that the error names the config key ("zpk.zeros" of the library -> "ZpkSpec::zeros").
    try {
      (void)sim::ZpkToStateSpace(ToZpk());
    } catch (const InputError& e) {
      const std::string field = e.Where().rfind("zpk.", 0) == 0 ? e.Where().substr(4) : "gain";
      throw e.WithWhere("ZpkSpec::" + field);
    }
  }
  sim::Zpk ToZpk() const { return sim::Zpk{zeros, poles, gain, ts_s}; }
};

/// A model handed to a stage as a file (issue 15, part 1): a model object of the conventions, or a
/// results.json and the key of the model in it. spm-preview's [model.<axis>] is one (required);
/// spm-lqr's [ident] / [truth] and spm-rc's [plant] / [truth] embed one with its two keys flat in
/// their section (VisitFileFields; optional there: "" = no file). Read by
/// pipeline::ReadSisoModelFile (spm/pipeline/model_file.h).
struct ModelFileSpec {
  /// The model file, relative to the TOML file's folder (absolute paths kept; also when given by
  /// --set). Required where the spec stands alone; "" = none where a section embeds it.
  std::string model_file;
  /// Key of the model in model_file when that is a results.json (spm-ident and spm-lqr write
  /// model_g1, which carries input_delay_samples); "" = the file is the model object itself.
  std::string model_key = "model_g1";

  template <class V>
  void VisitFields(V&& v) {
    VisitFileFields(v, "model JSON file (relative to the TOML's folder); required");
  }
  /// The two keys, flat in the visitor's section; `file_comment` says what the file is there.
  template <class V>
  void VisitFileFields(V&& v, const char* file_comment) {
    v("model_file", model_file, "", file_comment);
    v("model_key", model_key, "", "key of the model in model_file (a results.json); \"\" = the file is the model");
  }
  void Validate() const {
    Require(!model_file.empty(), "ModelFileSpec::model_file", "\"\"", "a file name (required)");
  }
  bool Given() const { return !model_file.empty(); }
};

/// A logarithmic frequency grid.
struct FrequencyGridSpec {
  double w_min = 0.1;    ///< lowest angular frequency, rad per model time unit, > 0
  double w_max = 1000;   ///< highest angular frequency, > w_min
  int points = 1000;     ///< number of log-spaced points, >= 2

  template <class V>
  void VisitFields(V&& v) {
    v("w_min", w_min, "rad per time unit", "lowest angular frequency, > 0");
    v("w_max", w_max, "rad per time unit", "highest angular frequency, > w_min");
    v("points", points, "", "number of log-spaced points, >= 2");
  }
  void Validate() const {
    Require(w_min > 0.0, "FrequencyGridSpec::w_min", w_min, "w_min > 0");
    Require(w_max > w_min, "FrequencyGridSpec::w_max", w_max, "w_max > w_min");
    Require(points >= 2, "FrequencyGridSpec::points", points, "points >= 2");
  }
};

}  // namespace spm::pipeline
