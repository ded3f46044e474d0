#pragma once
// The one target-versus-achieved table of a surrogate's calibration, for both stand-ins (the
// NPXY100A stage of Braker & Pao, the PicoPlus tube of Aridogan, Shan & Leang): what the paper
// says, where, the published value, what the calibrated surrogate gives, and whether the
// calibration was tuned to it (fitted) or not (a held-out prediction, or a check). The stages
// write it with pipeline::CalibrationTableJson; spm-report shows fitted rows as "fitted to".
#include <string>
#include <vector>

namespace spm::plants {

/// One published fact of a calibration.
struct CalibrationRow {
  std::string id;          ///< the row's key in results.json and the report ("crossover_m2_0_hz", "fact_3")
  std::string fact;        ///< what the paper says, in words
  std::string source;      ///< where (table, figure, section)
  double target = 0.0;     ///< the published value (NaN when the paper gives none)
  double achieved = 0.0;   ///< what the calibrated surrogate gives (NaN when not available)
  std::string unit;        ///< of target and achieved ("" dimensionless, "bool" a 0/1 flag)
  /// The option the calibration tuned this fact through (its target field), relative to the
  /// calibration's options ("target_settling_s", "targets.crossover_m2_0_hz"); empty when the
  /// fact is not in the calibration's objective (weight 0, calibration disabled, a check).
  std::string fitted_field;

  bool Fitted() const { return !fitted_field.empty(); }
};

using CalibrationTable = std::vector<CalibrationRow>;

}  // namespace spm::plants
