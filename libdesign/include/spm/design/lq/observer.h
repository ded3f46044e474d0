#pragma once
// State estimation for G_2 with a large input delay (Braker & Pao Sec. III-A, III-B):
// the observer gain L_1 from a steady-state LQR on the dual of G_1, the full estimator (13) on
// G_2 with L = [L_1; 0], and the delay-structured estimator (19)-(20) that propagates the delay
// states as a shift register (same estimates, far fewer multiplications).
#include <array>
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "spm/sim/enum_names.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// W of the observer's dual LQR (ObserverOptions::state_weight).
enum class ObserverStateWeight { kCtC, kBBt };
/// The TOML spelling of each ObserverStateWeight (results.json and messages use the same).
constexpr std::array<EnumName<ObserverStateWeight>, 2> EnumNames(ObserverStateWeight) {
  return {{{ObserverStateWeight::kCtC, "c_t_c"}, {ObserverStateWeight::kBBt, "b_b_t"}}};
}

/// Options of the observer design (section "observer" of a study).
struct ObserverOptions {
  double q_scale = 55.5;  ///< gamma in Q = gamma W of the dual LQR (Sec. III-B: 55.5); > 0
  double r = 1.0;         ///< R of the dual LQR (Sec. III-B: 1); > 0
  /// W of the dual LQR: "c_t_c" (W = C^T C, as the paper writes it) or "b_b_t" (W = B B^T, the
  /// process-noise reading of the dual problem).
  ObserverStateWeight state_weight = ObserverStateWeight::kCtC;
  RiccatiOptions riccati;  ///< DARE numerics

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("q_scale", q_scale, "", "gamma of Q = gamma W in the LQR on the dual of G_1 (paper: 55.5)");
    v("r", r, "", "R of the LQR on the dual of G_1 (paper: 1)");
    v("state_weight", state_weight, "", "W of the dual LQR: c_t_c (paper) or b_b_t");
    v("riccati", riccati, "", "DARE numerics of the dual LQR");
  }
};

/// Observer gain and the DARE behind it.
struct ObserverDesign {
  Eigen::VectorXd L1;                 ///< n_s estimator gain of G_1: eig(A - L_1 C) stable
  Eigen::VectorXd L;                  ///< n_s + n_d gain of G_2: [L_1; 0] (L_2 = 0, eq. (18))
  sim::ComplexVector estimator_poles; ///< eig(A - L_1 C), sorted
  RiccatiResult dare;                 ///< DARE of the dual (A^T, C^T, q_scale W, r): L_1 = K_dual^T
};

/// L_1 = K_dual^T with K_dual the DARE gain of (A^T, C^T, Q = q_scale W, R = r) (Sec. III-B),
/// L = [L_1; 0_{n_d}] for G_2 (n_d = g1.input_delay_samples).
/// Preconditions: g1 discrete SISO. Throws InputError (options, model, PBH failures of the dual
/// DARE), NumericalError when the DARE has no stabilizing solution.
ObserverDesign DesignObserver(const sim::StateSpace& g1, const ObserverOptions& options = {});

/// Multiplications per sample of an estimator update (the FPGA cost of Sec. III-A).
struct EstimatorCost {
  long full = 0;        ///< eq. (13): (Phi - L H) xi: n^2, Gamma u: n, L y: n  (n = n_s + n_d)
  long structured = 0;  ///< eqs. (19)-(20): (A - L_1 C) x: n_s^2, B u(k - n_d): n_s, L_1 y: n_s; shift: 0
};
EstimatorCost EstimatorMultiplies(int num_plant_states, int delay_samples);

/// Full estimator (13): xi_hat(k+1) = (Phi - L H) xi_hat(k) + Gamma u(k) + L y(k) on G_2.
class FullEstimator {
 public:
  /// g2: discrete SISO G_2 without input delay (sim::AppendDelayStates), L: n entries.
  /// Throws InputError on size mismatch.
  FullEstimator(const sim::StateSpace& g2, const Eigen::VectorXd& L,
                const Eigen::VectorXd& xi0 = Eigen::VectorXd());
  /// Advances one sample with input u(k) and measurement y(k); returns xi_hat(k+1).
  const Eigen::VectorXd& Step(double u, double y);
  const Eigen::VectorXd& State() const { return xi_; }

 private:
  Eigen::MatrixXd F_;  // Phi - L H
  Eigen::VectorXd G_, L_, xi_, tmp_;
};

/// Delay-structured estimator (19)-(20):
///   x_hat(k+1) = (A - L_1 C) x_hat(k) + B u(k - n_d) + L_1 y(k),
///   x_hat_d(k+1) = S x_hat_d(k) + e_{n_d} u(k)   (a shift register, no multiplications).
class DelayStructuredEstimator {
 public:
  /// g1: discrete SISO G_1 with its input delay n_d (>= 0), L1: n_s entries; xi0: initial
  /// [x_hat; x_hat_d] (n_s + n_d) or empty (zero).
  DelayStructuredEstimator(const sim::StateSpace& g1, const Eigen::VectorXd& L1,
                           const Eigen::VectorXd& xi0 = Eigen::VectorXd());
  /// Advances one sample; returns nothing (State() assembles [x_hat; x_hat_d]).
  void Step(double u, double y);
  /// [x_hat; x_hat_d] with x_hat_d = [u(k - n_d); ...; u(k - 1)].
  Eigen::VectorXd State() const;
  const Eigen::VectorXd& PlantState() const { return x_; }
  /// u(k - n_d), the delayed input the plant sees now.
  double DelayedInput() const;

 private:
  Eigen::MatrixXd F_;  // A - L_1 C
  Eigen::VectorXd B_, L1_, x_, tmp_;
  std::vector<double> ring_;  // delay line, oldest at head_
  size_t head_ = 0;
};

}  // namespace spm::design
