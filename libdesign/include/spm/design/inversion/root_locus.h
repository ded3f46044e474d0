#pragma once
// Root locus of the optimal-inverse filter over the input-energy weight rho (Zou & Devasia
// Lemma 4, Fig. 4): R = rho R_o, G_opt = (rho R_o + G~ Q G)^-1 G~ Q.
#include <vector>

#include <Eigen/Dense>

#include "spm/design/inversion/optimal_inverse.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// Minimum-cost assignment (Hungarian / Kuhn-Munkres, O(n^2 m)) of the points a to distinct
/// points of b (|a| <= |b|) with cost |a_i - b_j|: returns match with a_i -> b[match[i]].
/// This is the branch-tracking rule of the root locus (the sum of the displacements between two
/// consecutive rho is minimal). Throws InputError when |a| > |b|.
std::vector<int> MatchNearest(const sim::ComplexVector& a, const sim::ComplexVector& b);

/// A branch point at infinity (beta = 0 in the QZ pencil, only at extreme rho) is reported as this
/// real value.
inline constexpr double kInfinitePole = 1e300;

/// Options of the root locus (section "root_locus").
struct RootLocusOptions {
  double rho_min = 1e-8;    ///< smallest rho of the log grid; > 0
  double rho_max = 1e4;     ///< largest rho; > rho_min
  int num_rho = 200;        ///< points of the base log grid; >= 2
  /// A base interval is bisected (in log rho) while some branch moves by more than
  /// max_step_rel * max(1, |p|) between its ends. Range (0, 1].
  double max_step_rel = 0.05;
  int max_refine_depth = 8;  ///< bisections per base interval at most; 0..30
  int max_points = 50000;    ///< cap on the total number of rho values; >= num_rho
  /// Lemma 4 is also checked far outside the plotted grid: the double limits (+-b of Q and R as
  /// rho -> 0, +-a as rho -> inf here) are approached only like sqrt(rho) (resp. sqrt(1/rho)),
  /// so at the grid ends they are still far (0.47 relative at rho = 1e-8 for the STM x axis).
  double lemma4_rho_small = 1e-16;  ///< rho of the rho -> 0 check; > 0, <= rho_min
  double lemma4_rho_large = 1e12;   ///< rho of the rho -> inf check; >= rho_max
  /// Workers for the base grid's rows (independent eigenvalue problems; the locus is the same
  /// for any count); 0 = std::thread::hardware_concurrency(); >= 0.
  int threads = 0;

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("rho_min", rho_min, "", "smallest rho of the log grid; > 0");
    v("rho_max", rho_max, "", "largest rho of the log grid; > rho_min");
    v("num_rho", num_rho, "", "points of the base log grid; >= 2");
    v("max_step_rel", max_step_rel, "", "refine while a branch moves more than this times max(1,|p|)");
    v("max_refine_depth", max_refine_depth, "", "bisections per base interval at most");
    v("max_points", max_points, "", "cap on the number of rho values");
    v("lemma4_rho_small", lemma4_rho_small, "", "rho of the Lemma 4 check rho -> 0 (<= rho_min)");
    v("lemma4_rho_large", lemma4_rho_large, "", "rho of the Lemma 4 check rho -> inf (>= rho_max)");
    v("threads", threads, "", "worker threads for the base grid, 0 = all cores; >= 0");
  }
};

/// Lemma 4 check at one end of the locus.
struct Lemma4Limit {
  double rho = 0.0;                 ///< the rho at which the branch ends were taken
  sim::ComplexVector expected;      ///< predicted finite limit points
  sim::ComplexVector matched;       ///< branch end points matched to them (same order)
  std::vector<double> distance;     ///< |matched - expected| / max(1, |expected|)
  double max_distance = 0.0;        ///< max of distance (0 when nothing is expected)
  sim::ComplexVector unmatched;     ///< branch ends with no finite limit (going to infinity)
};

/// Root locus result: poles(k, b) is branch b at rho[k]; branches are continuous in k.
struct RootLocus {
  std::vector<double> rho;          ///< increasing
  Eigen::MatrixXcd poles;           ///< rho.size() x number of branches, rad per time unit of G
  int num_refined = 0;              ///< rho values inserted by the adaptive refinement
  /// rho -> 0: zeros of G, G~(s) = G^T(-s), Q and poles of R (Lemma 4, first statement), at the
  /// first grid point rho_min (the branch starts) and at lemma4_rho_small (the limit).
  Lemma4Limit start, start_limit;
  /// rho -> inf: poles of G, G~, Q and zeros of R, at rho_max and at lemma4_rho_large.
  Lemma4Limit end, end_limit;
};

