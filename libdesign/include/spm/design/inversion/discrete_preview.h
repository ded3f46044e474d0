#pragma once
// Finite-preview optimal inverse of a DISCRETE SISO model (Zou & Devasia eqs. (19)-(21), (30) in
// discrete time; issue 15, part 2), for a periodic desired output sampled at the model's h:
//  - u_opt (19): u_opt,k = v_{k + n_d} with v = G_1,opt y_d = v_s + v_u, v_s the periodic steady
//    state of the causal part (|z| < 1, x_{k+1} = A_s x_k + B_s y_k), v_u = C_u x of the anticausal
//    bounded solution x_k = A_u^-1 (x_{k+1} - B_u y_k) (|eig A_u| > 1, so A_u^-1 contracts),
//    x_k = -sum_{j>=0} A_u^-(j+1) B_u y_{k+j}.
//  - u~ (20)-(21) with a preview of m samples (T_p = m h): p = m - n_d samples are left for the
//    anticausal sum, u~_k = u_opt,k - C_u A_u^-(p+1) x_{k + n_d + p + 1} (p >= 0, exact); for
//    m < n_d the unstable part is dropped and the causal terms on y_{k+n_d-l}, l < n_d - m, too.
//  - E_i, E_o of eq. (30): ||u_opt - u~||_inf / ||u_opt||_inf, the same for y = G u (periodic).
// Each preview costs O(N n).
#include <vector>

#include <Eigen/Dense>

#include "spm/design/inversion/discrete_optimal_inverse.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/raster_reference.h"

namespace spm::design {

/// E_i, E_o at a preview of m samples.
struct DiscretePreviewPoint {
  int tp_samples = 0;
  double tp_ms = 0.0;  ///< tp_samples h (h in the model's time unit, ms in spm-preview)
  double e_i = 0.0;
  double e_o = 0.0;
};

class DiscretePreviewEngine {
 public:
  /// g: the plant G = G_1 z^-n_d (discrete SISO, stable), split: of G_1,opt
  /// (SplitInsideOutsideUnitCircle), y_d: periodic, y_d.h_ms equal to g.ts_s (relative 1e-9).
  /// Throws InputError (aperiodic y_d, sample times differ, g unstable, sizes).
  DiscretePreviewEngine(const sim::StateSpace& g, const StableUnstableSplit& split, const SampledSignal& y_d);

  const Eigen::VectorXd& UOpt() const { return u_opt_; }
  const Eigen::VectorXd& YOpt() const { return y_opt_; }
  int DelaySamples() const { return n_d_; }
  double SampleTime() const { return h_; }
  const StableUnstableSplit& Split() const { return split_; }
  const Eigen::MatrixXd& AnticausalStates() const { return x_u_; }  ///< x_k of G_u, n_u x N

  /// u~ and y~ at a preview of m >= 0 samples. Throws InputError for m < 0.
  PreviewEngine::Finite Evaluate(int tp_samples) const;
  /// E_i, E_o of eq. (30) at m samples.
  DiscretePreviewPoint Errors(int tp_samples) const;

 private:
  Eigen::VectorXd InputCorrection(int tp_samples) const;  // u~ - u_opt
  Eigen::VectorXd PeriodicOutput(const Eigen::VectorXd& u) const;

  sim::StateSpace g1_;
  StableUnstableSplit split_;
  SampledSignal y_d_;
  int n_d_ = 0;
  double h_ = 0.0;
  Eigen::MatrixXd x_u_;
  Eigen::VectorXd u_opt_, y_opt_;
};

/// The preview-time analysis in discrete time (analogue of Remark 12 and Lemma 7): the anticausal
/// modes decay geometrically, |A_u^-(p+1)| ~ |z_dom|^-(p+1) with z_dom the unstable pole of G_opt
/// nearest the circle, so the rule T_p = rule_factor / ln|z_dom| samples (the continuous
/// 4 / Re(lambda) with Re(lambda) = ln|z| / h), and the bound
///   max_k |u~_k - u_opt,k| <= ||C_u A_u^-(p+1)||_2 max_k ||x_k||_2 =: bound(p),
/// of which the smallest p with bound(p) <= epsilon_v (+ n_d) is reported.
struct DiscretePreviewAnalysis {
  sim::Complex dominant_unstable_pole;  ///< z_dom (Im >= 0)
  double decay_per_sample = 0.0;        ///< 1 / |z_dom|
  double tp_rule_samples = 0.0;         ///< rule_factor / ln|z_dom| + n_d
  int tp_bound_samples = -1;            ///< smallest m with bound(m - n_d) <= epsilon_v; -1 if none up to max_samples
};

/// The analysis above for an engine; epsilon_v is in the unit of u (V). max_samples caps the search.
/// Throws InputError for epsilon_v <= 0 or rule_factor <= 0.
DiscretePreviewAnalysis AnalyzeDiscretePreview(const DiscretePreviewEngine& engine, double rule_factor,
                                               double epsilon_v, int max_samples = 1000000);

/// The periodic steady-state response y_k = C x_k + D u_k of a stable discrete model
/// x_{k+1} = A x_k + B u_k to one period u (x_0 = (I - A^N)^-1 x_N|_{x_0 = 0}), without delay.
Eigen::VectorXd PeriodicDiscreteResponse(const sim::StateSpace& sys, const Eigen::VectorXd& u);

}  // namespace spm::design
