#pragma once
// Eigensystem realization algorithm (Juang & Pappa 1985) from FRF data or Markov parameters,
// with the delay states of Braker & Pao eqs. (2)-(7) appended.
#include <array>
#include <Eigen/Dense>
#include <string>

#include "spm/sim/enum_names.h"
#include "spm/ident/frf.h"
#include "spm/sim/state_space.h"

namespace spm::ident {

/// Automatic ERA order choice (EraOptions::order_criterion).
enum class EraOrderCriterion { kGap, kEnergy };
/// The TOML spelling of each EraOrderCriterion (results.json and messages use the same).
constexpr std::array<EnumName<EraOrderCriterion>, 2> EnumNames(EraOrderCriterion) {
  return {{{EraOrderCriterion::kGap, "gap"}, {EraOrderCriterion::kEnergy, "energy"}}};
}

/// Interpolation of the FRF onto the FFT grid (EraOptions::interpolation).
enum class FrfInterpolation { kMagPhase, kReIm };
/// The TOML spelling of each FrfInterpolation (results.json and messages use the same).
constexpr std::array<EnumName<FrfInterpolation>, 2> EnumNames(FrfInterpolation) {
  return {{{FrfInterpolation::kMagPhase, "mag_phase"}, {FrfInterpolation::kReIm, "re_im"}}};
}

/// The FRF above the highest measured frequency (EraOptions::beyond_data).
enum class FrfBeyondData { kZero, kHoldRolloff };
/// The TOML spelling of each FrfBeyondData (results.json and messages use the same).
constexpr std::array<EnumName<FrfBeyondData>, 2> EnumNames(FrfBeyondData) {
  return {{{FrfBeyondData::kZero, "zero"}, {FrfBeyondData::kHoldRolloff, "hold_rolloff"}}};
}

/// The SVD of the Hankel matrix H(0) (EraOptions::svd).
enum class EraSvd { kAuto, kFull, kPartial };
/// The TOML spelling of each EraSvd (results.json and messages use the same).
constexpr std::array<EnumName<EraSvd>, 3> EnumNames(EraSvd) {
  return {{{EraSvd::kAuto, "auto"}, {EraSvd::kFull, "full"}, {EraSvd::kPartial, "partial"}}};
}

/// "auto" takes the partial SVD from this min(rows, cols) up (below it the full BDCSVD costs
/// < 10 ms and every singular value is written).
inline constexpr int kPartialSvdMinSize = 400;

/// Options of MarkovFromFrf, EraFromMarkov and EraFromFrf.
struct EraOptions {
  int hankel_rows = 100;            ///< block rows r of the Hankel matrix, >= 1
  int hankel_cols = 100;            ///< block columns c, >= 1; needs r + c + 1 Markov parameters
  int order = 0;                    ///< model order n_s (states of G_1); 0 = chosen by order_criterion
  EraOrderCriterion order_criterion = EraOrderCriterion::kGap;  ///< "gap": largest sigma_i / sigma_{i+1} for i <= min(max_order, rank)
                                        ///< (the gap to the first singular value below rank_tol included);
                                        ///< "energy": smallest n with sum_{i<=n} sigma_i >= energy_fraction * sum sigma_i
  double energy_fraction = 0.99;    ///< for "energy", (0, 1]
  int max_order = 40;               ///< upper bound of the automatic choice, >= 1
  double rank_tol = 1e-12;          ///< numerical rank: sigma_i > rank_tol * sigma_1, (0, 1)
  bool estimate_feedthrough = false;  ///< D = h_0 (true) or D = 0 as in Braker & Pao's G_1 = {A, B, C, 0}
  int fft_length = 0;               ///< N of the inverse FFT (even, >= 2 (r + c + 1)); 0 = smallest power of
                                    ///< two >= max(4096, 2 (r + c + 1))
  FrfInterpolation interpolation = FrfInterpolation::kMagPhase;  ///< onto k / (N ts): "mag_phase" (log |G| and unwrapped phase
                                            ///< linear in f) or "re_im" (real and imaginary part linear in f)
  FrfBeyondData beyond_data = FrfBeyondData::kHoldRolloff;  ///< above the highest measured frequency up to Nyquist: "zero", or
                                             ///< "hold_rolloff" (log-log magnitude slope of the top octave of
                                             ///< data continued, phase held); below the lowest: value held
  EraSvd svd = EraSvd::kAuto;       ///< "full": all singular values (Eigen::BDCSVD); "partial": the leading
                                    ///< order + 1 (given order) or max_order + 1 (gap) by Lanczos
                                    ///< bidiagonalization (PartialHankelSvd), not with "energy" (it needs them
                                    ///< all); "auto": partial where allowed and min(rows, cols) >= kPartialSvdMinSize
  double partial_svd_tol = 1e-12;   ///< partial SVD: residual |(H v - s u, H^T u - s v)| <= tol sigma_1, (0, 1e-6]

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("hankel_rows", hankel_rows, "", "block rows of the Hankel matrix, >= 1");
    v("hankel_cols", hankel_cols, "", "block columns of the Hankel matrix, >= 1");
    v("order", order, "", "model order n_s; 0 = chosen by order_criterion");
    v("order_criterion", order_criterion, "", "\"gap\" (largest sigma_i/sigma_i+1) or \"energy\"");
    v("energy_fraction", energy_fraction, "", "for \"energy\": fraction of the sum of Hankel singular values, (0, 1]");
    v("max_order", max_order, "", "upper bound of the automatic order, >= 1");
    v("rank_tol", rank_tol, "", "numerical rank: sigma_i > rank_tol * sigma_1");
    v("estimate_feedthrough", estimate_feedthrough, "", "D = h_0 instead of D = 0");
    v("fft_length", fft_length, "", "inverse-FFT length N (even); 0 = automatic");
    v("interpolation", interpolation, "", "\"mag_phase\" or \"re_im\"");
    v("beyond_data", beyond_data, "", "\"zero\" or \"hold_rolloff\" above the highest frequency");
    v("svd", svd, "", "\"auto\", \"full\" or \"partial\" (Lanczos, leading singular values only)");
    v("partial_svd_tol", partial_svd_tol, "", "partial SVD residual bound, relative to sigma_1");
  }
};

