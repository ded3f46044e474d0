#pragma once
// A matrix of a results.json (an array of rows, conventions) as an Eigen matrix, for the tests
// that recompute a stage's numbers from the models it wrote.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace spm::test {

inline Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = rows ? static_cast<Eigen::Index>(j[0].size()) : 0;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < cols; ++k) m(i, k) = j[i][k].get<double>();
  return m;
}

}  // namespace spm::test
