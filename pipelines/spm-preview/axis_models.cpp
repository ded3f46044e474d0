#include "axis_models.h"

#include <fmt/format.h>

#include <cmath>

#include "spm/pipeline/model_file.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/conversions.h"

namespace spm::preview_stage {

namespace {

// The model file's time unit (s, conventions) over the stage's (ms): continuous A, B / 1000,
// discrete ts * 1000.
constexpr double kMsPerS = 1000.0;

// Keys of a ZPK table (pipeline::ZpkSpec) and of a model-file table (ModelFileSpec).
constexpr const char* kZpkKeys[] = {"gain", "zeros", "poles", "ts_s"};
constexpr const char* kFileKeys[] = {"model_file", "model_key"};

template <size_t N>
bool HasAnyKey(const nlohmann::ordered_json& table, const char* const (&keys)[N]) {
  for (const char* k : keys) {
    if (table.contains(k)) return true;
  }
  return false;
}

/// "z = 1.02+0i (|z| = 1.02)" or "s = 0.1+2i rad/ms": an unstable pole for the error line.
std::string DescribePole(sim::Complex p, bool discrete) {
  return discrete ? fmt::format("z = {:.9g}{:+.9g}i (|z| = {:.9g})", p.real(), p.imag(), std::abs(p))
                  : fmt::format("s = {:.9g}{:+.9g}i rad/ms", p.real(), p.imag());
}

/// The model of `spec` checked (SISO, a state, stable) and in ms (see BindAxisModels).
AxisModel ReadAxisModelFile(const std::string& axis, const ModelFileSpec& spec, const pipeline::Config& config) {
  const pipeline::GivenModel given = pipeline::ReadSisoModelFile(config, "model." + axis + ".model_file", spec);
  const std::string& path = given.path;
  AxisModel m;
  m.axis = axis;
  m.g = given.model;
  auto where = [&](const char* field) { return given.Where(field); };
  Require(m.g.NumStates() >= 1, where("a"), m.g.NumStates(), "at least one state");
  const double ts_s = m.g.ts_s;
  for (const sim::Complex& p : sim::Poles(m.g)) {
    const bool stable = m.g.IsDiscrete() ? std::abs(p) < 1.0 : p.real() < 0.0;
    if (stable) continue;
    throw InputError("unstable plant: the bounded inverse and the preview analysis need a stable model",
                     where("a"), DescribePole(m.g.IsDiscrete() ? p : p / kMsPerS, m.g.IsDiscrete()));
  }
  std::string scaling;
  if (m.g.IsDiscrete()) {
    m.g.ts_s = ts_s * kMsPerS;  // the stage's time unit is ms: ts_s holds the sample time in ms
    scaling = "discrete: sample time ts_s (s) * 1000 = ms; A, B, C, D and the input delay unchanged";
  } else {
    m.g.A /= kMsPerS;  // s in rad/ms: dx/dt_ms = (A x + B u) / 1000 for t in s in the file
    m.g.B /= kMsPerS;
    scaling = "continuous: A / 1000, B / 1000 (time in s -> ms, s in rad/ms); C, D unchanged";
  }
  m.source = pipeline::Json{{"model_file", path}, {"model_key", spec.model_key}, {"ts_s", ts_s},
                            {"input_delay_samples", m.g.input_delay_samples}, {"time_scaling", scaling}};
  return m;
}

}  // namespace

std::vector<AxisModel> BindAxisModels(pipeline::Config& config) {
  std::vector<AxisModel> axes;
  if (!config.HasSection("model")) return axes;
  const nlohmann::ordered_json tables = config.Freeform("model");
  for (const auto& [axis, table] : tables.items()) {
    if (!table.is_object()) continue;  // a stray key: CheckAllConsumed names it
    const std::string section = "model." + axis;
    if (HasAnyKey(table, kFileKeys)) {
      if (HasAnyKey(table, kZpkKeys)) {
        throw InputError("both a ZPK (gain, zeros, poles) and a model file given for one axis",
                         config.Where(section + ".model_file"),
                         table.contains("model_file") ? table["model_file"].dump() : "model_key only");
      }
      ModelFileSpec spec;
      config.Bind(section, spec);
      axes.push_back(ReadAxisModelFile(axis, spec, config));
      continue;
    }
    pipeline::ZpkSpec spec;
    config.Bind(section, spec);
    axes.push_back(AxisModel{axis, sim::ZpkToStateSpace(spec.ToZpk()), std::nullopt});
  }
  return axes;
}

}  // namespace spm::preview_stage
