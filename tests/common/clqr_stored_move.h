#pragma once
// Constrained-LQR problems stored from the afm_clqr study (tests/design/data/clqr_*.txt):
// identified 12-state G_1, inverse-LQR Q, r, Q_p from the DARE, N = 400, in the error
// coordinates of the interior point (A, B, Q, Q_p, x_e(0), then "scalars r N lo hi du"; 17
// significant digits). Shared by tests/design/test_clqr.cpp and tests/bench/bench_clqr.cpp.
#include <Eigen/Dense>
#include <fstream>
#include <stdexcept>
#include <string>

#include "spm/design/lq/clqr.h"

namespace spm::test {

struct StoredClqrMove {
  design::ClqrProblem pb;
  design::ClqrOptions opt;  ///< horizon, u_max_v and slew_max_v_per_sample of the stored move
};

/// Loads tests/design/data/<file>. lo = -u_max - u_ss and hi = u_max - u_ss give u_ss and u_max
/// back; C = g^T / |g|^2 (g = (I - A)^-1 B, unit DC gain) with y_ref = u_ss reproduces them in
/// SolveClqr. Throws std::runtime_error on a missing or malformed file.
inline StoredClqrMove LoadStoredClqrMove(const std::string& file) {
  const std::string path = std::string(SPM_SOURCE_DIR) + "/tests/design/data/" + file;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  auto read_matrix = [&](const char* expected) {
    std::string name;
    int rows = 0, cols = 0;
    in >> name >> rows >> cols;
    if (name != expected || rows <= 0 || cols <= 0) throw std::runtime_error(path + ": expected matrix " + expected);
    Eigen::MatrixXd M(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) in >> M(i, j);
    return M;
  };
  StoredClqrMove m;
  m.pb.A = read_matrix("A");
  m.pb.B = read_matrix("B");
  m.pb.Q = read_matrix("Q");
  m.pb.Q_p = read_matrix("Q_p");
  const Eigen::VectorXd x_e0 = read_matrix("x0");
  std::string word;
  for (int i = 0; i < 6; ++i) in >> word;  // "scalars r N lo hi du"
  double r = 0.0, lo = 0.0, hi = 0.0;
  in >> r >> m.opt.horizon >> lo >> hi >> m.opt.slew_max_v_per_sample;
  if (in.fail()) throw std::runtime_error(path + ": malformed scalars");
  m.pb.R = Eigen::MatrixXd::Constant(1, 1, r);
  const double u_ss = -0.5 * (lo + hi);
  m.opt.u_max_v = 0.5 * (hi - lo);
  const auto n = m.pb.A.rows();
  const Eigen::VectorXd g = (Eigen::MatrixXd::Identity(n, n) - m.pb.A).lu().solve(m.pb.B);
  m.pb.C = g.transpose() / g.squaredNorm();
  m.pb.y_ref = u_ss;
  m.pb.x0 = x_e0 + g * u_ss;
  return m;
}

}  // namespace spm::test
