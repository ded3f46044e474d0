#pragma once
// The spectral radius of the plug-in RC loop for long periods (N up to 10^4 and more, the
// z scan's line periods) from a prediction of its dominant pole and two certified counts,
// instead of the ~25-40 circle counts of the bisection in ExactStability (rc_analysis.h):
// issue 17, the afm_z_grating zscan stage spent most of its time there.
//
// Why it works (notation of rc_analysis.h, Q(z) = a / (z + b), D = N - m1): the closed-loop poles
// are the roots of Phi(z) = z^D (z + b) - a (1 - k_rc z^m2 T(z)), i.e. z^D = F(z) with
// F = Q (1 - k_rc z^m2 T). For large D they lie on the curve |z| ~ |F(e^{j theta})|^{1/D}, one
// every 2 pi / D in angle; the largest sits near the maximum of |F| on the unit circle.
// The counts are ExactStability's (argument principle) on |z| = 1 of a scaled loop, exact for
// any circle |z| = r (see CountOutsideRadius); no part of its algorithm is repeated here.
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// The number of closed-loop poles of the RC loop (T, rc) with |z| > r, by ExactStability's
/// count on |w| = 1 of the loop scaled by z = r w: with b' = b / r, a' = sign(a) (1 + b') (so that
/// |a'| + |b'| = 1) and c = a r^-(D+1) / a', the scaled loop's Phi'(w) = r^-(D+1) Phi(r w) when
///   T'(w) = c r^m2 T(r w) + ((1 - c) / k_rc) w^-m2,   T(r w) = [A / r, B / r, C, D_T],
/// so its poles are those of the loop divided by r, its order D + 1 + n + m2 (the m2 added poles
/// of w^-m2 are at 0, inside). Returns ExactStability(T', rc', count only): `unstable_poles` is the
/// count outside r, `decided` false when a pole lies on |z| = r to working precision.
/// Preconditions: T discrete SISO (its input delay appended as states), r > |b| (the scaled Q
/// must stay a low-pass, -1 < b' <= 0), c finite. Throws InputError for r <= |b|, a non-finite c
/// and the errors of ExactStability.
RcStability CountOutsideRadius(const sim::StateSpace& T, const RcParameters& rc, double r,
                               const RcStabilityOptions& options = {});

/// ExactStability(T, rc, options) with the spectral radius found as follows when the loop is
/// stable (decided, no pole outside |z| = 1) and options.compute_radius is set:
///  1. prediction: |F(e^{j theta})| on a Nyquist grid of max(kMinPredictionGrid, D + m2 + n + 2)
///     points (sim::FrequencyResponseSiso), theta* its maximiser, start
///     z0 = |F(theta*)|^{1/D} e^{j theta0} with D theta0 = arg F(theta*) + 2 pi m nearest to D theta*;
///  2. Newton on Phi from z0 (T(z), T'(z) from a dense LU of zI - A_T, n small), steps capped at
///     |z| / (D + 1); then a walk to the neighbouring roots (Newton from z e^{+-j 2 pi / D}) while
///     their modulus increases;
///  3. certificate exactly as ExactStability's: CountOutsideRadius at |z*| (1 + radius_rel_tol)
///     is 0 and decided, at |z*| (1 - radius_rel_tol) it is >= 1 or undecided; then
///     spectral_radius = |z*|, [radius_lo, radius_hi] that bracket, newton_converged true.
/// When any step fails (an unstable or undecided loop, no convergence, a failed certificate,
/// r <= |b|) the result is ExactStability(T, rc, options) itself. stable, decided,
/// unstable_poles and order are always ExactStability's; spectral_radius agrees with it to
/// radius_rel_tol (both certified brackets hold the same largest modulus). `evaluations` counts
/// the characteristic-function evaluations of the counts plus the Newton steps.
/// Cost: 3 counts (|z| = 1 and the two certificate circles) instead of ~25-40.
/// Throws as ExactStability.
RcStability ExactStabilityFromPrediction(const sim::StateSpace& T, const RcParameters& rc,
                                         const RcStabilityOptions& options = {});

}  // namespace spm::design
