#pragma once
// Frequency response over many frequencies (Hessenberg reduction once), margins and crossovers.
#include <optional>
#include "spm/sim/state_space.h"

namespace spm::sim {

/// G(jw) for a continuous model, or G(e^{jw ts}) e^{-jw ts n_d} for a discrete one, at each
/// angular frequency w (rad per the model's time unit; rad/s for discrete models).
/// A is reduced once to upper Hessenberg form H = Q^T A Q; each frequency then costs one
/// O(n^2) Hessenberg solve (Gaussian elimination with adjacent-row pivoting). Returns one
/// p x m complex matrix per frequency; at a frequency that hits a pole exactly the affected
/// entries are infinite. Throws InputError when a frequency is not finite or sys is invalid.
std::vector<Eigen::MatrixXcd> FrequencyResponse(const StateSpace& sys, const Eigen::VectorXd& omega);

/// SISO convenience: G at each frequency. Throws InputError when not SISO.
Eigen::VectorXcd FrequencyResponseSiso(const StateSpace& sys, const Eigen::VectorXd& omega);

/// Phase of a frequency response, unwrapped along the grid (jumps > 180 deg between neighbours
/// removed), in degrees; starts from the principal value of response[0].
Eigen::VectorXd UnwrappedPhaseDeg(const Eigen::VectorXcd& response);

/// Classical loop margins of a SISO open loop L on a frequency grid (refined by bisection at
/// each crossing on the model itself).
struct Margins {
  std::optional<double> gain_margin_db;           ///< at the first phase crossover (-180 deg)
  std::optional<double> phase_crossover_rad;      ///< frequency of that crossover
  std::optional<double> phase_margin_deg;         ///< at the first gain crossover (|L| = 1)
  std::optional<double> gain_crossover_rad;       ///< frequency of that crossover
};

/// Margins of the SISO open loop `loop` over the grid `omega` (strictly increasing, > 0, >= 2
/// points). Gain crossover: first sign change of log|L| on the grid; phase margin
/// = 180 + phase there, wrapped to (-180, 180]. Phase crossover: first crossing of the unwrapped
/// phase with -180 + 360 k (any k); gain margin = -20 log10 |L| there. Each crossing is
/// bisected on the model (in log frequency, to 1e-15 relative); the grid must resolve the
/// phase (less than 180 deg change between neighbours). Absent crossings stay empty.
/// Throws InputError for non-SISO models or a bad grid.
Margins ComputeMargins(const StateSpace& loop, const Eigen::VectorXd& omega);

/// Frequencies in `omega` (refined by bisection) where the unwrapped phase of the SISO model
/// crosses `phase_deg` (the phase unwrapped along the grid from its principal value in
/// (-180, 180] at omega[0]; no modulo 360). Increasing order. Used for theta_T crossings in the
/// RC study. Same grid requirements and throws as ComputeMargins.
std::vector<double> PhaseCrossings(const StateSpace& sys, const Eigen::VectorXd& omega, double phase_deg);

/// Frequencies in `omega` (refined by bisection in log frequency, to 1e-15 relative) where
/// |G(jw)| / |H(jw)| crosses `level` (> 0), G = sys and H = divisor (H = 1 when null): e.g. the
/// -3 dB bandwidth of G (level |G(0)|/sqrt(2)), or where one weight is 10 times another. Both
/// SISO and of the same time domain. Increasing order; one crossing per grid interval at most
/// (the grid must resolve the magnitude). Throws InputError (non-SISO, bad grid, level <= 0).
std::vector<double> MagnitudeCrossings(const StateSpace& sys, const Eigen::VectorXd& omega, double level,
                                       const StateSpace* divisor = nullptr);

/// Magnitude in decibels, 20 log10 |g_k|, of each value of a frequency response (same size; a zero
/// gives -inf).
Eigen::VectorXd MagnitudeDb(const Eigen::VectorXcd& response);

/// The -3 dB bandwidth of a SISO model: the first frequency of `omega` (refined by bisection as in
/// MagnitudeCrossings) where |G(jw)| = |G(0)| / sqrt(2), rad per the model's time unit (rad/s for a
/// discrete model); empty when |G| does not reach that level on the grid. Preconditions: G(0)
/// finite and nonzero. Throws InputError as MagnitudeCrossings (non-SISO, bad grid, G(0) zero or
/// not finite: level <= 0 or not finite).
std::optional<double> BandwidthRad(const StateSpace& sys, const Eigen::VectorXd& omega);

/// Logarithmically spaced grid of n points from lo to hi (both > 0, lo < hi, n >= 2), endpoints
/// exact. Throws InputError otherwise.
Eigen::VectorXd LogSpace(double lo, double hi, int n);

}  // namespace spm::sim
