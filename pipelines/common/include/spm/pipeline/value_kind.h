#pragma once
// What a reported number is: the one name table of the `kind` field that stages write on the rows
// of their results tables and spm-report reads (pipelines/spm-report/README.md, "Kinds").
//
//   predicted  computed by the method from a published model or published inputs;
//   fitted     a calibration target of a surrogate (`fitted_key` names the config key it was
//              tuned to): shown as "fitted to x %", never counted as a prediction that holds;
//   derived    downstream of fitted parameters but not itself fitted (a held-out prediction);
//   assumed    a modelling choice with no paper value;
//   check      an internal consistency check (a round trip, small gain versus exact, two
//              solvers agreeing).
#include <optional>
#include <string>
#include <string_view>

#include "spm/pipeline/json_io.h"

namespace spm::pipeline {

enum class ValueKind { kPredicted, kFitted, kDerived, kAssumed, kCheck };

/// "predicted", "fitted", "derived", "assumed", "check".
std::string_view ToString(ValueKind kind);

/// The kind named `name`, or nullopt for any other text.
std::optional<ValueKind> ParseValueKind(std::string_view name);

/// "predicted, fitted, derived, assumed or check" (for messages).
std::string ValueKindNames();

/// Sets `row["kind"]` and, for a fitted value, `row["fitted_key"]` (the dotted config key of the
/// calibration target, e.g. "calibration.targets.crossover_m2_0_hz"). Returns `row`.
Json& SetKind(Json& row, ValueKind kind, const std::string& fitted_key = "");

}  // namespace spm::pipeline
