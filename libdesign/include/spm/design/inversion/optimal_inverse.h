#pragma once
// Optimal-inverse filter of Zou & Devasia (IEEE TCST 2004), eqs. (4)-(6), built in state space:
//   G_opt(s) = [R(s) + G^T(-s) Q(s) G(s)]^-1 G^T(-s) Q(s) = G_rq^-1(s) G~(s) Q(s),
// with G~(s) = G^T(-s) (sim::ParaConjugate), G_rq = R + G~ Q G (sim::Parallel/Series), its
// state-space inverse (A - B D^-1 C, B D^-1, -D^-1 C, D^-1) and a minimal realization by an
// orthogonal staircase (Kalman) reduction. No polynomial is multiplied out.
// Units: s in the model's own time unit (rad/ms for the STM models of the paper).
#include <optional>
#include <string>
#include <vector>

#include "spm/sim/state_space.h"

namespace spm::design {

/// Rational weights of eq. (28) (section "weights" of a study):
///   r(s) = rho r_o(s),  r_o(s) = (1 - s/a)(1 + s/a) / ((1 - s/b)(1 + s/b)),  q(s) = 1 / r_o(s),
/// with a = r_zero_rad_per_ms, b = r_pole_rad_per_ms.
struct WeightOptions {
  double rho = 1.0 / 400.0;         ///< input-energy weight factor rho (eq. (28)); > 0
  double r_zero_rad_per_ms = 4.0;   ///< a: zeros +-a of r_o, poles of q (rad/ms); > 0, != b
  double r_pole_rad_per_ms = 80.0;  ///< b: poles +-b of r_o, zeros of q (rad/ms); > 0, != a

  /// Throws InputError "Violated constraint: ..." naming the field.
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("rho", rho, "", "input-energy weight factor rho of r(s) = rho r_o(s), eq. (28); > 0");
    v("r_zero_rad_per_ms", r_zero_rad_per_ms, "rad/ms", "zeros +-a of r_o(s) (poles of q); > 0");
    v("r_pole_rad_per_ms", r_pole_rad_per_ms, "rad/ms", "poles +-b of r_o(s) (zeros of q); > 0");
  }
};

/// Numerical tolerances of the optimal-inverse construction (section "numerics").
struct OptimalInverseOptions {
  /// A pole or zero lambda counts as on the imaginary axis when
  /// |Re lambda| <= axis_tol * max(1, |lambda|). Range (0, 1e-2].
  double axis_tol = 1e-8;
  /// Rank tolerance of the staircase minimal realization: a singular value sigma of a staircase
  /// block counts as zero when sigma <= minreal_tol * max(1, ||A||_F) (balanced coordinates,
  /// unit-norm B and C). Range (0, 1e-3].
  double minreal_tol = 1e-9;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("axis_tol", axis_tol, "", "relative distance below which a pole/zero is on the imaginary axis");
    v("minreal_tol", minreal_tol, "", "relative rank tolerance of the staircase minimal realization");
  }
};

/// Weights R(s) = rho R_o(s) and Q(s) as p x p state-space models (continuous).
struct InverseWeights {
  sim::StateSpace R_o;  ///< R_o(s), p x p, proper, hyperbolic
  sim::StateSpace Q;    ///< Q(s), p x p, proper, hyperbolic
};

/// The weights of eq. (28) for p decoupled channels (R_o = r_o I_p, Q = q I_p), realized by
/// sim::ZpkToStateSpace: r_o = (b/a)^2 (s^2 - a^2)/(s^2 - b^2), q = (a/b)^2 (s^2 - b^2)/(s^2 - a^2).
/// Throws InputError (options violate their constraints, p < 1).
InverseWeights ZouDevasiaWeights(const WeightOptions& options, int p = 1);

/// The weights of eq. (28) against each other, behind Fig. 3's claims (Sec. IV-A: |q| > ratio |r| at
/// low frequencies, |r| > ratio |q| at high ones), r = rho r_o and q of `weights` (SISO).
struct WeightDominance {
  double q_over_r_at_low = 0.0;   ///< |q(j w_low)| / |r(j w_low)|
  double r_over_q_at_high = 0.0;  ///< |r(j w_high)| / |q(j w_high)|
  /// First frequency (rad/ms) where |q| / |r| crosses `ratio` (the edge of the low-frequency claim);
  /// empty when it does not cross on the grid.
  std::optional<double> q_over_r_edge_rad_per_ms;
  /// First frequency (rad/ms) where |r| / |q| crosses `ratio`; empty when it does not cross.
  std::optional<double> r_over_q_edge_rad_per_ms;
};

