#include "spm/pipeline/controller_export.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "spm/pipeline/json_io.h"
#include "spm/pipeline/text.h"
#include "spm/sim/errors.h"

namespace spm::pipeline {

namespace {

using OJson = nlohmann::ordered_json;

/// A limit as JSON: null when infinite (no limit).
OJson LimitJson(double v) { return std::isfinite(v) ? OJson(v) : OJson(nullptr); }

/// The common part of every JSON controller file: kind, name, description, signals, limits.
OJson InfoJson(ControllerKind kind, const ControllerInfo& info) {
  return {{"kind", std::string(NameOf(kind))},
          {"name", info.name},
          {"description", info.description},
          {"inputs", info.inputs},
          {"output", info.output},
          {"saturation",
           {{"u_min", LimitJson(info.limits.u_min)},
            {"u_max", LimitJson(info.limits.u_max)},
            {"slew_max_per_sample", LimitJson(info.limits.slew_max_per_sample)}}},
          {"anti_windup", info.limits.anti_windup}};
}

std::string Dump(const OJson& j) { return j.dump(2) + "\n"; }

}  // namespace

std::string RunComment(const std::string& command, const std::string& config_path) {
  const OJson v = VersionJson();
  return fmt::format("{}, config {}, spmtrack {} (git {})", command, config_path.empty() ? "(none)" : config_path,
                     v.value("project", "?"), v.value("git", "?"));
}

std::string CIdentifier(const std::string& text) {
  std::string id;
  for (char ch : text) {
    const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    id += ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_') ? c : '_';
  }
  if (id.empty() || (id[0] >= '0' && id[0] <= '9')) id = "_" + id;
  return id;
}

std::string ControllerFileText(const StateSpaceController& c) {
  OJson j = InfoJson(ControllerKind::kStateSpace, c.info);
  const OJson model = ModelToJson(c.law);
  for (const auto& [key, value] : model.items()) j[key] = value;
  const Eigen::VectorXd x0 = c.initial_state.size() ? c.initial_state : Eigen::VectorXd::Zero(c.law.NumStates());
  j["initial_state"] = VectorToJson(x0);
  return Dump(j);
}

std::string ControllerFileText(const PidRcController& c) {
  OJson j = InfoJson(ControllerKind::kPidRc, c.info);
  j["ts_s"] = c.ts_s;
  j["kp"] = c.kp;
  j["ki_per_s"] = c.ki_per_s;
  j["kd_s"] = c.kd_s;
  if (c.has_rc) {
    j["rc"] = {{"samples_per_period", c.samples_per_period}, {"m1", c.m1}, {"m2", c.m2},
               {"k_rc", c.k_rc}, {"q_a", c.q_a}, {"q_b", c.q_b}};
  } else {
    j["rc"] = nullptr;
  }
  j["initial_state"] = "zero: PID integral and previous error 0, RC delay line of N - m1 + 1 zeros";
  return Dump(j);
}

std::string ControllerFileText(const PreviewInverseController& c) {
  OJson j = InfoJson(ControllerKind::kPreviewInverse, c.info);
  j["ts_s"] = c.causal.ts_s;
  j["preview_samples"] = static_cast<int>(c.fir_taps.size()) - 1;
  j["fir_taps"] = c.fir_taps;
  j["causal"] = ModelToJson(c.causal);
  j["initial_state"] = "zero: causal state 0; the preview needs r(k .. k + preview_samples)";
  return Dump(j);
}

std::string ControllerFileText(const FeedforwardController& c) {
  CsvTable table;
  table.header = {"k", "y_star", "u_ff"};
  std::vector<double> k(c.y_star.size());
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<double>(i);
  table.columns = {k, c.y_star, c.u_ff};
  return FormatCsv(table);
}

OJson WriteControllers(const ControllerSet& set, OutputDir& out) {
  OJson list = OJson::array();
  std::set<std::string> names;
  const auto add = [&](const ControllerInfo& info, ControllerKind kind, const std::string& ext, std::string text) {
    Require(!info.name.empty() && CIdentifier(info.name) == info.name && info.name[0] != '_',
            "ControllerInfo::name", info.name, "name of [a-z0-9_]+");
    Require(names.insert(info.name).second, "ControllerInfo::name", info.name, "unique in a run");
    const std::string file = info.name + ext;
    out.AddFile(file, std::move(text));
    list.push_back({{"name", info.name}, {"kind", std::string(NameOf(kind))}, {"file", file}});
  };
  for (const auto& c : set.state_space) add(c.info, ControllerKind::kStateSpace, ".json", ControllerFileText(c));
  for (const auto& c : set.pid_rc) add(c.info, ControllerKind::kPidRc, ".json", ControllerFileText(c));
  for (const auto& c : set.preview_inverse) {
    add(c.info, ControllerKind::kPreviewInverse, ".json", ControllerFileText(c));
  }
  for (const auto& c : set.feedforward) add(c.info, ControllerKind::kFeedforward, ".csv", ControllerFileText(c));
  out.AddFile(kControllersHeaderName, ControllersHeader(set));
  return list;
}

}  // namespace spm::pipeline
