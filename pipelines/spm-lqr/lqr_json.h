#pragma once
// Small writing helpers of the spm-lqr sections (lqr_sections.h).
#include <complex>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/sim/state_space.h"

namespace spm::lqr_stage {

/// The value, or JSON null for nullopt.
inline pipeline::Json OptionalToJson(const std::optional<double>& v) {
  return v ? pipeline::Json(*v) : pipeline::Json(nullptr);
}

/// An Options struct's fields (VisitFields) as a JSON object.
template <class Options>
pipeline::Json FieldsToJson(Options options) {
  pipeline::Json j = pipeline::Json::object();
  options.VisitFields([&](const char* name, auto& value, const char*, const char*) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::vector<std::complex<double>>>) {
      j[name] = pipeline::ComplexListToJson(value);
    } else {
      j[name] = value;
    }
  });
  return j;
}

/// A CSV column: its header name and its values.
using NamedColumn = std::pair<std::string, std::vector<double>>;

/// The CSV table of named columns, in the given order (each column's name beside its data).
inline pipeline::CsvTable NamedCsv(std::vector<NamedColumn> columns) {
  pipeline::CsvTable t;
  for (auto& [name, values] : columns) {
    t.header.push_back(name);
    t.columns.push_back(std::move(values));
  }
  return t;
}

/// The values of v as a std::vector (CSV column).
inline std::vector<double> ToColumn(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

/// Columns re, im (and kind) of complex value sets, kind = the set's index in `sets`.
inline pipeline::CsvTable PoleZeroCsv(const std::vector<sim::ComplexVector>& sets) {
  std::vector<double> re, im, kind;
  for (size_t k = 0; k < sets.size(); ++k) {
    for (const auto& z : sets[k]) re.push_back(z.real()), im.push_back(z.imag()), kind.push_back(static_cast<double>(k));
  }
  return NamedCsv({{"re", re}, {"im", im}, {"kind", kind}});
}

/// <stem>.csv with every set (PoleZeroCsv), and one CSV per kind for the report's pole-zero maps
/// (<stem>_k<kind>.csv, columns re, im), keeping the values with |z| <= 1.5 so that far discrete
/// zeros (e.g. ZOH sampling zeros near -14) do not squeeze the unit circle.
inline void WritePoleZeroCsvs(pipeline::OutputDir& out, const std::string& stem, const std::vector<sim::ComplexVector>& sets) {
  out.AddCsv(stem + ".csv", PoleZeroCsv(sets));
  for (size_t k = 0; k < sets.size(); ++k) {
    std::vector<double> re, im;
    for (const auto& z : sets[k]) {
      if (std::abs(z) > 1.5) continue;
      re.push_back(z.real());
      im.push_back(z.imag());
    }
    out.AddCsv(stem + "_k" + std::to_string(k) + ".csv", NamedCsv({{"re", re}, {"im", im}}));
  }
}

}  // namespace spm::lqr_stage
