#pragma once
// Optimal inverse of Zou & Devasia (IEEE TCST 2004, eqs. (4)-(6)) for a DISCRETE SISO model
// G(z) = G_1(z) z^-n_d at sample time h (issue 15, part 2), in state space:
//   G_1,opt(z) = [R(z) + G~_1(z) Q(z) G_1(z)]^-1 G~_1(z) Q(z),   G~(z) = G^T(1/z),
//   G_opt(z)   = z^{n_d} G_1,opt(z)   (the delay exactly: |G| = |G_1| on the unit circle, so the
//                                       delay only shifts the inverse by n_d samples of preview).
// The weights of eq. (28) are functions of PHYSICAL frequency: they are realized in z by pole-zero
// matching so that r_o(e^{jwh}) follows r_o(jw) up to Nyquist (DiscreteZouDevasiaWeights).
// Time unit: the model's (ms for spm-preview: ts_s holds h in ms, weights in rad/ms).
#include <vector>

#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// G~(z) = G^T(1/z) of a discrete model with invertible A:
///   G~ = {A^-T, -A^-T C^T, B^T A^-T, D^T - B^T A^-T C^T}
/// (from (z^-1 I - A)^-1 = -A^-1 z (z I - A^-1)^-1 and z (zI - M)^-1 = I + M (zI - M)^-1), so that
/// G~(e^{jw}) = G(e^{jw})^H on the unit circle. The input delay must be split off first.
/// Throws InputError (continuous model, input delay != 0, A singular: a pole at z = 0, reciprocal
/// condition of A <= 1e-12).
sim::StateSpace DiscreteParaConjugate(const sim::StateSpace& sys);

/// Weights of eq. (28) at sample time h and how far they are from the continuous ones.
struct DiscreteWeights {
  InverseWeights weights;          ///< R_o(z), Q(z) = 1 / R_o(z), SISO, ts_s = h
  double max_r_o_deviation = 0.0;  ///< max_w |r_o,d(e^{jwh}) - r_o(jw)| / |r_o(jw)|, 0 < w <= pi / h
  double max_q_deviation = 0.0;    ///< the same for q
  double nyquist_rad_per_ms = 0.0; ///< pi / h, the top of the grid (rad per the time unit of h)
};

/// Eq. (28) in z by pole-zero matching (s = +-a -> z = e^{+-a h}, s = +-b -> z = e^{+-b h}), gain
/// matched at w = 0 (r_o(0) = 1):
///   r_o,d(z) = K (z - e^{ah})(z - e^{-ah}) / ((z - e^{bh})(z - e^{-bh})),  K = (cosh bh - 1) / (cosh ah - 1),
/// para-Hermitian (z - c)(z - 1/c) = z (z + 1/z - 2 cosh ln c), so that on the circle it is real:
///   r_o,d(e^{jwh}) = K (cosh ah - cos wh) / (cosh bh - cos wh) > 0,
/// equal to r_o(jw) = (b/a)^2 (w^2 + a^2) / (w^2 + b^2) to O((wh)^2) relative; q_d = 1 / r_o,d.
/// The deviations are reported on 2000 log-spaced w from 1e-4 pi/h to pi/h.
/// Throws InputError (options, h <= 0 or not finite).
DiscreteWeights DiscreteZouDevasiaWeights(const WeightOptions& options, double h);

/// Discrete optimal inverse at one rho.
struct DiscreteOptimalInverse {
  double rho = 0.0;
  int delay_samples = 0;       ///< n_d of G = G_1 z^-n_d: G_opt = z^{n_d} g1_opt (n_d samples of preview)
  sim::StateSpace g1;          ///< G_1 (delay split off)
  sim::StateSpace g_rq;        ///< R + G~_1 Q G_1, non-minimal in general
  sim::StateSpace g1_opt;      ///< minimal realization of G_rq^-1 G~_1 Q (delay-free)
  int states_before_reduction = 0;
  sim::ComplexVector poles;           ///< of g1_opt, sorted
  sim::ComplexVector unstable_poles;  ///< |z| > 1, sorted
  double symmetry_residual = 0.0;     ///< the set P against conj(P) and 1 / conj(P) (relative)
  double min_circle_distance = 0.0;   ///< min | |p| - 1 | over the poles
};

