#include "spm/pipeline/calibration_table_json.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spm/pipeline/value_kind.h"

namespace spm::pipeline {

Json CalibrationTableJson(const plants::CalibrationTable& table, const std::string& options_key) {
  Json rows = Json::array(), targets = Json::object();
  AppendCalibrationRows(table, options_key, rows, targets);
  return {{"table", rows}, {"targets", targets}};
}

void AppendCalibrationRows(const plants::CalibrationTable& table, const std::string& options_key, Json& rows,
                           Json& targets) {
  for (const plants::CalibrationRow& r : table) {
    targets[r.id] = r.target;
    Json row = {{"id", r.id},
                {"fact", r.fact},
                {"source", r.source},
                {"target", r.target},
                {"achieved", std::isnan(r.achieved) ? Json(nullptr) : Json(r.achieved)},
                {"unit", r.unit},
                {"calibrated", r.Fitted()}};
    if (r.Fitted()) {
      SetKind(row, ValueKind::kFitted, options_key.empty() ? r.fitted_field : options_key + "." + r.fitted_field);
    } else {
      SetKind(row, ValueKind::kDerived);
    }
    rows.push_back(row);
  }
}

Json WrittenParameterCheck(const std::string& parameter, double written, double calibrated) {
  const double scale = std::max(std::abs(calibrated), std::numeric_limits<double>::min());
  Json row = {{"parameter", parameter},
              {"written", written},
              {"calibrated", calibrated},
              {"rel_diff", std::abs(written - calibrated) / scale}};
  return SetKind(row, ValueKind::kCheck);
}

}  // namespace spm::pipeline
