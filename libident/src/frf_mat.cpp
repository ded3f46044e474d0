#include "spm/ident/frf_mat.h"
#include "spm/ident/mat_file_check.h"

#include <matio.h>

#include <fmt/format.h>
#include <memory>
#include <sstream>
#include <vector>

#include "spm/sim/errors.h"

namespace spm::ident {

void MatFields::Validate() const {
  Require(!struct_path.empty(), "MatFields::struct_path", struct_path, "struct_path not empty");
  Require(!freq_field.empty(), "MatFields::freq_field", freq_field, "freq_field not empty");
  Require(!frf_field.empty(), "MatFields::frf_field", frf_field, "frf_field not empty");
}

namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};

std::vector<std::string> SplitPath(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string part;
  while (std::getline(ss, part, '.')) out.push_back(part);
  return out;
}

const char* ClassName(matio_classes c) {
  switch (c) {
    case MAT_C_EMPTY: return "empty";
    case MAT_C_CELL: return "cell";
    case MAT_C_STRUCT: return "struct";
    case MAT_C_OBJECT: return "object";
    case MAT_C_CHAR: return "char";
    case MAT_C_SPARSE: return "sparse";
    case MAT_C_DOUBLE: return "double";
    case MAT_C_SINGLE: return "single";
    case MAT_C_OPAQUE: return "opaque (MATLAB class object, MCOS)";
    case MAT_C_FUNCTION: return "function handle";
    default: return "integer";
  }
}

size_t NumElements(const matvar_t* v) {
  size_t n = 1;
  for (int d = 0; d < v->rank; ++d) n *= v->dims[d];
  return v->rank == 0 ? 0 : n;
}

// Reads a numeric vector (double or single, real or complex) into re/im.
void ReadVector(const matvar_t* v, const std::string& where, bool allow_complex,
                std::vector<double>& re, std::vector<double>& im) {
  if (v->class_type != MAT_C_DOUBLE && v->class_type != MAT_C_SINGLE) {
    throw InputError("field is not a double or single vector", where, ClassName(v->class_type));
  }
  int non_singleton = 0;
  std::string dims;
  for (int d = 0; d < v->rank; ++d) {
    if (v->dims[d] > 1) ++non_singleton;
    if (d > 0) dims += 'x';
    dims += std::to_string(v->dims[d]);
  }
  if (non_singleton > 1) throw InputError("field is not a vector", where, dims);
  const size_t n = NumElements(v);
  if (n == 0 || v->data == nullptr) throw InputError("field is empty", where, dims);
  if (v->isComplex && !allow_complex) throw InputError("field is complex, expected real", where, dims);
  re.assign(n, 0.0);
  im.assign(n, 0.0);
  auto copy = [&](const void* src, std::vector<double>& dst) {
    if (v->class_type == MAT_C_DOUBLE) {
      const auto* p = static_cast<const double*>(src);
      for (size_t k = 0; k < n; ++k) dst[k] = p[k];
    } else {
      const auto* p = static_cast<const float*>(src);
      for (size_t k = 0; k < n; ++k) dst[k] = p[k];
    }
  };
  if (v->isComplex) {
    const auto* split = static_cast<const mat_complex_split_t*>(v->data);
    copy(split->Re, re);
    copy(split->Im, im);
  } else {
    copy(v->data, re);
  }
}

