#pragma once
// Validation of an identified discrete model against FRF data: fit figures, modal and zero
// tables, stability and minimum-phase flags.
#include <complex>
#include <vector>

#include "spm/ident/frf.h"
#include "spm/sim/state_space.h"

namespace spm::ident {

/// Options of CompareFrf / ValidateModel.
struct FitOptions {
  double min_freq_hz = 0.0;           ///< band lower edge, Hz, >= 0
  double max_freq_hz = 0.0;           ///< band upper edge, Hz; 0 = all data
  bool weight_by_coherence = true;    ///< weight each point by its coherence when the data have one

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("min_freq_hz", min_freq_hz, "Hz", "band lower edge");
    v("max_freq_hz", max_freq_hz, "Hz", "band upper edge; 0 = all data");
    v("weight_by_coherence", weight_by_coherence, "", "weight points by coherence when given");
  }
};

/// Fit of a model's FRF to data over a band. With weights w_k (coherence or 1):
/// e_k = 20 log10(|G_model| / |G_data|) dB, rel_k = |G_model - G_data| / |G_data|.
struct FitFigures {
  double rms_mag_error_db = 0.0;      ///< sqrt(sum w e^2 / sum w)
  double max_mag_error_db = 0.0;      ///< max |e_k| over the band (unweighted)
  double max_mag_error_freq_hz = 0.0; ///< where
  double rms_rel_error = 0.0;         ///< sqrt(sum w rel^2 / sum w)
  double rms_phase_error_deg = 0.0;   ///< sqrt(sum w arg(G_model / G_data)^2 / sum w), deg
  int points = 0;                     ///< points in the band
};

/// FitFigures of the model (its input delay included: G(e^{jw ts}) e^{-jw ts n_d}, or any delay
/// states it has) against `data`. Throws InputError (invalid data/options/model, no points in
/// the band, zero data point).
FitFigures CompareFrf(const spm::sim::StateSpace& model, const FrfData& data, const FitOptions& options = {});

/// Band of CompareModelFrf: the grid frequencies f with min_freq_hz <= f <= max_freq_hz count.
struct ModelComparisonOptions {
  double min_freq_hz = 0.0;       ///< band lower edge, Hz, >= 0
  double max_freq_hz = 0.0;       ///< band upper edge, Hz, > min_freq_hz; 0 = no upper edge

  /// Throws InputError("Violated constraint: ...").
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("min_freq_hz", min_freq_hz, "Hz", "band lower edge of the model-versus-reference FRF error, >= 0");
    v("max_freq_hz", max_freq_hz, "Hz", "band upper edge, > min_freq_hz; 0 = up to the highest grid frequency");
  }
};

/// Two models' frequency responses on one grid and their distance over a band.
struct ModelFrfComparison {
  Eigen::VectorXcd model;         ///< G_model at each grid frequency (its delay included)
  Eigen::VectorXcd reference;     ///< G_reference at each grid frequency
  double max_rel_error = 0.0;     ///< max over the band of |G_model - G_reference| / |G_reference|
  int points = 0;                 ///< grid points in the band
};

/// G(e^{j w ts}) of both models at w = 2 pi freq_hz (sim::FrequencyResponseSiso: an input delay
/// or delay states included) and max_k |G_model - G_ref| / |G_ref| over the grid points inside
/// the band of `options` (0 when none is). Sizes: both vectors as long as freq_hz.
/// Throws InputError (options, models not SISO or invalid, non-finite frequency, G_ref = 0 at a
/// point in the band).
ModelFrfComparison CompareModelFrf(const spm::sim::StateSpace& model, const spm::sim::StateSpace& reference,
                                   const Eigen::VectorXd& freq_hz, const ModelComparisonOptions& options = {});

/// A pole of the model seen as a mode: s = log(z) / ts.
struct ModeRow {
  std::complex<double> pole_z;        ///< discrete pole (Im >= 0 for pairs)
  double freq_hz = 0.0;               ///< |s| / (2 pi)
  double damping = 0.0;               ///< -Re(s) / |s|
  double residue_magnitude = 0.0;     ///< |R| of G at the pole (z-domain partial fraction)
  bool is_pair = false;               ///< complex-conjugate pair (listed once)
  bool unstable = false;              ///< |z| >= 1
};

/// A transmission zero, in the z-plane and mapped back like the poles.
struct ZeroRow {
  std::complex<double> zero_z;
  double freq_hz = 0.0;               ///< |log(z)| / (2 pi ts); 0 for z = 0
  double damping = 0.0;               ///< -Re(log z) / |log z|; 1 for z = 0
  bool outside_unit_circle = false;   ///< |z| > 1: non-minimum phase
};

/// Modal table of a discrete SISO model: poles at z = 0 (delay states) are skipped; sorted by
/// frequency. Residues from the eigendecomposition of A (distinct poles).
/// Throws InputError (continuous or not SISO).
std::vector<ModeRow> ModalTable(const spm::sim::StateSpace& model);

/// Zero table from spm::sim::TransmissionZeros, sorted by frequency.
std::vector<ZeroRow> ZeroTable(const spm::sim::StateSpace& model);

/// Everything together.
struct ModelReport {
  FitFigures fit;
  std::vector<ModeRow> modes;
  std::vector<ZeroRow> zeros;
  bool unstable = false;              ///< some pole |z| >= 1
  bool non_minimum_phase = false;     ///< some zero |z| > 1
  double spectral_radius = 0.0;       ///< max |pole|
};

/// CompareFrf + ModalTable + ZeroTable + flags.
ModelReport ValidateModel(const spm::sim::StateSpace& model, const FrfData& data, const FitOptions& options = {});

}  // namespace spm::ident