/// Root locus of G_opt over rho in [rho_min, rho_max] (log grid, refined adaptively where a
/// branch moves fast). The branch points at each rho are the zeros of G_rq(s) = rho R_o + G~ Q G,
/// the finite generalized eigenvalues of its Rosenbrock pencil (QZ; the input column scaled by
/// 1/(1 + rho) so that the pencil stays O(1): the eigenvalues of A - B D^-1 C lose all accuracy
/// below rho ~ 1e-11 since D ~ rho): by (6)/(8) these are the finite poles
/// of G_opt (the poles of G~ Q cancel in G_rq^-1 G~ Q). Unlike a minimal realization at each rho,
/// this keeps the near cancellations at the ends of the locus, where the branches meet their
/// Lemma 4 limits. Branches are tracked by MatchNearest between consecutive rho values.
/// SISO G: the first and last grid rows and the Lemma 4 points by QZ on the whole pencil, the
/// rows between with its infinite eigenvalue deflated by one rotation and the QR iteration on
/// the n x n Hessenberg rest (QZ where the deflation's cosine is below 1e-6): the same zeros to
/// ~1e-11 relative, in two thirds of the time (issue 17).
/// Preconditions: as DesignOptimalInverse (Assumptions 1-3, checked at rho_min and rho_max).
/// Throws InputError (options, assumptions), NumericalError (eigenvalue iteration).
RootLocus ComputeRootLocus(const sim::StateSpace& g, const InverseWeights& weights,
                           const RootLocusOptions& options = {},
                           const OptimalInverseOptions& inverse_options = {});

/// The root locus of a DISCRETE G = G_1 z^-n_d (issue 15, part 2): the same grid, refinement,
/// branch tracking and Lemma 4 checks as ComputeRootLocus, with G~_1(z) = G_1^T(1/z)
/// (DiscreteParaConjugate) and weights in z (DiscreteZouDevasiaWeights): the branch points are the
/// zeros of G_rq(z) = rho R_o(z) + G~_1 Q G_1 (QZ on its Rosenbrock pencil), the poles of
/// G_1,opt, symmetric about the real axis and the unit circle (p, conj(p), 1 / conj(p)). The
/// delay does not move them (|G| = |G_1| on the circle; it adds n_d samples of preview). Lemma 4:
/// rho -> 0: zeros of G_1, G~_1, Q and poles of R_o; rho -> inf: poles of G_1, G~_1, Q and zeros
/// of R_o. Points in z (dimensionless). Throws InputError (options; the assumptions of
/// DesignDiscreteOptimalInverse at rho_min and rho_max; a branch point on the unit circle,
/// | |p| - 1 | <= axis_tol) and NumericalError (QZ).
RootLocus ComputeDiscreteRootLocus(const sim::StateSpace& g, const InverseWeights& weights,
                                   const RootLocusOptions& options = {},
                                   const OptimalInverseOptions& inverse_options = {});

/// Zeros of G_rq(s) = rho R_o + G~ Q G at one rho (the root-locus branch points, QZ as above), unsorted.
sim::ComplexVector OptimalInversePolesAt(const sim::StateSpace& g, const InverseWeights& weights,
                                         double rho);

/// Worst relative distance between two point sets of the same size after the minimum-cost
/// assignment MatchNearest(a, b): max_i |a_i - b[match[i]]| / max(1, |a_i|); 0 for two empty sets,
/// 1e300 when the sizes differ (the sets cannot be the same).
double MatchedRelativeDistance(const sim::ComplexVector& a, const sim::ComplexVector& b);

/// A second algorithm for the poles of G_opt: the QZ branch points at rho (OptimalInversePolesAt)
/// against the eigenvalues `poles` of the minimal realization (DesignOptimalInverse).
struct PoleCrosscheck {
  double worst_relative_distance = 0.0;  ///< MatchedRelativeDistance(poles, QZ points)
  size_t qz_count = 0;                   ///< number of QZ branch points
};

/// The cross-check above for G at rho (as DesignOptimalInverse: SISO or square G, weights of the
/// same size). Throws as OptimalInversePolesAt.
PoleCrosscheck CrosscheckPolesByQz(const sim::StateSpace& g, const InverseWeights& weights, double rho,
                                   const sim::ComplexVector& poles);

/// One finite point of a root locus (Fig. 4).
struct LocusPoint {
  double rho = 0.0;   ///< the weight factor
  int branch = 0;     ///< column of RootLocus::poles
  sim::Complex pole;  ///< rad per time unit of G
};

/// The points of a locus branch by branch (b = 0, 1, ...), in increasing rho within each branch,
/// without the points at infinity (|Re| or |Im| >= kInfinitePole).
std::vector<LocusPoint> FiniteLocusPoints(const RootLocus& locus);

}  // namespace spm::design
