#pragma once
// Pairing of requested eigenvalues into real values and conjugate pairs, shared by the pole
// placement and the Braker & Pao pole recipe (private to libdesign/src/lq).
#include <algorithm>
#include <cmath>
#include <complex>
#include <fmt/format.h>
#include <string>
#include <vector>

#include "spm/sim/errors.h"
#include "spm/sim/state_space.h"

namespace spm::design::detail {

using Complex = std::complex<double>;

inline bool LessComplex(const Complex& a, const Complex& b) {
  return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
}

inline std::string Fmt(const Complex& z) { return fmt::format("{}{:+}i", z.real(), z.imag()); }

// A requested eigenvalue block: one real value or a pair (value with Im > 0 and its conjugate).
struct ConjugateBlock {
  Complex lambda;
  bool pair;
};

inline std::vector<ConjugateBlock> PairUp(const sim::ComplexVector& poles, double tol, const char* where) {
  std::vector<ConjugateBlock> blocks;
  std::vector<Complex> pos, neg;
  for (const auto& p : poles) {
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag())) throw InputError("non-finite pole", where, Fmt(p));
    const double scale = std::max(1.0, std::abs(p));
    if (std::abs(p.imag()) <= tol * scale) {
      blocks.push_back({Complex(p.real(), 0.0), false});
    } else if (p.imag() > 0) {
      pos.push_back(p);
    } else {
      neg.push_back(p);
    }
  }
  std::vector<bool> used(neg.size(), false);
  for (const auto& p : pos) {
    size_t best = neg.size();
    double dist = 1e300;
    for (size_t j = 0; j < neg.size(); ++j) {
      if (!used[j] && std::abs(std::conj(neg[j]) - p) < dist) {
        dist = std::abs(std::conj(neg[j]) - p);
        best = j;
      }
    }
    if (best == neg.size() || dist > 1e-9 * std::max(1.0, std::abs(p))) {
      throw InputError("complex pole without its conjugate", where, Fmt(p));
    }
    used[best] = true;
    blocks.push_back({0.5 * (p + std::conj(neg[best])), true});
  }
  for (size_t j = 0; j < neg.size(); ++j) {
    if (!used[j]) throw InputError("complex pole without its conjugate", where, Fmt(neg[j]));
  }
  return blocks;
}

}  // namespace spm::design::detail
