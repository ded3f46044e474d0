#pragma once
// Scan references of Aridogan, Shan & Leang (ASME JDSMC 2009): triangle scan references and the
// two-pole zero-phase prefilter of section 4.5. The error measures are in tracking_error.h.
#include <Eigen/Dense>

namespace spm::design {

/// Triangle scan reference r[k] = offset + amplitude tri(k T_s f), k = 0..n-1, with
/// tri(phi) = 4 phi (phi < 1/4), 2 - 4 phi (phi < 3/4), 4 phi - 4 (phi < 1) on the fractional
/// part phi of k T_s f: starts at offset rising, peaks +amplitude at T_p/4, -amplitude at 3 T_p/4
/// (the x motion of Fig. 1(b), starting at x = 0 as in the paper's Fig. 14). amplitude in the
/// study's length unit (um). Phase computed as (k mod N)/N when N = 1/(f T_s) is a whole number,
/// so every period is bit-identical. Throws InputError (scan_rate_hz, sample_time_s <= 0 or not
/// finite, num_samples < 0, amplitude/offset not finite).
Eigen::VectorXd TriangleReference(double amplitude, double scan_rate_hz, double sample_time_s, int num_samples,
                                  double offset = 0.0);

/// A second-order section y[k] = b0 x[k] + b1 x[k-1] + b2 x[k-2] - a1 y[k-1] - a2 y[k-2].
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;
};

/// Two-pole Butterworth low-pass (MATLAB butter(2, f_c / (f_s/2))): the analog prototype
/// w_a^2 / (s^2 + sqrt(2) w_a s + w_a^2) with prewarped w_a = (2/T_s) tan(pi f_c T_s), mapped by the
/// bilinear transform, so |H(e^{j 2 pi f_c T_s})| = 1/sqrt(2) exactly and H(1) = 1.
/// With K = tan(pi f_c T_s): b0 = K^2 / den, b1 = 2 b0, b2 = b0, a1 = 2 (K^2 - 1) / den,
/// a2 = (1 - sqrt(2) K + K^2) / den, den = 1 + sqrt(2) K + K^2.
/// Throws InputError unless 0 < cutoff_hz < 1 / (2 sample_time_s).
Biquad ButterworthLowpass2(double cutoff_hz, double sample_time_s);

/// H(e^{j omega T_s}) of a biquad at each omega (rad/s).
Eigen::VectorXcd BiquadResponse(const Biquad& f, double sample_time_s, const Eigen::VectorXd& omega_rad_per_s);

/// Causal filtering of x by the biquad from zero state (direct form II transposed).
Eigen::VectorXd FilterForward(const Biquad& f, const Eigen::VectorXd& x);

/// Zero-phase forward-backward filtering (MATLAB filtfilt): the biquad is run forward, the
/// result reversed, run again and reversed, so the overall response is |H(e^{jw})|^2 with zero
/// phase (4 poles in total, -6 dB at the biquad's cutoff: "two-pole" refers to the biquad of each
/// pass, the paper's "two-pole zero-phase-shift filter with a cutoff of 250 Hz"). Edge handling:
/// periodic = true (for a periodic record of whole periods, the reference of a scan) extends
/// the record circularly by `pad` samples on each side, which makes the result the exact
/// periodic zero-phase filtering up to the decay of the filter's transient over `pad` samples;
/// periodic = false extends it by odd reflection about the end samples (2 x[0] - x[pad..1], as
/// filtfilt) with the same pad length. pad < 0 chooses the length over which the filter's
/// transient decays below 1e-16: 1.5 ln(1e-16) / ln(rho), rho = largest pole modulus of the
/// biquad (about 500 samples for 250 Hz at 10 kHz), capped at n - 1 when periodic = false; for
/// periodic = true pad may exceed n (the record is repeated).
/// Throws InputError (empty x, non-finite samples, unstable biquad, pad >= n when not periodic).
Eigen::VectorXd ZeroPhaseFilter(const Biquad& f, const Eigen::VectorXd& x, bool periodic, int pad = -1);

/// The scan reference of section 4.5: TriangleReference(amplitude, scan_rate_hz, offset) over `periods`
/// whole periods of N = SamplesPerPeriod samples, then ZeroPhaseFilter(periodic = true) with
/// ButterworthLowpass2(prefilter_cutoff_hz) ("two-pole zero-phase-shift filter"); no prefilter
/// when prefilter_cutoff_hz <= 0. Size periods N. Throws InputError (N not whole, periods < 1,
/// cutoff at or above Nyquist).
Eigen::VectorXd PrefilteredTriangle(double amplitude, double scan_rate_hz, double sample_time_s, int periods,
                                    double prefilter_cutoff_hz, double offset = 0.0);

}  // namespace spm::design