/// G_opt of eq. (6) for a discrete SISO G at weights `weights` (discrete, same ts_s), R = rho R_o.
/// Steps: delay split off; A of G_1 invertible (no pole at z = 0); no zero of G_1 on the unit
/// circle (| |z| - 1 | > axis_tol); G~_1 by DiscreteParaConjugate; G_rq = rho R_o + G~_1 Q G_1;
/// D of G_rq (G_rq at z = inf) > 0; G_rq^-1 G~_1 Q by InverseSystem and sim::Series; minimal
/// realization (minreal_tol); no pole of the result on the unit circle.
/// Throws InputError (not SISO, continuous, sample times differ, a pole at z = 0, a zero or a
/// pole of G_opt on the circle, rho <= 0) and NumericalError (eigenvalues).
DiscreteOptimalInverse DesignDiscreteOptimalInverse(const sim::StateSpace& g, const InverseWeights& weights,
                                                    double rho, const OptimalInverseOptions& options = {});

/// The finite-preview inverse as a filter (eqs. (20)-(21) in discrete time), for export:
///   u~_k = [G_s y](k + n_d) + sum_{j=0}^{N} h_j y_{k + n_d + j},   h_j = -C_u A_u^-(j+1) B_u,
/// the causal part G_s run on y advanced by n_d samples and N + 1 = preview_samples - n_d + 1 FIR
/// taps on the future samples (preview_samples >= n_d). Total preview: preview_samples.
struct DiscretePreviewFilter {
  sim::StateSpace causal;     ///< G_s (|z| < 1), ts_s = h
  std::vector<double> taps;   ///< h_0 .. h_N
  int delay_samples = 0;      ///< n_d
  int preview_samples = 0;    ///< n_d + N
};

/// The filter above from the split of g1_opt (SplitInsideOutsideUnitCircle). Throws InputError
/// when preview_samples < delay_samples or the split is not SISO.
DiscretePreviewFilter MakeDiscretePreviewFilter(const StableUnstableSplit& split, int delay_samples,
                                                int preview_samples);

/// The filter above in the form of docs/CONTROLLERS.md (kind preview_inverse): the causal part
/// driven by y_k itself, every look-ahead in the taps,
///   u~_k = sum_{i=0}^{n_p} f_i y_{k+i} + [G_c y](k),   n_p = preview_samples.
/// With G_s = (A, B, C, D), x its state, and n_d >= 1,
///   [G_s y](k + n_d) = C A^{n_d} x_k + C A^{n_d-1} B y_k + sum_{i=1}^{n_d-1} C A^{n_d-1-i} B y_{k+i} + D y_{k+n_d},
/// so G_c = (A, B, C A^{n_d}, C A^{n_d-1} B), f_i = C A^{n_d-1-i} B (0 < i < n_d), f_{n_d} = D + h_0 and
/// f_{n_d+j} = h_j (j >= 1); for n_d = 0, G_c = G_s and f = h. Sizes: taps n_p + 1, G_c as G_s.
struct DiscretePreviewFir {
  sim::StateSpace causal;    ///< G_c, driven by y_k, ts_s = h, no input delay
  std::vector<double> taps;  ///< f_0 .. f_{n_p}
};

/// The rearrangement above (exact: powers of A_s only). Throws InputError when the filter's sizes
/// disagree (taps.size() != preview_samples - delay_samples + 1, causal part not SISO).
DiscretePreviewFir FoldDelayIntoTaps(const DiscretePreviewFilter& filter);

}  // namespace spm::design
