#pragma once
// FRF estimation from swept-sine (stepped-sine) time records (Braker & Pao, Sec. II-B).
#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "spm/ident/frf.h"
#include "spm/sim/swept_sine.h"

namespace spm::ident {

/// One sine-excitation experiment: input u and output y sampled every ts_s while u is a sine
/// of freq_hz (plus whatever transient and noise). u and y have equal length.
struct SineRecord {
  double freq_hz = 0.0;     ///< excitation frequency in Hz, 0 < freq_hz < 1 / (2 ts_s)
  double ts_s = 0.0;        ///< sample time in s, > 0
  Eigen::VectorXd u;        ///< input samples
  Eigen::VectorXd y;        ///< output samples
};

/// Options of EstimateFrf.
struct FrfEstimateOptions {
  double settle_time_s = 0.0;   ///< dropped at the start of each record (transient), s, >= 0
  int settle_periods = 0;       ///< at least this many excitation periods dropped too, >= 0
  int max_periods = 0;          ///< use at most this many whole periods after settling; 0 = all that fit
  int num_blocks = 4;           ///< sub-blocks (whole periods each) for the noise figure and coherence, >= 1
  bool fit_offset = true;       ///< fit a constant together with the sine (removes a DC offset exactly)

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("settle_time_s", settle_time_s, "s", "transient dropped at the start of each record, >= 0");
    v("settle_periods", settle_periods, "", "at least this many periods dropped as well, >= 0");
    v("max_periods", max_periods, "", "at most this many whole periods used; 0 = all that fit");
    v("num_blocks", num_blocks, "", "sub-blocks for the noise figure and coherence, >= 1");
    v("fit_offset", fit_offset, "", "fit a constant together with the sine");
  }
};

/// FRF points with their per-point figures.
struct FrfEstimate {
  FrfData frf;                  ///< one point per record (sorted by frequency); coherence from the
                                ///< blocks (|sum U_b^* Y_b|^2 / (sum |U_b|^2 sum |Y_b|^2)) when num_blocks >= 2
  Eigen::VectorXd rel_std;      ///< std of the per-block estimates G_b over |mean G_b| (0 when num_blocks = 1)
  Eigen::VectorXi periods;      ///< whole periods used per point
  Eigen::VectorXi samples;      ///< samples used per point
};

/// First Fourier coefficient X of x[k0 .. k0+n-1] at theta = 2 pi f ts rad/sample, such that
/// x[k0+j] ~ Re(X e^{j theta j}) (+ c when fit_offset). Computed as the exact sums
/// sum x cos, sum x sin over the window (the discrete Fourier integral); when the window spans
/// an integer number of periods exactly this is X = (2/n) sum x[k0+j] e^{-j theta j}; otherwise
/// the 3x3 (2x2 without offset) Gram matrix of cos, sin, 1 over the window removes the leakage
/// of the fraction of a period, so a pure sine is recovered exactly (least-squares sine fit).
/// Preconditions: 0 < theta < pi, n >= 3 (assert).
std::complex<double> FirstFourierCoefficient(const double* x, int n, double theta, bool fit_offset);

/// For each record: drops ceil(max(settle_time_s, settle_periods / f) / ts) samples, takes the
/// largest whole number K of periods that fits (K <= max_periods if set; K rounded down to a
/// multiple of num_blocks), i.e. n = round(K / (f ts)) samples, and forms
/// G = Y / U from the first Fourier coefficients of y and u over those samples; the blocks (K /
/// num_blocks periods each, tiling the window) give G_b, rel_std and the coherence.
/// Cost O(total samples). Returns the points sorted by frequency.
/// Throws InputError naming the record index for: empty list, ts or f not valid, u/y sizes
/// differ, NaN/Inf samples, fewer than num_blocks whole periods after settling, U = 0,
/// duplicate frequencies.
FrfEstimate EstimateFrf(const std::vector<SineRecord>& records, const FrfEstimateOptions& options = {});

/// The records of the simulator (spm::sim::SweptSine, settling already cut off) as SineRecord.
std::vector<SineRecord> ToSineRecords(const std::vector<spm::sim::SweptSineRecord>& records);

/// EstimateFrf(ToSineRecords(records), options).
FrfEstimate EstimateFrf(const std::vector<spm::sim::SweptSineRecord>& records,
                        const FrfEstimateOptions& options = {});

}  // namespace spm::ident
