#pragma once
// The z scan of a height image (issue 15 part 7): the z piezo, in a discrete feedback loop,
// follows the height profile line by line while the fast axis runs a triangle, trace and retrace
// in one line period; the image recorded is what the z piezo did, read back at the pixels.
//
// Geometry of line l (0-based, rows of the image), with N samples per line period and
// cols pixels per line: sample m = 0..N-1 of the line is at phase s = m / N, the tip at pixel
// coordinate u(s) = 2 s (cols - 1) for s <= 1/2 (trace, left to right) and
// u(s) = (2 - 2 s)(cols - 1) after (retrace); the reference is the line's heights linearly
// interpolated at u. Line l + 1 starts where line l ends (u = 0): the slow axis steps between
// the last sample of a line and the first of the next. Trace pixel j is read at phase
// s = j / (2 (cols - 1)), retrace pixel j at s = 1 - j / (2 (cols - 1)) (the retrace of the last
// line ends at sample rows N, one sample past the last line), the recorded height being the z
// output linearly interpolated in time between the two samples around it.
//
// Units: the image's (height in % of its peak-to-valley in the stage); a linear loop without
// limits makes the error in % independent of any height scale.
#include <Eigen/Dense>
#include <functional>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// Samples per line period N = 1 / (line_rate_hz T_s). A period that is not a whole number of
/// samples (to 1e-6 relative) is bad input, not rounded: the trace and retrace would drift
/// against the sample grid from line to line. Throws InputError for line_rate_hz or
/// sample_time_s not > 0 and finite, a non-whole N ("line period not a whole number of
/// samples") or N < 4.
int LinePeriodSamples(double line_rate_hz, double sample_time_s);

/// The two-degree-of-freedom law u = K [r; y] (discrete, 2 inputs, 1 output) closed around the
/// SISO plant y = G u (its input delay included): the SISO loop r -> y. Built as
/// Feedback(Series(K, G), [0; 1], positive) with the first input kept. Throws InputError for
/// sizes other than these, sample times that differ, or an algebraic loop (D_K,y D_G = 1).
StateSpace TrackingLoop(const StateSpace& plant, const StateSpace& law);

/// The law of an error-driven controller u = C (r - y) (C SISO, discrete) as K = C [1, -1].
/// Throws InputError for a non-SISO or continuous C.
StateSpace ErrorFeedbackLaw(const StateSpace& controller);

/// max |eig(A)| of a square matrix (0 for an empty one).
double SpectralRadius(const Eigen::MatrixXd& A);

/// The reference of line l over its N samples and one more, N + 1 values: sample m < N at
/// phase m / N (geometry above), sample N the end of line l's retrace (u = 0 of line l; the
/// slow axis steps right after it: the state at sample N starts line l + 1). height: rows x cols, cols >= 2.
/// Throws InputError for fewer than 2 columns, l outside the rows or N < 4.
Eigen::VectorXd ZScanLineReference(const Eigen::MatrixXd& height, int line, int samples_per_line);

/// One line of the trace and retrace images.
struct ZScanLine {
  Eigen::RowVectorXd trace;    ///< cols pixels
  Eigen::RowVectorXd retrace;  ///< cols pixels (pixel j at column j, as trace)
};

/// Line l's trace and retrace pixels read from its sampled output y (N + 1 samples, as
/// ZScanLineReference) at the phases of the geometry above, by linear interpolation in time.
/// Throws InputError when y has not N + 1 samples or cols < 2.
ZScanLine ReadZScanLine(const Eigen::VectorXd& y, int cols, int samples_per_line);

/// Trace and retrace images, rows x cols each.
struct ZScanImages {
  Eigen::MatrixXd trace;
  Eigen::MatrixXd retrace;
};

/// One simulated z scan.
struct ZScanResult {
  int samples_per_line = 0;
  double spectral_radius = 0.0;  ///< of the loop's A (the loop is stable when < 1)
  bool stable = false;
  ZScanImages recorded;          ///< empty when not stable (not simulated)
  ZScanImages error;             ///< recorded - height; empty when not stable
  double e_rms = 0.0;            ///< sqrt(mean e^2) over both passes' valid pixels; NaN when not stable
  double e_max = 0.0;            ///< max |e| over them; NaN when not stable
};

/// Simulates the scan of `height` (rows x cols) by the SISO discrete loop r -> y (TrackingLoop;
/// its own input delay, if any, appended as states): line by line, r = ZScanLineReference, y by
/// Lsim's recursion over the line's N + 1 samples (the same arithmetic, without storing the
/// state trajectory), the next line started from the state at sample N (so
/// the scan is one continuous run); the first line started in the steady state of the constant
/// r(0), x0 = (I - A)^{-1} B r(0) (at rest on the first pixel); images = ReadZScanLine, error = recorded - height, statistics over the pixels where
/// `missing` (rows x cols) is 0 (a filled pixel is no measurement). A loop with spectral radius
/// >= 1 is not simulated (stable false, statistics NaN). Throws InputError for a non-SISO or
/// continuous loop, mismatched sizes, no valid pixel, and the errors of ZScanLineReference.
ZScanResult SimulateZScan(const StateSpace& loop, const Eigen::MatrixXd& height, const Eigen::MatrixXi& missing,
                          int samples_per_line);

/// One line of a loop that is not a plain LTI r -> y (repetitive control, feedforward from the
/// previous line): y over the line's N + 1 samples from its reference r (ZScanLineReference of
/// `line`), called for line = 0, 1, ..., rows - 1 in this order, the loop's state carried from
/// one call to the next (sample N of line l is sample 0 of line l + 1, as in SimulateZScan).
using ZScanLineSimulator = std::function<Eigen::VectorXd(int line, const Eigen::VectorXd& r)>;

/// The scan of SimulateZScan by a line simulator: images (ReadZScanLine of each line's y),
/// error = recorded - height and the statistics over the valid pixels. The loop is taken as
/// stable (the caller decides; spectral_radius is echoed). Throws InputError for mismatched
/// sizes, no valid pixel, fewer than 2 columns, N < 4 or a line output of the wrong size.
ZScanResult ScanWithLineSimulator(const ZScanLineSimulator& simulate_line, const Eigen::MatrixXd& height,
                                  const Eigen::MatrixXi& missing, int samples_per_line, double spectral_radius);

/// The feedforward of line l (N + 1 samples added to the plant input), called once per line in
/// order before the line is simulated.
using ZScanFeedforward = std::function<Eigen::VectorXd(int line)>;

/// SimulateZScan for a loop with inputs [r; u_ff] (TrackingLoopWithFeedforward): line by line
/// Lsim over [r, u_ff] of the line, the state carried; the first line started in the steady
/// state of the constant inputs [r(0); u_ff(0)] of line 0. Not simulated when the spectral
/// radius is >= 1. Throws InputError for a loop that is not discrete with 2 inputs and 1 output,
/// a feedforward of the wrong size, and the errors of SimulateZScan.
ZScanResult SimulateZScanWithFeedforward(const StateSpace& loop, const Eigen::MatrixXd& height,
                                         const Eigen::MatrixXi& missing, int samples_per_line,
                                         const ZScanFeedforward& feedforward);

/// The loop of TrackingLoop with the feedforward u_ff added to the law's output:
/// u = K [r; y] + u_ff, inputs [r; u_ff], output y. Throws as TrackingLoop.
StateSpace TrackingLoopWithFeedforward(const StateSpace& plant, const StateSpace& law);

}  // namespace spm::sim
