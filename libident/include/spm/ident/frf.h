#pragma once
// Measured or estimated frequency-response data of a SISO system (one complex point per
// frequency), the common input of delay removal, ERA, refinement and validation.
#include <array>
#include <Eigen/Dense>
#include <string>

#include "spm/sim/enum_names.h"

namespace spm::ident {

/// A SISO frequency response function sampled at increasing frequencies.
struct FrfData {
  Eigen::VectorXd freq_hz;      ///< frequencies in Hz, strictly increasing, >= 0, finite
  Eigen::VectorXcd response;    ///< G(j 2 pi f) (output unit per input unit), one per frequency
  Eigen::VectorXd coherence;    ///< magnitude-squared coherence in [0, 1], same size or empty
  std::string source;           ///< where the data came from (file path or "estimated"), for messages
};

/// Checks an FRF: at least one point, equal sizes (coherence may be empty), finite values,
/// frequencies >= 0 and strictly increasing (no duplicates), coherence in [0, 1].
/// `where` prefixes the location in messages (defaults to data.source); the index is the
/// 0-based point index. Throws spm::InputError(what, "<where> index <i>", value).
void Validate(const FrfData& data, const std::string& where = "");

/// How readers treat repeated frequencies (the measured AFM file repeats 230 Hz on two adjacent
/// lines with two different measurements).
/// What readers do with repeated frequencies (FrfReadOptions::duplicates).
enum class DuplicatePolicy { kError, kAverage, kFirst };
/// The TOML spelling of each DuplicatePolicy (results.json and messages use the same).
constexpr std::array<EnumName<DuplicatePolicy>, 3> EnumNames(DuplicatePolicy) {
  return {{{DuplicatePolicy::kError, "error"}, {DuplicatePolicy::kAverage, "average"}, {DuplicatePolicy::kFirst, "first"}}};
}

struct FrfReadOptions {
  DuplicatePolicy duplicates = DuplicatePolicy::kError;  ///< "error" (InputError), "average" (complex mean of the repeated
                                     ///< points, coherence mean) or "first" (keep the first)
  /// Data rows a reader accepts; more are refused while reading (bounded memory: the ERA grid
  /// does not grow with them, but the refinement's Jacobian does, ~8 bytes x rows x 2 x order).
  int max_points = 100000;
  /// File size a reader accepts before reading anything (MiB); > 0.
  double max_file_mib = 64.0;

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("duplicates", duplicates, "", "repeated frequencies: \"error\", \"average\" or \"first\"");
    v("max_points", max_points, "", "FRF rows a reader accepts (more are refused while reading); >= 1");
    v("max_file_mib", max_file_mib, "MiB", "FRF file size a reader accepts before reading it; > 0");
  }
};

/// Throws InputError naming the file when it is larger than options.max_file_mib (checked by the
/// readers before they read anything).
void RequireFrfFileSize(const std::string& path, const FrfReadOptions& options);


/// Merges runs of equal adjacent frequencies per `policy` (kAverage or kFirst; kError returns
/// the data unchanged). Does not sort: decreasing frequencies stay for Validate to report.
FrfData CollapseDuplicateFrequencies(const FrfData& data, DuplicatePolicy policy);

/// The points of `data` with lo_hz <= freq_hz <= hi_hz (coherence subset too).
FrfData Band(const FrfData& data, double lo_hz, double hi_hz);

}  // namespace spm::ident
