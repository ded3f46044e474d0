#pragma once
// results.json form of a surrogate's calibration table (plants::CalibrationTable), the one writer
// of spm-lqr's `surrogate` and spm-rc's `calibration` tables.
#include <string>

#include "spm/pipeline/json_io.h"
#include "spm/plants/calibration_table.h"

namespace spm::pipeline {

/// {"table": [row...], "targets": {id: target}}, each row
/// {"id", "fact", "source", "target", "achieved" (null when NaN), "unit", "calibrated", "kind"
/// ("fitted" with "fitted_key", or "derived")}. fitted_key = options_key + "." + fitted_field
/// (just fitted_field when options_key is empty: the rows carry whole config keys).
Json CalibrationTableJson(const plants::CalibrationTable& table, const std::string& options_key);

/// Appends the rows of `table` to `rows` and their targets to `targets`, as CalibrationTableJson
/// writes them (for a table built in parts, e.g. spm-lqr design's rows after the calibration's
/// that an earlier stage wrote).
void AppendCalibrationRows(const plants::CalibrationTable& table, const std::string& options_key, Json& rows,
                           Json& targets);

/// A parameter as written by hand into the study beside what this run's calibration returns,
/// so that a stale hand-pasted value shows in the report (kind "check"):
/// {"parameter", "written", "calibrated", "rel_diff" = |written - calibrated| / max(|calibrated|, DBL_MIN)}.
Json WrittenParameterCheck(const std::string& parameter, double written, double calibrated);

}  // namespace spm::pipeline
