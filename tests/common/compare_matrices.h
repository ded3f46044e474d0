#pragma once
// Test helpers: compare matrices, vectors and sets of complex numbers with a named tolerance.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <complex>
#include <vector>

namespace spm::test {

/// Asserts max |a - b| <= tol * max(1, max|b|) elementwise-relative to the reference scale.
/// Use as EXPECT_TRUE(CompareMatrices(a, b, kTol)).
template <class DerivedA, class DerivedB>
::testing::AssertionResult CompareMatrices(const Eigen::MatrixBase<DerivedA>& a,
                                           const Eigen::MatrixBase<DerivedB>& b, double tol,
                                           bool relative = true) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "size " << a.rows() << "x" << a.cols() << " vs "
                                         << b.rows() << "x" << b.cols();
  }
  if (a.size() == 0) return ::testing::AssertionSuccess();
  const double scale = relative ? std::max(1.0, static_cast<double>(b.cwiseAbs().maxCoeff())) : 1.0;
  const double err = static_cast<double>((a - b).cwiseAbs().maxCoeff());
  if (!(err <= tol * scale)) {
    return ::testing::AssertionFailure() << "max abs difference " << err << " > tol " << tol
                                         << " * scale " << scale << "\nA =\n" << a << "\nB =\n" << b;
  }
  return ::testing::AssertionSuccess();
}

/// Matches two multisets of complex numbers (greedy nearest neighbour, each used once) and
/// asserts |a_i - b_match| <= tol * max(1, |b_match|) (relative), for poles and zeros.
inline ::testing::AssertionResult CompareComplexSets(std::vector<std::complex<double>> a,
                                                     std::vector<std::complex<double>> b,
                                                     double tol) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << "count " << a.size() << " vs " << b.size();
  }
  std::vector<bool> used(b.size(), false);
  for (const auto& x : a) {
    double best = 1e300;
    size_t best_j = 0;
    for (size_t j = 0; j < b.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(x - b[j]);
      if (d < best) { best = d; best_j = j; }
    }
    used[best_j] = true;
    const double scale = std::max(1.0, std::abs(b[best_j]));
    if (!(best <= tol * scale)) {
      return ::testing::AssertionFailure() << "value " << x << " nearest " << b[best_j]
                                           << " differs by " << best << " > " << tol * scale;
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace spm::test