/// How the singular values of H(0) were computed.
struct EraSvdReport {
  EraSvd method = EraSvd::kFull;    ///< the one used: kFull or kPartial
  int lanczos_steps = 0;            ///< partial: Krylov dimension reached
  double max_residual_rel = 0.0;    ///< partial: max explicit residual / sigma_1 (PartialSvdResult)
  std::string note;                 ///< "" or why the partial SVD fell back to the full one
};

/// Result of ERA.
struct EraResult {
  spm::sim::StateSpace g1;          ///< G_1 = {A, B, C, D}, delay-free (input_delay_samples = 0), balanced
  spm::sim::StateSpace g2;          ///< G_2 = {Phi, Gamma, H, D}: G_1 with n_d delay states appended (eqs. (2)-(6))
  Eigen::VectorXd hankel_singular_values;  ///< the computed singular values of H(0), descending: all of
                                           ///< them (full SVD) or the leading ones (partial, svd.method)
  int order = 0;                    ///< n_s used
  std::string order_reason;         ///< "given", "gap at i (ratio x)", "energy fraction x"
  int numerical_rank = 0;           ///< count of computed sigma_i > rank_tol * sigma_1 (partial SVD: a lower
                                    ///< bound when all computed ones pass)
  EraSvdReport svd;                 ///< the SVD used
  Eigen::VectorXd markov;           ///< Markov parameters h_0, h_1, ... used
  int delay_samples = 0;            ///< n_d appended in g2
};

/// Impulse response (Markov parameters) h_0 .. h_{N-1} of the delay-free FRF: the data are
/// interpolated (options.interpolation) onto f_k = k / (N ts), k = 0 .. N/2, extended per
/// options.beyond_data, and transformed by the inverse real FFT (FFTW c2r),
/// h_n = (1/N) sum_k G_k e^{j 2 pi k n / N} (Hermitian extension). N from options.fft_length.
/// Preconditions: data valid, ts_s > 0, data below Nyquist (f <= 1 / (2 ts)).
/// Throws InputError (options, data, ts, frequency above Nyquist).
Eigen::VectorXd MarkovFromFrf(const FrfData& data, double ts_s, const EraOptions& options);

/// ERA from Markov parameters h_0, h_1, ...: H(0)_{ij} = h_{1+i+j}, H(1)_{ij} = h_{2+i+j}
/// (r x c), H(0) = U S V^T (Eigen::BDCSVD, or the leading triplets by PartialHankelSvd per
/// options.svd, falling back to BDCSVD, noted in svd.note, when it does not converge), order n by
/// options, then the balanced realization
/// A = S1^-1/2 U1^T H(1) V1 S1^-1/2, B = S1^1/2 V1^T e_1, C = e_1^T U1 S1^1/2, D = h_0 or 0,
/// and G_2 = AppendDelayStates(G_1 z^-delay_samples).
/// Throws InputError: options invalid, fewer than r + c + 1 Markov parameters (Hankel too big),
/// non-finite h, order above the numerical rank, ts_s <= 0, delay_samples < 0.
EraResult EraFromMarkov(const Eigen::VectorXd& markov, double ts_s, int delay_samples,
                        const EraOptions& options);

/// EraFromMarkov(MarkovFromFrf(delay_free, ts_s, options), ...): `delay_free` is the FRF with
/// the delay already removed (RemoveDelay / HandleDelay), delay_samples the n_d that was removed.
EraResult EraFromFrf(const FrfData& delay_free, double ts_s, int delay_samples, const EraOptions& options);

}  // namespace spm::ident
