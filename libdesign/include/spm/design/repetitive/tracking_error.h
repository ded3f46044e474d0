#pragma once
// Tracking-error measures of Aridogan, Shan & Leang (ASME JDSMC 2009): e_max (eq. (16)) and
// e_rms (eq. (17)) over the last periods or a window, and the error per cycle (convergence).
#include <vector>

#include <Eigen/Dense>

namespace spm::design {

/// Steady-state tracking errors over a window of whole periods (section 5):
///   e_max (eq. (16)) = max|y - r| / (max y - min y) * 100 %,
///   e_rms (eq. (17)) = sqrt(mean (y - r)^2) / (max y - min y) * 100 %,
/// the integral of (17) taken as the mean over the window's samples (exact for a trigonometric
/// polynomial sampled over whole periods; the rectangle rule of the sampled data).
struct TrackingErrors {
  double e_max_pct = 0.0;   ///< eq. (16), % of the range of y over the window
  double e_rms_pct = 0.0;   ///< eq. (17), % of the range of y over the window
  double range = 0.0;       ///< max y - min y over the window (the unit of y)
  double max_abs_error = 0.0;  ///< max |y - r| (unit of y)
  double rms_error = 0.0;      ///< sqrt(mean (y - r)^2) (unit of y)
};

/// Errors over the last `periods` periods of N samples (the paper: the last two).
/// Preconditions: y, r of equal length >= periods N, N >= 1, periods >= 1. A window with
/// max y = min y gives infinite percentages. Throws InputError otherwise.
TrackingErrors LastPeriodsErrors(const Eigen::VectorXd& y, const Eigen::VectorXd& r, int samples_per_period,
                                 int periods = 2);

/// Errors over samples [begin, begin + length). Throws InputError for an empty or out-of-range window
/// or unequal lengths.
TrackingErrors WindowErrors(const Eigen::VectorXd& y, const Eigen::VectorXd& r, int begin, int length);

/// Error per cycle for convergence: entry c is WindowErrors over period c (samples [c N, (c+1) N)),
/// c = 0..floor(len/N)-1; rows (e_max_pct, e_rms_pct, max_abs_error, rms_error). Each cycle is
/// normalized by the range of y in that cycle (eq. (16)/(17) applied per cycle); use the absolute
/// columns when the early cycles' range is not representative. Throws InputError as WindowErrors.
Eigen::MatrixXd ErrorPerCycle(const Eigen::VectorXd& y, const Eigen::VectorXd& r, int samples_per_period);

/// The largest error of each cycle (column max_abs_error of ErrorPerCycle) in % of a fixed
/// reference range instead of the cycle's own output range: 100 max_abs_error scale / range, e.g.
/// range = 2 A for a triangle of amplitude A and scale the sensor gain (um/V) when the errors are
/// in sensor volts. Throws InputError when per_cycle has fewer than 3 columns.
std::vector<double> CycleMaxErrorPctOfRange(const Eigen::MatrixXd& per_cycle, double scale, double range);

/// The reduction of an error by a controller change, as section 5 states it:
/// 100 (before - after) / before (%); negative when the error grew. before = 0 gives +-inf or NaN.
/// Throws nothing.
double ErrorReductionPct(double before, double after);

}  // namespace spm::design
