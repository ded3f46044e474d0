#include "spm/pipeline/json_io.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <filesystem>
#include <sstream>

#include "spm/pipeline/run_manifest.h"
#include "spm/sim/errors.h"

namespace spm::pipeline {

Json ComplexToJson(std::complex<double> z) { return Json::array({z.real(), z.imag()}); }

Json ComplexListToJson(const std::vector<std::complex<double>>& zs) {
  Json out = Json::array();
  for (auto z : zs) out.push_back(ComplexToJson(z));
  return out;
}

Json MatrixToJson(const Eigen::MatrixXd& M) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    Json row = Json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    out.push_back(std::move(row));
  }
  return out;
}

Json VectorToJson(const Eigen::VectorXd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

Json ModelToJson(const sim::StateSpace& sys) {
  Json out = Json::object();
  out["a"] = MatrixToJson(sys.A);
  out["b"] = MatrixToJson(sys.B);
  out["c"] = MatrixToJson(sys.C);
  out["d"] = MatrixToJson(sys.D);
  out["ts_s"] = sys.ts_s;
  out["input_delay_samples"] = sys.input_delay_samples;
  return out;
}

Json SolverReportToJson(const sim::SolverReport& report) {
  return Json{{"status", sim::ToString(report.status)}, {"ok", report.Ok()},
              {"native_code", report.native_code}, {"native_name", report.native_name},
              {"iterations", report.iterations},   {"primal_residual", report.primal_residual},
              {"dual_residual", report.dual_residual}, {"message", report.message}};
}

namespace {

// Matrix from an array of rows; `rows`/`cols` of -1 mean "take from the data". An empty array is
// a 0 x cols matrix.
Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, const std::string& where, Eigen::Index rows,
                               Eigen::Index cols) {
  if (!j.is_array()) throw InputError("expected an array of rows", where, j.dump());
  const Eigen::Index r = static_cast<Eigen::Index>(j.size());
  Eigen::Index c = cols;
  if (r > 0) {
    if (!j[0].is_array()) throw InputError("expected an array of rows", where, j[0].dump());
    c = static_cast<Eigen::Index>(j[0].size());
  }
  if (c < 0) c = 0;
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index i = 0; i < r; ++i) {
    const auto& row = j[static_cast<size_t>(i)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != c) {
      throw InputError("rows of unequal length", fmt::format("{} row {}", where, i), row.dump());
    }
    for (Eigen::Index k = 0; k < c; ++k) {
      const auto& x = row[static_cast<size_t>(k)];
      if (!x.is_number()) {
        throw InputError("expected a number", fmt::format("{}[{}][{}]", where, i, k), x.dump());
      }
      M(i, k) = x.get<double>();
    }
  }
  if (rows >= 0 && r == 0) M.resize(rows, c);
  return M;
}

}  // namespace

sim::StateSpace ModelFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError("expected a model object", where, j.dump().substr(0, 80));
  for (const char* key : {"a", "b", "c", "d"}) {
    if (!j.contains(key)) throw InputError("model object lacks a field", where, key);
  }
  sim::StateSpace sys;
  sys.A = MatrixFromJson(j["a"], where + ": a", -1, -1);
  const Eigen::Index n = sys.A.rows();
  sys.B = MatrixFromJson(j["b"], where + ": b", n, -1);
  sys.C = MatrixFromJson(j["c"], where + ": c", -1, n);
  sys.D = MatrixFromJson(j["d"], where + ": d", sys.C.rows(), sys.B.cols());
  if (n == 0) {
    // A static gain: B is 0 x m and C is p x 0, sizes taken from D.
    sys.B.resize(0, sys.D.cols());
    sys.C.resize(sys.D.rows(), 0);
  }
  if (j.contains("ts_s")) {
    if (!j["ts_s"].is_number()) throw InputError("expected a number", where + ": ts_s", j["ts_s"].dump());
    sys.ts_s = j["ts_s"].get<double>();
  }
  if (j.contains("input_delay_samples")) {
    const auto& d = j["input_delay_samples"];
    if (!d.is_number_integer()) {
      throw InputError("expected an integer", where + ": input_delay_samples", d.dump());
    }
    sys.input_delay_samples = d.get<int>();
  }
  sim::Validate(sys, where);
  return sys;
}

sim::StateSpace ReadModelFile(const std::string& path, const std::string& key) {
  std::ifstream probe(path);
  if (!probe) throw InputError("cannot read model file", path, "no such file or unreadable");
  // A model in a run folder is checked against that run's manifest (issue 16): a results.json
  // against the files it lists, a model file against its entry in the results.json beside it.
  const std::filesystem::path p(path);
  std::string text;
  if (p.filename() == "results.json") {
    VerifyRunFolder(p.parent_path().empty() ? "." : p.parent_path().string());
    std::ostringstream all;
    all << probe.rdbuf();
    text = all.str();
  } else {
    text = ReadRunFile(path);
  }
  nlohmann::json j;
  std::istringstream in(text);
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError("malformed JSON", fmt::format("{} byte {}", path, e.byte), e.what());
  } catch (const nlohmann::json::exception& e) {
    // Any other parse failure is the file's too, e.g. a number beyond the range of a double
    // (out_of_range.406): bad input, not an internal error.
    throw InputError("malformed JSON", path, e.what());
  }
  if (!key.empty()) {
    if (!j.is_object() || !j.contains(key)) throw InputError("results file lacks the model", path, key);
    return ModelFromJson(j[key], path + ": " + key);
  }
  return ModelFromJson(j, path);
}

}  // namespace spm::pipeline
