#pragma once
// JSON forms of the conventions: complex numbers [re, im], matrices as arrays of rows, models
// {"a","b","c","d","ts_s","input_delay_samples"}.
#include <Eigen/Dense>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::pipeline {

using Json = nlohmann::ordered_json;

Json ComplexToJson(std::complex<double> z);
Json ComplexListToJson(const std::vector<std::complex<double>>& zs);
Json MatrixToJson(const Eigen::MatrixXd& M);
Json VectorToJson(const Eigen::VectorXd& v);
Json ModelToJson(const sim::StateSpace& sys);

/// The one JSON form of a solver report, the same keys in every stage:
/// {"status": ToString(status), "ok", "native_code", "native_name", "iterations",
///  "primal_residual", "dual_residual", "message"} (a residual the solver does not have, NaN, is
/// null).
Json SolverReportToJson(const sim::SolverReport& report);

/// Model object of the conventions -> StateSpace, validated (sizes, finiteness, ts_s, delay).
/// Throws InputError naming `where` (e.g. "model.json: b") and the offending value.
sim::StateSpace ModelFromJson(const nlohmann::json& j, const std::string& where);

/// Reads a model JSON file, either a model object or a results.json holding it under `key`
/// (e.g. "model_g2"). Throws InputError for unreadable/malformed files and bad models.
sim::StateSpace ReadModelFile(const std::string& path, const std::string& key = "");

}  // namespace spm::pipeline
