#include "given_model.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "spm/ident/frf_csv.h"
#include "spm/pipeline/fields.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/model_file.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/sim/discretize.h"
#include "spm/sim/observability.h"

namespace spm::lqr_stage {

namespace {
// A given model's sample time must equal the surrogate's to this relative tolerance (a JSON
// round trip keeps 17 digits; 1e-12 also accepts a value typed as 4e-5 against 1 / 25000).
constexpr double kSampleTimeRelTol = 1e-12;
}  // namespace

namespace {

/// "z = 0.5+0i (|z| = 0.5, 2758.1 Hz)": a discrete mode with its natural frequency |ln z| / (2 pi ts).
std::string DescribeMode(sim::Complex z, double ts_s) {
  return fmt::format("z = {:.9g}{:+.9g}i (|z| = {:.9g}, {:.6g} Hz)", z.real(), z.imag(), std::abs(z),
                     std::abs(std::log(z)) / (2.0 * std::numbers::pi * ts_s));
}

}  // namespace

GivenG1 ReadGivenG1(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s, int delay_samples,
                    double pbh_tol, double boundary_tol) {
  const pipeline::GivenModel given = pipeline::ReadSisoModelFile(config, "ident.model_file", spec.given);
  Require(given.model.NumStates() >= 1, given.Where("a"), given.model.NumStates(), "at least one state");
  GivenG1 r;
  r.conversion = pipeline::ResampleGivenModel(given, sample_time_s, "surrogate.sample_time_s", spec.resample);
  sim::StateSpace& g1 = r.g1;
  g1 = r.conversion.model;
  Require(g1.D(0, 0) == 0.0, given.Where("d"), g1.D(0, 0), "D = 0 (G_1 = {A, B, C, 0}, eq. (3))");
  Require(g1.input_delay_samples == 0 || g1.input_delay_samples == delay_samples, given.Where("input_delay_samples"),
          g1.input_delay_samples, "0 or surrogate.delay_samples = " + std::to_string(delay_samples));
  g1.input_delay_samples = delay_samples;
  for (const auto& mode : sim::UnobservableModes(g1.A, g1.C, pbh_tol)) {
    // Modes on or outside the unit circle: the observer DARE reports them (no stabilizing solution).
    if (std::abs(mode.lambda) >= 1.0 - boundary_tol) continue;
    throw InputError("(A, C) not observable (PBH test): the observer cannot estimate this mode", given.Where("a, c"),
                     DescribeMode(mode.lambda, g1.ts_s));
  }
  return r;
}

namespace {

/// The surrogate object of a `spm-lqr experiment` results.json `j` (its parts that WriteSurrogate
/// extends), none when `j` is not one; InputError naming `where` when it is one but malformed.
std::optional<pipeline::Json> ExperimentSurrogate(const pipeline::Json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("stage") || j["stage"] != kExperimentStageName) return std::nullopt;
  const pipeline::Json& s = j.contains("surrogate") ? j["surrogate"] : pipeline::Json();
  const bool ok = s.is_object() && s.contains("table") && s["table"].is_array() && s.contains("targets") &&
                  s["targets"].is_object() && s.contains("calibration") && s["calibration"].is_object() &&
                  s["calibration"].contains("solver");
  Require(ok, where + ": surrogate", "(malformed or missing)",
          "the surrogate object of a spm-lqr experiment run (table, targets, calibration.solver)");
  return s;
}

}  // namespace

ident::FrfData ReadGivenFrf(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s) {
  const std::string path = config.ResolvePath(spec.frf_file).string();
  ident::FrfData frf;
  try {
    frf = ident::ReadFrfCsv(path, spec.frf);
  } catch (const InputError& e) {
    throw e.WithWhere(config.Where("ident.frf_file") + " (" + e.Where() + ")");
  }
  // Checked now, not at the margins after the design (which use the same points).
  pipeline::PointsBelowNyquist(frf.freq_hz, frf.response, sample_time_s,
                               config.Where("ident.frf_file") + " (" + path + ")");
  return frf;
}

GivenTruth ReadGivenTruth(const pipeline::Config& config, const TruthSpec& spec, double sample_time_s,
                          int delay_samples) {
  const pipeline::GivenModel given = pipeline::ReadSisoModelFile(config, "truth.model_file", spec.file);
  const sim::StateSpace& g = given.model;
  Require(g.NumStates() >= 1, given.Where("a"), g.NumStates(), "at least one state");
  GivenTruth t;
  if (g.IsDiscrete()) {
    Require(std::abs(g.ts_s - sample_time_s) <= kSampleTimeRelTol * sample_time_s, given.Where("ts_s"), g.ts_s,
            fmt::format("a continuous model, or a discrete one at surrogate.sample_time_s = {:g} s", sample_time_s));
    t.truth = g;
    t.plant = design::TrackingPlant(g);
  } else {
    Require(g.D(0, 0) == 0.0, given.Where("d"), g.D(0, 0), "D = 0 for a continuous truth (the loop samples y before u)");
    t.continuous = true;
    t.plant = design::TrackingPlant(g, delay_samples, spec.cvode);
    t.truth = sim::C2dZoh(g, sample_time_s);
    t.truth.input_delay_samples = delay_samples;
  }
  if (spec.file.model_key.empty()) return t;
  // ReadModelFile has parsed and verified this results.json already.
  std::ifstream in(given.path);
  const pipeline::Json j = pipeline::Json::parse(in, nullptr, /*allow_exceptions=*/false);
  t.surrogate = ExperimentSurrogate(j, given.key_where + " (" + given.path + ")");
  if (t.surrogate) {
    // That run's surrogate.calibration.enabled (the library default, true, when not recorded).
    const pipeline::Json::json_pointer enabled("/config/surrogate/calibration/enabled");
    t.calibrated = !j.contains(enabled) || j[enabled] == true;
  }
  return t;
}

pipeline::Json GivenTruthJson(const GivenTruth& truth, const TruthSpec& spec, const pipeline::Config& config) {
  pipeline::Json j = {{"model_file", config.ResolvePath(spec.file.model_file).string()},
                      {"model_key", spec.file.model_key},
                      {"kind", truth.continuous ? "continuous" : "discrete"},
                      {"delay_samples", truth.truth.input_delay_samples}};
  if (!truth.continuous) {
    j["simulation"] = "sample by sample at surrogate.sample_time_s, the file's own input delay";
    return j;
  }
  j["simulation"] =
      "CVODE (sim::ContinuousSimulator) between the samples, the command held (ZOH) through the actuator's "
      "continuous saturation and slew limit, behind surrogate.delay_samples whole samples of input delay";
  j["delay_rule"] = "a continuous model carries no delay: the design's n_d (surrogate.delay_samples) is applied";
  j["cvode"] = pipeline::OptionsToJson(spec.cvode);
  return j;
}

}  // namespace spm::lqr_stage
