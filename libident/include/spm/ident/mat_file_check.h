#pragma once
// Structural check of a MATLAB MAT-file before matio reads it.
#include <string>

namespace spm::ident {

/// What CheckMatFile saw.
struct MatFileCheck {
  int version = 0;              ///< 5 (Level 5 / v6 / v7 with compression) or 73 (v7.3, HDF5)
  int variables = 0;            ///< top-level data elements (v5), 0 for v7.3
  long long inflated_bytes = 0; ///< bytes of matrix data examined after decompression (v5)
};

/// Checks that a Level-5 MAT-file (MATLAB "MAT-file" format, Level 5, The MathWorks, sections
/// "Data Element Format", "miMATRIX", "miCOMPRESSED") is consistent before matio allocates what
/// its headers declare: matio trusts them, and a corrupt or truncated file made it allocate tens
/// of GB (found by tests/fuzz fuzz_frf_mat). Checked, recursively through structs, objects and
/// cells: every element's byte count fits in its parent (truncation), compressed elements inflate
/// (zlib) to at most `kMaxInflatedBytes`, and the dimensions' product fits the element's data
/// (each value needs >= 1 byte, each struct field or cell >= one 8-byte tag). Sparse and opaque
/// (MCOS) arrays are checked for size only. v7.3 files (HDF5) are left to HDF5.
/// @param path the file.
/// @return the version and what was examined.
/// @throws InputError "not a MAT-file (...)", "truncated .mat file", "corrupt .mat file" with the
///         byte offset.
MatFileCheck CheckMatFile(const std::string& path);

/// Largest total decompressed size CheckMatFile accepts (FRF files are kilobytes to megabytes).
inline constexpr long long kMaxInflatedBytes = 256LL << 20;

}  // namespace spm::ident
