#include "spm/design/lq/integral_augment.h"

#include "spm/sim/errors.h"

namespace spm::design {

sim::StateSpace IntegralAugment(const sim::StateSpace& g2) {
  sim::Validate(g2, "IntegralAugment(G_2)");
  Require(g2.IsDiscrete(), "IntegralAugment(G_2)", g2.ts_s, "discrete model (ts_s > 0)");
  Require(g2.input_delay_samples == 0, "IntegralAugment(G_2)", g2.input_delay_samples,
          "input_delay_samples == 0 (append the delay states first)");
  Require(g2.NumInputs() == 1 && g2.NumOutputs() == 1, "IntegralAugment(G_2)", g2.NumInputs(), "SISO model");
  Require(g2.D.cwiseAbs().maxCoeff() == 0.0, "IntegralAugment(G_2)", g2.D(0, 0), "D == 0");
  const int n = g2.NumStates();
  sim::StateSpace g3;
  g3.A = Eigen::MatrixXd::Zero(n + 1, n + 1);
  g3.A(0, 0) = 1.0;
  g3.A.block(0, 1, 1, n) = g2.C;
  g3.A.block(1, 1, n, n) = g2.A;
  g3.B = Eigen::MatrixXd::Zero(n + 1, 1);
  g3.B.bottomRows(n) = g2.B;
  g3.C = Eigen::MatrixXd::Zero(1, n + 1);
  g3.C.rightCols(n) = g2.C;
  g3.D = Eigen::MatrixXd::Zero(1, 1);
  g3.ts_s = g2.ts_s;
  return g3;
}

Eigen::VectorXd IntegralReferenceColumn(int num_augmented_states) {
  Require(num_augmented_states >= 1, "IntegralReferenceColumn", num_augmented_states, "num_augmented_states >= 1");
  return Eigen::VectorXd::Unit(num_augmented_states, 0);
}

SplitGain SplitAugmentedGain(const Eigen::MatrixXd& K_aug) {
  Require(K_aug.rows() == 1 && K_aug.cols() >= 2, "SplitAugmentedGain(K_aug)", K_aug.cols(),
          "K_aug is 1 x (n + 1), n >= 1");
  SplitGain s;
  s.k_i = K_aug(0, 0);
  s.K = K_aug.row(0).tail(K_aug.cols() - 1);
  return s;
}

double AugmentedControl(const SplitGain& gain, double xi_i, const Eigen::VectorXd& xi_hat,
                        const Eigen::VectorXd& xi_ref, double u_ref) {
  return -gain.k_i * xi_i - gain.K.dot(xi_hat - xi_ref) + u_ref;
}

}  // namespace spm::design
