#pragma once
// FRF import from MATLAB .mat files (v5/v7 through matio; v7.3 when matio was built with HDF5).
#include <string>

#include "spm/ident/frf.h"

namespace spm::ident {

/// Where the FRF lives inside the .mat file. Defaults: the layout of rabraker/AFM_CS sys_id files
/// (../shared/data/real/afm_z_axis_frf_long.mat).
struct MatFields {
  std::string struct_path = "modelFit.frf";       ///< variable name, then struct fields, '.'-separated
  std::string freq_field = "freq_s";              ///< real vector of frequencies in Hz
  std::string frf_field = "G_frf";                ///< complex (or real) vector of the FRF
  std::string coherence_field = "S_coherence";    ///< real vector in [0, 1]; empty = not read

  /// Throws InputError("Violated constraint: ...") when struct_path, freq_field or frf_field is empty.
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("struct_path", struct_path, "", "variable name then struct fields, '.'-separated");
    v("freq_field", freq_field, "", "field holding the frequencies in Hz");
    v("frf_field", frf_field, "", "field holding the complex FRF");
    v("coherence_field", coherence_field, "", "field holding the coherence; empty = none");
  }
};

/// Reads an FRF from a .mat file: opens `path`, reads the variable named by the first component
/// of fields.struct_path, walks the remaining components through 1x1 structs, then reads the
/// vectors freq_field, frf_field and (if non-empty) coherence_field of that struct. Fields the
/// reader is not asked for are never decoded, so MATLAB class objects (MCOS, matio's MAT_C_OPAQUE)
/// elsewhere in the file are skipped without failing. Vectors may have any shape with one
/// non-singleton dimension (e.g. 1x1x274); double or single.
/// Repeated adjacent frequencies per options.duplicates (default an error).
/// Returns FrfData with source = path, validated (Validate(FrfData)).
/// Throws spm::InputError(what, "<path> field <a.b.c>", value) for an unreadable file, a missing
/// variable or field, a field that is not a struct / numeric vector / is a class object, a
/// length mismatch, and every FrfData violation (NaN, Inf, non-increasing, duplicate).
FrfData ReadFrfMat(const std::string& path, const MatFields& fields = {}, const FrfReadOptions& options = {});

}  // namespace spm::ident
