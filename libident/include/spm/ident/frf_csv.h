#pragma once
// FRF import from CSV text.
#include <string>

#include "spm/ident/frf.h"

namespace spm::ident {

/// Reads an FRF from a CSV file with a header row naming the columns freq_hz, re, im and
/// optionally coherence (any order, case-insensitive, other columns ignored). Text after '#'
/// is a comment; blank lines are skipped. Numbers in C locale ("1e-3", "-0.5").
/// Repeated frequencies on adjacent lines: per options.duplicates (default an error).
/// Returns FrfData with source = path. Validated as Validate(FrfData).
/// Throws spm::InputError(what, "<path> line <n>[ column <name>]", value) for: unreadable file,
/// missing header or column, wrong field count, garbled number, NaN, Inf, negative,
/// non-increasing or duplicate frequency, coherence outside [0, 1], no data rows.
FrfData ReadFrfCsv(const std::string& path, const FrfReadOptions& options = {});

}  // namespace spm::ident
