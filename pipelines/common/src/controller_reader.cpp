// ReadControllerFile (controller_export.h): a controller file checked against its kind.
#include <cmath>
#include <sstream>

#include "spm/pipeline/controller_export.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/run_manifest.h"
#include "spm/pipeline/text.h"
#include "spm/sim/errors.h"

namespace spm::pipeline {

namespace {

/// j[key] as a finite number; InputError naming "<where>: <key>" otherwise.
double FiniteNumber(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number() || !std::isfinite(it->get<double>())) {
    throw InputError("controller field missing or not a finite number", where + ": " + key,
                     it == j.end() ? "missing" : it->dump());
  }
  return it->get<double>();
}

/// j[key] as an integer >= 0.
int Count(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer() || it->get<long>() < 0) {
    throw InputError("controller field missing or not an integer >= 0", where + ": " + key,
                     it == j.end() ? "missing" : it->dump());
  }
  return it->get<int>();
}

void CheckPidRc(const nlohmann::json& j, const std::string& where) {
  Require(FiniteNumber(j, "ts_s", where) > 0.0, where + ": ts_s", j["ts_s"].dump(), "ts_s > 0");
  for (const char* key : {"kp", "ki_per_s", "kd_s"}) FiniteNumber(j, key, where);
  const auto rc = j.find("rc");
  if (rc == j.end() || rc->is_null()) return;
  Require(rc->is_object(), where + ": rc", rc->dump(), "an object or null");
  const int n = Count(*rc, "samples_per_period", where + ": rc");
  const int m1 = Count(*rc, "m1", where + ": rc"), m2 = Count(*rc, "m2", where + ": rc");
  Require(n >= 2 && static_cast<long>(m1) + m2 < n, where + ": rc.m1", m1 + m2, "m1 + m2 < samples_per_period");
  for (const char* key : {"k_rc", "q_a", "q_b"}) FiniteNumber(*rc, key, where + ": rc");
}

void CheckPreviewInverse(const nlohmann::json& j, const std::string& where) {
  const auto taps = j.find("fir_taps");
  Require(taps != j.end() && taps->is_array() && !taps->empty(), where + ": fir_taps",
          taps == j.end() ? "missing" : taps->dump(), "a non-empty array");
  for (const auto& t : *taps) {
    Require(t.is_number() && std::isfinite(t.get<double>()), where + ": fir_taps", t.dump(), "finite numbers");
  }
  Require(Count(j, "preview_samples", where) + 1 == static_cast<int>(taps->size()), where + ": preview_samples",
          j["preview_samples"].dump(), "number of taps - 1");
  Require(j.contains("causal"), where + ": causal", "missing", "a model object");
  const sim::StateSpace causal = ModelFromJson(j["causal"], where + ": causal");
  Require(causal.IsDiscrete() && causal.NumInputs() == 1 && causal.NumOutputs() == 1, where + ": causal",
          causal.ts_s, "discrete SISO model");
}

/// The feedforward CSV: header k,y_star,u_ff, rows k = 0, 1, ..., finite values.
nlohmann::json ReadFeedforward(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  Require(Trim(line) == "k,y_star,u_ff", path + ": line 1", Trim(line), "header k,y_star,u_ff");
  nlohmann::json cols = {{"k", nlohmann::json::array()}, {"y_star", nlohmann::json::array()},
                         {"u_ff", nlohmann::json::array()}};
  for (long row = 0; std::getline(in, line); ++row) {
    if (Trim(line).empty()) continue;
    double k = 0, y = 0, u = 0;
    char c1 = 0, c2 = 0;
    std::istringstream ls(line);
    const bool ok = static_cast<bool>(ls >> k >> c1 >> y >> c2 >> u) && c1 == ',' && c2 == ',' &&
                    std::isfinite(y) && std::isfinite(u) && k == static_cast<double>(row);
    if (!ok) throw InputError("malformed feedforward row", path + ": line " + std::to_string(row + 2), Trim(line));
    cols["k"].push_back(k);
    cols["y_star"].push_back(y);
    cols["u_ff"].push_back(u);
  }
  Require(!cols["k"].empty(), path, "no rows", "at least one row");
  return cols;
}

}  // namespace

LoadedController ReadControllerFile(const std::string& path) {
  const std::string text = ReadRunFile(path);
  LoadedController loaded;
  if (path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0) {
    loaded.kind = ControllerKind::kFeedforward;
    loaded.content = ReadFeedforward(text, path);
    return loaded;
  }
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw InputError("malformed controller file (not a JSON object)", path, text.substr(0, 40));
  }
  const auto kind_it = j.find("kind");
  const std::string kind_text = kind_it == j.end() ? "missing" : kind_it->is_string() ? kind_it->get<std::string>()
                                                                                       : kind_it->dump();
  const std::optional<ControllerKind> kind =
      kind_it != j.end() && kind_it->is_string() ? ParseEnum<ControllerKind>(kind_text) : std::nullopt;
  if (!kind) {
    throw InputError("unknown controller kind (expected " + EnumNameList<ControllerKind>() + ")", path + ": kind",
                     kind_text);
  }
  Require(*kind != ControllerKind::kFeedforward, path + ": kind", kind_text, "a feedforward controller is a .csv file");
  loaded.kind = *kind;
  if (*kind == ControllerKind::kStateSpace) ModelFromJson(j, path);
  if (*kind == ControllerKind::kPidRc) CheckPidRc(j, path);
  if (*kind == ControllerKind::kPreviewInverse) CheckPreviewInverse(j, path);
  loaded.content = std::move(j);
  return loaded;
}

}  // namespace spm::pipeline
