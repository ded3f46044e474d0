#pragma once
// Matrices, vectors and complex lists of a results.json (conventions) as Eigen / std types, for the tests
// that recompute a stage's numbers from the models it wrote.
#include <Eigen/Dense>
#include <complex>
#include <nlohmann/json.hpp>
#include <vector>

namespace spm::test {

inline Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = rows ? static_cast<Eigen::Index>(j[0].size()) : 0;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < cols; ++k) m(i, k) = j[i][k].get<double>();
  return m;
}

/// A vector of a results.json (an array of numbers) as an Eigen vector.
inline Eigen::VectorXd VectorFromJson(const nlohmann::json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = j[static_cast<size_t>(i)].get<double>();
  return v;
}

/// A list of complex numbers of a results.json ([re, im] pairs, conventions).
inline std::vector<std::complex<double>> ComplexListFromJson(const nlohmann::json& j) {
  std::vector<std::complex<double>> v;
  for (const auto& z : j) v.emplace_back(z[0].get<double>(), z[1].get<double>());
  return v;
}

}  // namespace spm::test