/// |q| / |r| at w_low, |r| / |q| at w_high (rad/ms) and the first crossings of `ratio` (> 0) by
/// each, found by sim::MagnitudeCrossings on a 2000-point log grid from 1e-2 to 1e4 rad/ms (1.6 Hz
/// to 1.6 MHz). For eq. (28): |q / r|(jw) = 1 / (rho r_o(jw)^2), r_o(jw) = (1 + w^2/a^2) / (1 + w^2/b^2).
/// Preconditions: SISO weights, rho > 0, w_low and w_high finite. Throws InputError (from the
/// frequency-response calls: non-SISO weights, ratio <= 0).
WeightDominance CompareWeights(const InverseWeights& weights, double rho, double low_rad_per_ms,
                               double high_rad_per_ms, double ratio);

/// Checks Assumption 1 (Zou & Devasia): G square, invertible (normal rank p) and hyperbolic
/// (no pole and no transmission zero on the imaginary axis, tolerance axis_tol).
/// Throws InputError("Assumption 1 violated: ...", where, the offending pole/zero).
void CheckAssumption1(const sim::StateSpace& g, double axis_tol, const std::string& where = "G");

/// The checks of DesignOptimalInverse that need no realization of G_opt: Assumption 1 on G,
/// Assumption 3 (no pole of R_o or Q on the axis, sizes), Assumption 2 at w -> inf (D of G_rq
/// symmetric positive definite) and rho > 0. Returns G_rq = rho R_o + G~ Q G.
/// Throws InputError naming the assumption, as DesignOptimalInverse.
sim::StateSpace CheckOptimalInverseAssumptions(const sim::StateSpace& g, const InverseWeights& weights,
                                               double rho, const OptimalInverseOptions& options = {});

/// Minimal realization by orthogonal staircase reductions (Van Dooren / Varga) after a diagonal
/// balancing of (A, B, C) and scaling of B and C to unit norm: the controllability staircase of
/// (A, B) drops the uncontrollable part, the staircase of the dual (A^T, C^T) then drops the
/// unobservable part. A singular value sigma of a staircase block is zero when
/// sigma <= tol * max(1, ||A_balanced||_F). Returns the reduced model (same D, ts_s).
/// Throws InputError (invalid model, tol not in (0, 1)).
sim::StateSpace MinimalRealization(const sim::StateSpace& sys, double tol = 1e-9);

/// State-space inverse of a square model with invertible D:
/// (A - B D^-1 C, B D^-1, -D^-1 C, D^-1). Throws InputError (not square, D singular:
/// reciprocal condition <= 1e-12).
sim::StateSpace InverseSystem(const sim::StateSpace& sys);

/// Residual of the four-fold symmetry of Corollary 4.1: the set P must equal conj(P) and -P.
/// Returns max over p in P of the distance from -p and from conj(p) to P (nearest-neighbour
/// matching, each point used once), divided by max(1, |p|). 0 for an exactly symmetric set.
double FourFoldSymmetryResidual(const sim::ComplexVector& poles);

/// Optimal-inverse filter at one rho.
struct OptimalInverse {
  double rho = 0.0;
  sim::StateSpace g_rq;       ///< G_rq = rho R_o + G~ Q G (eq. (6)), non-minimal in general
  sim::StateSpace g_opt;      ///< minimal realization of G_rq^-1 G~ Q
  int states_before_reduction = 0;  ///< states of the unreduced G_rq^-1 G~ Q
  sim::ComplexVector poles;   ///< poles of G_opt (eigenvalues of the minimal A), sorted
  sim::ComplexVector unstable_poles;  ///< poles with Re > 0, sorted
  double symmetry_residual = 0.0;     ///< FourFoldSymmetryResidual(poles) (Corollary 4.1)
  double min_axis_distance = 0.0;     ///< min |Re p| / max(1, |p|) over the poles (Lemma 3)
};

/// G_opt(s) of eq. (6) for R = rho R_o. Sizes: G p x p; R_o, Q p x p.
/// Steps: Assumption 1 on G; weights finite and hyperbolic on the axis (Assumption 3: no pole
/// of R_o or Q on the axis); Assumption 2: D of G_rq (= G_rq(j inf)) symmetric positive definite
/// and no transmission zero of G_rq on the axis (then G_rq(jw) > 0 on the whole axis by
/// continuity); G_rq^-1 by InverseSystem; G_opt = G_rq^-1 G~ Q (sim::Series); minimal realization;
/// Lemma 3 (no pole of G_opt on the axis) checked on the result.
/// Throws InputError naming the violated assumption (or "Violated constraint: rho > 0") with the
/// offending value; NumericalError when the eigenvalue iteration fails.
OptimalInverse DesignOptimalInverse(const sim::StateSpace& g, const InverseWeights& weights,
                                    double rho, const OptimalInverseOptions& options = {});

}  // namespace spm::design
