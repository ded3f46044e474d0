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
  /// with_output = false leaves y_opt out (one periodic response of G_1 less, for a caller that
  /// needs the inputs only: Input); YOpt() is then empty and Evaluate, Errors throw.
  DiscretePreviewEngine(const sim::StateSpace& g, const StableUnstableSplit& split, const SampledSignal& y_d,
                        bool with_output = true);

  const Eigen::VectorXd& UOpt() const { return u_opt_; }
  const Eigen::VectorXd& YOpt() const { return y_opt_; }
  int DelaySamples() const { return n_d_; }
  double SampleTime() const { return h_; }
  const StableUnstableSplit& Split() const { return split_; }
  const Eigen::MatrixXd& AnticausalStates() const { return x_u_; }  ///< x_k of G_u, n_u x N
  const sim::StateSpace& DelayFreePlant() const { return g1_; }      ///< G_1 of G = G_1 z^-n_d

  /// u~ and y~ at a preview of m >= 0 samples. Throws InputError for m < 0 and for an engine
  /// built without outputs.
  PreviewEngine::Finite Evaluate(int tp_samples) const;
  /// u~ alone at m >= 0 samples: Evaluate(m).u, bit for bit, without y~ (one periodic response
  /// of G_1 less). Throws InputError for m < 0.
  Eigen::VectorXd Input(int tp_samples) const;
  /// E_i, E_o of eq. (30) at m samples.
  DiscretePreviewPoint Errors(int tp_samples) const;

 private:
  Eigen::VectorXd InputCorrection(int tp_samples) const;  // u~ - u_opt
  Eigen::VectorXd PeriodicOutput(const Eigen::VectorXd& u) const;
  void RequireOutput(const char* where) const;  // throws InputError for with_output = false

  sim::StateSpace g1_;
  StableUnstableSplit split_;
  SampledSignal y_d_;
  int n_d_ = 0;
  double h_ = 0.0;
  Eigen::MatrixXd x_u_;
  Eigen::VectorXd u_opt_, y_opt_;
  bool with_output_ = true;
};

/// The preview-time analysis in discrete time (analogue of Remark 12 and Lemma 7). With p = m - n_d
/// >= 0 samples left for the anticausal sum, the dropped tail is exactly (see Evaluate)
///   u~_k - u_opt,k = -C_u A_u^-(p+1) x_{k + n_d + p + 1},
/// so, with x_max = max_k ||x_k||_2 over the period and ||g||_1 = sum_k |g_k| the l1 norm of the
/// plant's impulse response (its l_inf -> l_inf gain), the output error is bounded by
///   max_k |y~_k - y_opt,k| <= ||g||_1 ||C_u A_u^-(p+1)||_2 x_max =: bound(m)
/// (Cauchy-Schwarz, then Young's inequality), the discrete analogue of eq. (24). The anticausal
/// modes decay geometrically, |A_u^-(p+1)| ~ |z_dom|^-(p+1) with z_dom the unstable pole nearest
/// the circle, hence the rule T_p = rule_factor / ln|z_dom| samples (+ n_d), the continuous
/// 4 / Re(lambda) with Re(lambda) = ln|z| / h.
struct DiscretePreviewAnalysis {
  sim::Complex dominant_unstable_pole;  ///< z_dom (Im >= 0)
  double decay_per_sample = 0.0;        ///< 1 / |z_dom|
  double tp_rule_samples = 0.0;         ///< rule_factor / ln|z_dom| + n_d
  double plant_l1_norm = 0.0;           ///< ||g||_1 (unit of y per unit of u)
  double x_max = 0.0;                   ///< max_k ||x_k||_2 of the anticausal states
  int tp_bound_samples = -1;            ///< smallest m >= n_d with bound(m) <= epsilon_y; -1 if none up to max_samples
};

/// The analysis above for an engine; epsilon_y is in the unit of y (angstrom). ||g||_1 is summed
/// until the remaining Markov parameters are below 1e-13 of the sum (||C|| ||A^k B|| and the
/// geometric tail of the spectral radius). max_samples caps the search.
/// Throws InputError for epsilon_y <= 0 or rule_factor <= 0.
DiscretePreviewAnalysis AnalyzeDiscretePreview(const DiscretePreviewEngine& engine, double rule_factor,
                                               double epsilon_y, int max_samples = 1000000);

/// bound(m) of DiscretePreviewAnalysis for m >= n_d samples of preview (0 without unstable part).
/// Throws InputError for m < n_d.
double DiscretePreviewOutputBound(const DiscretePreviewEngine& engine, const DiscretePreviewAnalysis& analysis,
                                  int tp_samples);

/// ||g||_1 = |D| + sum_{k >= 0} |C A^k B| of a stable discrete SISO model (delay-free), truncated
/// where ||C|| ||A^k B|| / (1 - spectral radius) drops below 1e-13 of the sum (at most 10^7 terms).
/// Throws InputError (not SISO, not stable).
double ImpulseResponseL1Norm(const sim::StateSpace& g);

/// The periodic steady-state response y_k = C x_k + D u_k of a stable discrete model
/// x_{k+1} = A x_k + B u_k to one period u (x_0 = (I - A^N)^-1 x_N|_{x_0 = 0}), without delay.
Eigen::VectorXd PeriodicDiscreteResponse(const sim::StateSpace& sys, const Eigen::VectorXd& u);

/// The periodic steady-state response of G = G_1 z^-n_d: y_k = [G_1 u]_{(k - n_d) mod N}, with
/// [G_1 u] = PeriodicDiscreteResponse(g1, u) (g1 delay-free, stable). Sizes: u and y N.
Eigen::VectorXd PeriodicDelayedResponse(const sim::StateSpace& g1, int delay_samples, const Eigen::VectorXd& u);

/// The DC-gain baseline of Fig. 7 / Table I in discrete time: u = y_d / G(z = 1), y = G u
/// (PeriodicDelayedResponse, the delay of g included). Throws InputError (not discrete SISO,
/// aperiodic y_d, a pole at z = 1).
DcGainInverse InvertDiscreteByDcGain(const sim::StateSpace& g, const SampledSignal& y_d);

}  // namespace spm::design
