#include "given_model.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "spm/ident/frf_csv.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/loop_margins_json.h"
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

sim::StateSpace ReadGivenG1(const pipeline::Config& config, const IdentSpec& spec, double sample_time_s,
                            int delay_samples, double pbh_tol, double boundary_tol) {
  const std::string key_where = config.Where("ident.model_file");
  const std::string path = config.ResolvePath(spec.model_file).string();
  sim::StateSpace g1;
  try {
    g1 = pipeline::ReadModelFile(path, spec.model_key);
  } catch (const InputError& e) {
    throw e.WithWhere(key_where + " (" + e.Where() + ")");
  }
  const std::string model = path + (spec.model_key.empty() ? "" : ": " + spec.model_key);
  auto where = [&](const char* field) { return key_where + " (" + model + ": " + field + ")"; };
  Require(std::abs(g1.ts_s - sample_time_s) <= kSampleTimeRelTol * sample_time_s, where("ts_s"), g1.ts_s,
          fmt::format("discrete model at surrogate.sample_time_s = {:g} s", sample_time_s));
  Require(g1.NumInputs() == 1 && g1.NumOutputs() == 1, where("b, c"),
          fmt::format("{} inputs, {} outputs", g1.NumInputs(), g1.NumOutputs()), "SISO model");
  Require(g1.NumStates() >= 1, where("a"), g1.NumStates(), "at least one state");
  Require(g1.D(0, 0) == 0.0, where("d"), g1.D(0, 0), "D = 0 (G_1 = {A, B, C, 0}, eq. (3))");
  Require(g1.input_delay_samples == 0 || g1.input_delay_samples == delay_samples, where("input_delay_samples"),
          g1.input_delay_samples, "0 or surrogate.delay_samples = " + std::to_string(delay_samples));
  g1.input_delay_samples = delay_samples;
  for (const auto& mode : sim::UnobservableModes(g1.A, g1.C, pbh_tol)) {
    // Modes on or outside the unit circle: the observer DARE reports them (no stabilizing solution).
    if (std::abs(mode.lambda) >= 1.0 - boundary_tol) continue;
    throw InputError("(A, C) not observable (PBH test): the observer cannot estimate this mode", where("a, c"),
                     DescribeMode(mode.lambda, g1.ts_s));
  }
  return g1;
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

GivenTruth ReadGivenTruth(const pipeline::Config& config, const TruthSpec& spec, double sample_time_s) {
  const std::string key_where = config.Where("truth.model_file");
  const std::string path = config.ResolvePath(spec.model_file).string();
  GivenTruth t;
  try {
    t.truth = pipeline::ReadModelFile(path, spec.model_key);
  } catch (const InputError& e) {
    throw e.WithWhere(key_where + " (" + e.Where() + ")");
  }
  const std::string model = path + (spec.model_key.empty() ? "" : ": " + spec.model_key);
  auto where = [&](const char* field) { return key_where + " (" + model + ": " + field + ")"; };
  Require(std::abs(t.truth.ts_s - sample_time_s) <= kSampleTimeRelTol * sample_time_s, where("ts_s"), t.truth.ts_s,
          fmt::format("discrete model at surrogate.sample_time_s = {:g} s", sample_time_s));
  Require(t.truth.NumInputs() == 1 && t.truth.NumOutputs() == 1, where("b, c"),
          fmt::format("{} inputs, {} outputs", t.truth.NumInputs(), t.truth.NumOutputs()), "SISO model");
  Require(t.truth.NumStates() >= 1, where("a"), t.truth.NumStates(), "at least one state");
  if (spec.model_key.empty()) return t;
  // ReadModelFile has parsed and verified this results.json already.
  std::ifstream in(path);
  const pipeline::Json j = pipeline::Json::parse(in, nullptr, /*allow_exceptions=*/false);
  t.surrogate = ExperimentSurrogate(j, key_where + " (" + path + ")");
  if (t.surrogate) {
    // That run's surrogate.calibration.enabled (the library default, true, when not recorded).
    const pipeline::Json::json_pointer enabled("/config/surrogate/calibration/enabled");
    t.calibrated = !j.contains(enabled) || j[enabled] == true;
  }
  return t;
}

}  // namespace spm::lqr_stage