// Field `name` of the 1x1 struct `s` (whose dotted path is `at`); throws when missing.
matvar_t* Field(matvar_t* s, const std::string& name, const std::string& path, const std::string& at) {
  if (s->class_type != MAT_C_STRUCT) {
    throw InputError("not a struct", fmt::format("{} field {}", path, at), ClassName(s->class_type));
  }
  if (NumElements(s) != 1) {
    throw InputError("struct array, expected a 1x1 struct", fmt::format("{} field {}", path, at),
                     fmt::format("{} elements", NumElements(s)));
  }
  // matio trusts the struct header of the file: a corrupt file can declare fields without field
  // names or data, and Mat_VarGetStructFieldByName then dereferences null (found by
  // tests/fuzz fuzz_frf_mat; the input is kept in tests/fuzz/corpus/frf_mat/).
  {
    const unsigned nf = Mat_VarGetNumberOfFields(s);
    char* const* fn = Mat_VarGetStructFieldnames(s);
    bool intact = nf == 0 || (s->data != nullptr && fn != nullptr);
    for (unsigned k = 0; intact && k < nf; ++k) intact = fn[k] != nullptr;
    if (!intact) {
      throw InputError("corrupt struct in .mat file (fields without names or data)",
                       fmt::format("{} field {}", path, at), fmt::format("{} fields", nf));
    }
  }
  matvar_t* f = Mat_VarGetStructFieldByName(s, name.c_str(), 0);
  if (f == nullptr) {
    std::string names;
    const unsigned nf = Mat_VarGetNumberOfFields(s);
    char* const* fn = Mat_VarGetStructFieldnames(s);
    for (unsigned k = 0; k < nf; ++k) {
      if (k > 0) names += ',';
      names += fn[k];
    }
    throw InputError("missing field", fmt::format("{} field {}.{}", path, at, name),
                     fmt::format("fields present: {}", names));
  }
  if (f->class_type == MAT_C_OPAQUE || f->class_type == MAT_C_OBJECT) {
    throw InputError("field is a MATLAB class object that cannot be decoded",
                     fmt::format("{} field {}.{}", path, at, name), ClassName(f->class_type));
  }
  return f;
}

}  // namespace

FrfData ReadFrfMat(const std::string& path, const MatFields& fields, const FrfReadOptions& options) {
  fields.Validate();
  options.Validate();
  RequireFrfFileSize(path, options);
  (void)CheckMatFile(path);  // matio trusts the file's headers (see mat_file_check.h)
  std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw InputError("cannot open .mat file", path, "(unreadable or not a MAT file)");
  const auto parts = SplitPath(fields.struct_path);
  for (const auto& p : parts) {
    if (p.empty()) throw InputError("empty component in struct path", "MatFields::struct_path", fields.struct_path);
  }
  // Reading the whole variable decodes what matio can; MCOS fields come back as MAT_C_OPAQUE
  // placeholders without data and are never touched below unless asked for.
  std::unique_ptr<matvar_t, VarFreer> root(Mat_VarRead(mat.get(), parts[0].c_str()));
  if (!root) throw InputError("missing variable", fmt::format("{} field {}", path, parts[0]), parts[0]);
  matvar_t* s = root.get();
  std::string at = parts[0];
  for (size_t k = 1; k < parts.size(); ++k) {
    s = Field(s, parts[k], path, at);
    at += "." + parts[k];
  }
  std::vector<double> f_re, f_im, g_re, g_im, c_re, c_im;
  ReadVector(Field(s, fields.freq_field, path, at), fmt::format("{} field {}.{}", path, at, fields.freq_field),
             false, f_re, f_im);
  ReadVector(Field(s, fields.frf_field, path, at), fmt::format("{} field {}.{}", path, at, fields.frf_field),
             true, g_re, g_im);
  if (g_re.size() != f_re.size()) {
    throw InputError("FRF length differs from frequency length",
                     fmt::format("{} field {}.{}", path, at, fields.frf_field),
                     fmt::format("{} vs {}", g_re.size(), f_re.size()));
  }
  const bool with_coherence = !fields.coherence_field.empty();
  if (with_coherence) {
    const std::string where = fmt::format("{} field {}.{}", path, at, fields.coherence_field);
    ReadVector(Field(s, fields.coherence_field, path, at), where, false, c_re, c_im);
    if (c_re.size() != f_re.size()) {
      throw InputError("coherence length differs from frequency length", where,
                       fmt::format("{} vs {}", c_re.size(), f_re.size()));
    }
  }
  if (f_re.size() > static_cast<size_t>(options.max_points)) {
    throw InputError("more FRF points than the limit (raise frf.max_points, or decimate the measurement)",
                     fmt::format("{} field {}", path, fields.freq_field), fmt::format("{} > {} points", f_re.size(), options.max_points));
  }
  FrfData out;
  out.source = path;
  const auto n = static_cast<Eigen::Index>(f_re.size());
  out.freq_hz = Eigen::Map<const Eigen::VectorXd>(f_re.data(), n);
  out.response.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) out.response(k) = {g_re[k], g_im[k]};
  if (with_coherence) out.coherence = Eigen::Map<const Eigen::VectorXd>(c_re.data(), n);
  out = CollapseDuplicateFrequencies(out, options.duplicates);
  Validate(out, fmt::format("{} field {}", path, at));
  return out;
}

}  // namespace spm::ident
