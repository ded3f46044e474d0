#include "spm/design/lq/observer.h"

#include <cmath>
#include <fmt/format.h>

#include "spm/sim/errors.h"

namespace spm::design {

void ObserverOptions::Validate() const {
  Require(q_scale > 0.0 && std::isfinite(q_scale), "ObserverOptions::q_scale", q_scale, "q_scale > 0");
  Require(r > 0.0 && std::isfinite(r), "ObserverOptions::r", r, "r > 0");
  riccati.Validate();
}

ObserverDesign DesignObserver(const sim::StateSpace& g1, const ObserverOptions& options) {
  options.Validate();
  sim::Validate(g1, "DesignObserver(G_1)");
  Require(g1.IsDiscrete(), "DesignObserver(G_1)", g1.ts_s, "discrete model (ts_s > 0)");
  Require(g1.NumInputs() == 1 && g1.NumOutputs() == 1, "DesignObserver(G_1)", g1.NumInputs(), "SISO model");
  const Eigen::MatrixXd W = options.state_weight == ObserverStateWeight::kCtC ? Eigen::MatrixXd(g1.C.transpose() * g1.C)
                                                            : Eigen::MatrixXd(g1.B * g1.B.transpose());
  ObserverDesign d;
  d.dare = SolveDare(g1.A.transpose(), g1.C.transpose(), options.q_scale * W,
                     Eigen::MatrixXd::Constant(1, 1, options.r), options.riccati);
  if (!d.dare.Ok()) {
    throw NumericalError("observer DARE failed: " + d.dare.message, "DesignObserver", ToString(d.dare.status));
  }
  d.L1 = d.dare.K.transpose().col(0);
  d.L = Eigen::VectorXd::Zero(g1.NumStates() + g1.input_delay_samples);
  d.L.head(g1.NumStates()) = d.L1;
  d.estimator_poles = d.dare.closed_loop_poles;  // eig(A^T - C^T K) = eig(A - L_1 C)
  return d;
}

EstimatorCost EstimatorMultiplies(int num_plant_states, int delay_samples) {
  const long ns = num_plant_states, n = ns + delay_samples;
  return {n * n + 2 * n, ns * ns + 2 * ns};
}

FullEstimator::FullEstimator(const sim::StateSpace& g2, const Eigen::VectorXd& L, const Eigen::VectorXd& xi0) {
  const int n = g2.NumStates();
  Require(g2.input_delay_samples == 0, "FullEstimator(G_2)", g2.input_delay_samples, "input_delay_samples == 0");
  Require(g2.NumInputs() == 1 && g2.NumOutputs() == 1, "FullEstimator(G_2)", g2.NumInputs(), "SISO model");
  Require(L.size() == n, "FullEstimator(L)", L.size(), "L has one entry per state of G_2");
  Require(xi0.size() == 0 || xi0.size() == n, "FullEstimator(xi0)", xi0.size(), "empty or one entry per state");
  F_ = g2.A - L * g2.C;
  G_ = g2.B.col(0);
  L_ = L;
  xi_ = xi0.size() ? xi0 : Eigen::VectorXd::Zero(n);
  tmp_.resize(n);
}

const Eigen::VectorXd& FullEstimator::Step(double u, double y) {
  tmp_.noalias() = F_ * xi_;
  tmp_ += G_ * u + L_ * y;
  xi_.swap(tmp_);
  return xi_;
}

DelayStructuredEstimator::DelayStructuredEstimator(const sim::StateSpace& g1, const Eigen::VectorXd& L1,
                                                   const Eigen::VectorXd& xi0) {
  const int ns = g1.NumStates(), nd = g1.input_delay_samples;
  Require(g1.NumInputs() == 1 && g1.NumOutputs() == 1, "DelayStructuredEstimator(G_1)", g1.NumInputs(), "SISO model");
  Require(nd >= 0, "DelayStructuredEstimator(G_1)", nd, "input_delay_samples >= 0");
  Require(L1.size() == ns, "DelayStructuredEstimator(L1)", L1.size(), "L1 has one entry per state of G_1");
  Require(xi0.size() == 0 || xi0.size() == ns + nd, "DelayStructuredEstimator(xi0)", xi0.size(),
          "empty or n_s + n_d entries");
  F_ = g1.A - L1 * g1.C;
  B_ = g1.B.col(0);
  L1_ = L1;
  x_ = xi0.size() ? Eigen::VectorXd(xi0.head(ns)) : Eigen::VectorXd::Zero(ns);
  ring_.assign(nd, 0.0);
  for (int i = 0; i < nd && xi0.size(); ++i) ring_[i] = xi0(ns + i);
  tmp_.resize(ns);
}

double DelayStructuredEstimator::DelayedInput() const { return ring_.empty() ? 0.0 : ring_[head_]; }

void DelayStructuredEstimator::Step(double u, double y) {
  // With n_d = 0 the plant sees u(k) directly (Psi x_d is replaced by B u).
  const double u_delayed = ring_.empty() ? u : ring_[head_];
  tmp_.noalias() = F_ * x_;
  tmp_ += B_ * u_delayed + L1_ * y;
  x_.swap(tmp_);
  if (!ring_.empty()) {
    ring_[head_] = u;  // the oldest slot receives the newest input
    head_ = (head_ + 1) % ring_.size();
  }
}

Eigen::VectorXd DelayStructuredEstimator::State() const {
  const auto ns = x_.size();
  const size_t nd = ring_.size();
  Eigen::VectorXd xi(ns + nd);
  xi.head(ns) = x_;
  for (size_t i = 0; i < nd; ++i) xi(ns + i) = ring_[(head_ + i) % nd];
  return xi;
}

}  // namespace spm::design
