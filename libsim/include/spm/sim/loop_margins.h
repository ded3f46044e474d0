#pragma once
// Gain, phase and delay margins and the peak of the sensitivity of a SISO open loop, given as a
// model or as frequency-response points (e.g. a measured plant FRF times the controller's response
// at the measured frequencies), with the worst crossing taken where there are several.
#include <Eigen/Dense>
#include <functional>
#include <optional>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// Margins of an open loop L (negative unit feedback, S = 1 / (1 + L)).
struct LoopMargins {
  /// min over the phase crossovers (unwrapped arg L = -180 + 360 k, any k) of -20 log10 |L| (dB);
  /// empty without a phase crossover on the grid.
  std::optional<double> gain_margin_db;
  std::optional<double> phase_crossover_hz;  ///< where that minimum is (Hz)
  /// min over the gain crossovers (|L| = 1) of 180 + arg L wrapped to (-180, 180] (deg); empty
  /// without a gain crossover.
  std::optional<double> phase_margin_deg;
  std::optional<double> gain_crossover_hz;   ///< where that minimum is (Hz)
  /// min over the gain crossovers f_i of PM_i (rad) / (2 pi f_i) (s): the smallest extra loop
  /// delay that brings a crossing to -180 deg; 0 when some PM_i <= 0; empty without a crossover.
  std::optional<double> delay_margin_s;
  double peak_sensitivity_db = 0.0;  ///< max over the points of 20 log10 |1 / (1 + L)| (dB)
  double peak_sensitivity_hz = 0.0;  ///< where it is (Hz)
  int gain_crossovers = 0;           ///< number of |L| = 1 crossings found
  int phase_crossovers = 0;          ///< number of -180 + 360 k crossings found
  int excluded_points = 0;           ///< model grid points left out (L zero or not finite there)
};

/// Margins from points (f_i, L_i), f strictly increasing, > 0, finite, >= 2 points, L finite.
/// A crossing between two neighbours is located by linear interpolation in log f of log |L| (gain
/// crossover) or of the phase unwrapped along the points (phase crossover; UnwrappedPhaseDeg); the
/// phase at a gain crossover is interpolated the same way. The points must resolve the phase (less
/// than 180 deg between neighbours). The peak of |S| is the largest over the points.
/// Throws InputError (sizes, frequencies, non-finite values).
LoopMargins LoopMarginsFromPoints(const Eigen::VectorXd& freq_hz, const Eigen::VectorXcd& loop);

/// Margins of a SISO open-loop model on the grid freq_hz (as LoopMarginsFromPoints; for a discrete
/// model at most its Nyquist), each crossing then refined by bisection on the model itself (in
/// log f, to 1e-12 relative); the peak of |S| is the largest on the grid (not refined). Grid
/// points where the model's L is zero or not finite (a zero or pole of L on the unit circle or
/// the axis, e.g. a repetitive controller's internal model) carry no crossing information and
/// are left out (LoopMargins::excluded_points counts them); at least 2 must remain.
/// Throws InputError (non-SISO, invalid model, bad grid).
LoopMargins LoopMarginsOfModel(const StateSpace& loop, const Eigen::VectorXd& freq_hz);

/// A SISO open loop given by its frequency response: L at the frequencies freq_hz (Hz), one
/// complex value per frequency (e.g. a product of closed forms and model responses).
using LoopResponse = std::function<Eigen::VectorXcd(const Eigen::VectorXd& freq_hz)>;

/// LoopMarginsOfModel for a loop given by its response function instead of a realization: the
/// same grid, exclusion of unusable points and refinement of each crossing (the refinement calls
/// `loop` once per round on all brackets' sub-points). LoopMarginsOfModel(G, f) is this with
/// loop(f) = FrequencyResponseSiso(G, 2 pi f), bit for bit. Lets a loop whose realization is
/// large but whose response has a closed form (a repetitive controller's z^-N: N states, one
/// complex exponential) be analysed at O(1) cost per frequency.
/// Throws InputError (empty function, a response of another size than freq_hz, bad grid).
LoopMargins LoopMarginsOfResponse(const LoopResponse& loop, const Eigen::VectorXd& freq_hz);

/// LoopMarginsOfModel of the series loop L = G_2 G_1 (controller G_1, plant G_2; both SISO, both
/// continuous or both discrete at one sample time) from the product of the two responses,
/// FrequencyResponseSiso(G_2) FrequencyResponseSiso(G_1), without forming Series(G_1, G_2): the
/// same margins in exact arithmetic, and right where the series realization is badly scaled (a
/// ZPK plant with |C| ~ 1e18 and |B| ~ 0.04 gave a wrong resolvent in its Hessenberg solve).
/// Throws InputError (non-SISO, invalid models, mismatched sample times, bad grid).
LoopMargins LoopMarginsOfSeries(const StateSpace& g1, const StateSpace& g2, const Eigen::VectorXd& freq_hz);

/// Whether the margins say the loop is unsafe: a phase or gain margin <= 0 or a peak of |S| above
/// peak_sensitivity_limit_db (e.g. 6 dB, |S| = 2). A stable loop's margins on the model and this
/// flag on measured points disagreeing is what a stage reports.
bool MarginsViolated(const LoopMargins& margins, double peak_sensitivity_limit_db);

/// Net turns of 1 + L_i about the origin along the points (counterclockwise positive): the sum
/// of arg((1 + L_{i+1}) / (1 + L_i)) / (2 pi), each in (-1/2, 1/2]. For two curves over the same
/// band that meet at its ends (a model and the measurement it approximates), a difference of a
/// whole turn is one more or fewer encirclement of -1: by the Nyquist criterion their closed
/// loops have different numbers of unstable poles. The points must resolve arg (1 + L) (less
/// than half a turn between neighbours; not checked). Throws InputError (fewer than 2 points, a
/// point at L = -1 or not finite).
double WindingAboutMinusOne(const Eigen::VectorXcd& loop);

}  // namespace spm::sim
