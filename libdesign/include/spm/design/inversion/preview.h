#pragma once
// Preview-based optimal inverse (Zou & Devasia Section II-C, Lemmas 6-7, Remark 12, eq. (30)):
// bounded inverse input (19) in the time domain, finite-preview input (20)-(21), preview-time
// analysis and preview sweeps, and an independent frequency-domain path (FFT of the periodic y_d
// times G_opt(jw)) to check them. Time unit ms, s in rad/ms, SISO per axis (as in the paper).
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/optimal_inverse_split.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// The default preview grid: 60 log-spaced values from 0.05 ms to 10 ms.
std::vector<double> DefaultPreviewTimesMs();

/// Options of the preview analysis and sweep (section "preview").
struct PreviewOptions {
  std::vector<double> tp_ms = DefaultPreviewTimesMs();  ///< preview times T_p of the sweep (ms); >= 0
  double epsilon = 0.01;          ///< output-error bound eps of Lemma 7 (angstrom, the unit of y); > 0
  double rule_factor = 4.0;       ///< Remark 12: T_p = rule_factor / Re(dominant unstable pole); > 0
  /// Condition 1 / Remark 11: alpha = alpha_fraction * L_min, beta = beta_fraction * min|Re eig(A)|.
  double alpha_fraction = 0.5;    ///< (0, 1)
  double beta_fraction = 0.5;     ///< (0, 1)
  /// sup_t ||e^{Mt}|| e^{rate t} is taken on t = 0, dt, ... up to bound_horizon / (gap) with
  /// dt = bound_step / max(1, spectral radius of M) (gap = decay margin of the product), and the
  /// tail beyond bounded by kappa_2(V) e^{-bound_horizon} (V the eigenvectors of M).
  double bound_horizon = 10.0;    ///< > 0
  double bound_step = 0.05;       ///< rad: time step times spectral radius; (0, 1]

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("tp_ms", tp_ms, "ms", "preview times of the sweep (array); each >= 0");
    v("epsilon", epsilon, "angstrom", "output-tracking error bound eps of Lemma 7, eq. (24); > 0");
    v("rule_factor", rule_factor, "", "Remark 12 rule of thumb: T_p = factor / Re(dominant pole)");
    v("alpha_fraction", alpha_fraction, "", "alpha = fraction * L_min (Remark 11); (0, 1)");
    v("beta_fraction", beta_fraction, "", "beta = fraction * min |Re eig(A)| (Remark 11); (0, 1)");
    v("bound_horizon", bound_horizon, "", "time horizon of the sup for K_1, K_2, in units of 1/gap");
    v("bound_step", bound_step, "rad", "time step of the sup grid times the spectral radius");
  }
};

/// One unstable pole of G_opt (eigenvalue of A_u) and its modal weight.
struct UnstableMode {
  sim::Complex pole;              ///< lambda_i (rad/ms); for a pair the one with Im >= 0
  double input_residue = 0.0;     ///< |C_u v_i| |w_i^T B_u| (A_u v_i = lambda_i v_i, w_i^T v_j = delta_ij)
  double output_residue = 0.0;    ///< |G(lambda_i)| |C_u v_i| |w_i^T B_u|: residue of G G_u at lambda_i
  double relative_weight = 0.0;   ///< output_residue / max over the modes
  double tp_rule_ms = 0.0;        ///< rule_factor / Re(lambda_i)
  /// Preview needed for this mode's truncation error to fall to e^{-rule_factor} of the largest
  /// mode's weight: max(0, rule_factor + ln(relative_weight)) / Re(lambda_i).
  double tp_needed_ms = 0.0;
};

/// Preview-time analysis of one axis (results: per axis).
struct PreviewAnalysis {
  sim::ComplexVector poles_rad_per_ms;            ///< poles of G_opt
  sim::ComplexVector unstable_poles_rad_per_ms;   ///< eigenvalues of A_u
  double l_min_rad_per_ms = 0.0;                  ///< L_min = inf Re eig(A_u) (Fig. 1)
  double tp_rule_lmin_ms = 0.0;                   ///< rule_factor / L_min (Remark 12 with the nearest pole)
  std::vector<UnstableMode> modes;                ///< one per real pole or conjugate pair, by Re
  sim::Complex dominant_unstable_pole_rad_per_ms; ///< the mode with the largest tp_needed_ms
  double tp_rule_dominant_ms = 0.0;               ///< rule_factor / Re(dominant)
  std::string dominance_reasoning;                ///< why that pole (Section IV-B argument)
  // Lemma 7, eq. (24).
  double alpha = 0.0, beta = 0.0;                 ///< rad/ms
  double K1 = 0.0, K2 = 0.0, K_y = 0.0, K_bar = 0.0;
  double epsilon = 0.0;                           ///< angstrom
  double tp_bound_ms = 0.0;                       ///< T_p*(eps) = ln(K_bar / (alpha beta eps)) / alpha, >= 0
};

/// sup_{t >= 0} ||e^{M t}||_2 e^{rate t} for M Hurwitz with rate < min |Re eig(M)| (see
/// PreviewOptions for the grid and the tail bound). Throws InputError when rate is too large.
double ExponentialBoundConstant(const Eigen::MatrixXd& M, double rate, double horizon = 10.0,
                                double step = 0.05);

/// Preview analysis (Section II-C, IV-B): L_min, rule of thumb, modal weights and the dominant
/// unstable pole, Lemma 7 bound with K_1 (e^{At}, A of g), K_2 (e^{-A_u t}), K_y = sup|y_d|.
/// g: the plant (SISO, stable), g_opt_poles: poles of G_opt, split: of G_opt.
/// Throws InputError (options, g unstable).
PreviewAnalysis AnalyzePreview(const sim::StateSpace& g, const sim::ComplexVector& g_opt_poles,
                               const StableUnstableSplit& split, double k_y, const PreviewOptions& options);

/// E_i(T_p), E_o(T_p) of eq. (30) at one preview time.
struct PreviewSweepPoint {
  double tp_ms = 0.0;  ///< the preview time used (rounded to a multiple of the sample time)
  double e_i = 0.0;    ///< ||u_opt - u~||_inf / ||u_opt||_inf
  double e_o = 0.0;    ///< ||y_opt - y~||_inf / ||y_opt||_inf
};

/// Time-domain optimal inverse of one axis and its finite-preview versions (state: the bounded
/// solutions computed once).
///  - u_opt (19): u_s by ForwardStates on (A_s, B_s) (forward in time), u_u = -C_u z with
///    z(t) = int_t^inf e^{-A_u (tau - t)} B_u y_d dtau by BackwardStates (backward in time), both exact
///    for the piecewise-linear y_d (first-order hold).
///  - u~ (20)-(21): z~(t) = z(t) - e^{-A_u T_p} z(t + T_p) exactly, so u~ = u_opt + C_u e^{-A_u T_p} z(t + T_p).
///  - outputs: y_opt = G u_opt with G u_s from the stable cascade G G_s (forward) and
///    G[C_u z] = C xi + C Y z where A Y - Y A_u = -B C_u (Sylvester) and xi' = A xi + Y B_u y_d;
///    y~ - y_opt = G[C_u Psi z(. + T_p)] = (C xi_Psi + C Y Psi z)(t + T_p), Psi = e^{-A_u T_p}, with
///    xi_Psi = sum_j (Y Psi B_u)_j xi_j from the n forward responses xi_j of (A, e_j) (Psi commutes
///    with A_u, so X = Y Psi). Each T_p then costs O(N (n + n_u)).
/// T_p is rounded to the nearest multiple of h (PreviewSamples); the rounded value is reported.
/// Periodic y_d: periodic steady states (circulant solution); aperiodic: rest before and after.
class PreviewEngine {
 public:
  /// g: plant (SISO, Hurwitz), split: of G_opt, y_d: desired output; max_tp_ms: largest T_p
  /// asked of an aperiodic y_d (the forward responses are extended that far).
  /// Throws InputError (sizes, g not Hurwitz, split not SISO).
  PreviewEngine(const sim::StateSpace& g, const StableUnstableSplit& split, const SampledSignal& y_d,
                double max_tp_ms = 10.0);

  const SampledSignal& DesiredOutput() const { return y_d_; }
  const Eigen::VectorXd& UOpt() const { return u_opt_; }   ///< u_opt at the samples (V)
  const Eigen::VectorXd& UStable() const { return u_s_; }  ///< u_opt^s
  const Eigen::VectorXd& UUnstable() const { return u_u_; }  ///< u_opt^u
  const Eigen::VectorXd& YOpt() const { return y_opt_; }   ///< G u_opt (angstrom), eq. (5)
  const Eigen::MatrixXd& Z() const { return z_; }          ///< z(t_k), n_u x N

  /// Samples m = round(T_p / h). Throws InputError when T_p < 0 or (aperiodic) T_p > max_tp_ms.
  int PreviewSamples(double tp_ms) const;

  /// u~(T_p) and y~(T_p) at the samples.
  struct Finite {
    double tp_ms = 0.0;
    Eigen::VectorXd u, y;
  };
  Finite Evaluate(double tp_ms) const;

  /// E_i, E_o of eq. (30) (sup over the samples) at T_p, O(N (n + n_u)).
  PreviewSweepPoint Errors(double tp_ms) const;

 private:
  void Corrections(int m, Eigen::VectorXd* du, Eigen::VectorXd* dy) const;

  SampledSignal y_d_;
  double max_tp_ms_ = 0.0;
  Eigen::MatrixXd A_u_, B_u_, C_u_, Y_, C_;
  Eigen::MatrixXd z_;       // n_u x N
  Eigen::MatrixXd s_;       // n x (N + extra): C xi_j for the basis inputs e_j
  Eigen::VectorXd u_s_, u_u_, u_opt_, y_opt_;
  double u_inf_ = 0.0, y_inf_ = 0.0;
};

/// E_i, E_o for each T_p (eq. (30), Fig. 6). Throws InputError for a T_p < 0.
std::vector<PreviewSweepPoint> SweepPreview(const PreviewEngine& engine, const std::vector<double>& tp_ms);

/// Whether a preview time can be counted on the sample grid: PreviewEngine::PreviewSamples counts
/// round(T_p / h) in an int, so h > 0 and T_p / h <= 2^31 - 1 are needed (false as well for a NaN).
bool PreviewTimeFitsSampleGrid(double tp_ms, double h_ms);

/// One finite-preview case in full (Fig. 7): u~, y~ and how far they are from u_opt, y_opt.
struct PreviewCase {
  PreviewEngine::Finite finite;                 ///< PreviewEngine::Evaluate(T_p)
  PreviewSweepPoint errors;                     ///< E_i, E_o of eq. (30) at T_p
  double max_input_error_v = 0.0;               ///< max_k |u~_k - u_opt,k| (V)
  double max_output_difference_angstrom = 0.0;  ///< max_k |y~_k - y_opt,k| (angstrom)
};

/// The case T_p of `engine` (T_p rounded as PreviewSamples). Throws InputError as Evaluate.
PreviewCase EvaluatePreviewCase(const PreviewEngine& engine, double tp_ms);

/// The inverse by the DC gain alone (the baseline of Fig. 7 and Table I): u = y_d / G(0) and its
/// output y = G u (StableResponse).
struct DcGainInverse {
  SampledSignal u;    ///< input (V), same grid as y_d
  Eigen::VectorXd y;  ///< output at the samples (angstrom)
};

/// u = y_d / G(0), y = G u for a stable SISO G with G(0) != 0. Throws InputError as StableResponse.
DcGainInverse InvertByDcGain(const sim::StateSpace& g, const SampledSignal& y_d);

/// Independent frequency-domain path for a periodic y_d: Y = FFT(y_d) (Eigen's FFT), u_opt =
/// IFFT(G_opt(jw_k) Y_k) with G_opt(jw) from sim::FrequencyResponse, y_opt = IFFT(G G_opt Y), and the
/// finite-preview filter in closed form: u~ = IFFT(H_Tp(jw) Y) with
///   H_Tp(jw) = G_s(jw) + C_u (jw I - A_u)^-1 (I - e^{jw T_p} e^{-A_u T_p}) B_u + D_u,
/// the transform of (20) for y_d = e^{jwt} (tends to G_opt as T_p -> inf since A_u is anti-stable).
/// Aliasing of the sampled y_d (spectrum ~ 1/k^2) limits the agreement with the exact time-domain
/// path to O(1/N^2).
class FrequencyDomainPreview {
 public:
  /// Throws InputError when y_d is not periodic or the models are not SISO.
  FrequencyDomainPreview(const sim::StateSpace& g, const sim::StateSpace& g_opt,
                         const StableUnstableSplit& split, const SampledSignal& y_d);
  const Eigen::VectorXd& UOpt() const { return u_opt_; }
  const Eigen::VectorXd& YOpt() const { return y_opt_; }
  /// u~ and y~ at T_p (any T_p >= 0, no rounding). Throws InputError when T_p < 0.
  PreviewEngine::Finite Evaluate(double tp_ms) const;
  /// E_i, E_o (eq. (30)) at T_p.
  PreviewSweepPoint Errors(double tp_ms) const;

 private:
  double h_ms_ = 0.0;
  Eigen::VectorXd omega_;                     // rad/ms per FFT bin (signed)
  std::vector<std::complex<double>> Y_, G_, Gs_;
  Eigen::MatrixXd A_u_, B_u_, C_u_;
  double d_u_ = 0.0;
  Eigen::MatrixXcd x_u_;                      // (jw_k I - A_u)^-1 B_u, n_u x (N/2 + 1), once: since e^{-A_u T_p}
                                              // commutes with A_u, H_Tp needs only C_u and C_u e^{-A_u T_p} times it
  Eigen::VectorXd u_opt_, y_opt_;
};

/// The sweep of E_i, E_o (eq. (30), Fig. 6) by both paths: the time-domain engine at each T_p and
/// the frequency-domain path at the T_p the engine used (rounded to its grid).
struct CheckedPreviewSweep {
  std::vector<PreviewSweepPoint> time_domain;       ///< SweepPreview(engine, tp_ms)
  std::vector<PreviewSweepPoint> frequency_domain;  ///< frequency.Errors(time_domain[k].tp_ms)
  double max_e_i_difference = 0.0;                  ///< max_k |E_i time - E_i frequency|
  double max_e_o_difference = 0.0;                  ///< max_k |E_o time - E_o frequency|
};

/// The sweep above over tp_ms for the two paths of the same axis (same g, split and y_d).
/// Throws InputError for a T_p < 0 (SweepPreview).
CheckedPreviewSweep SweepPreviewChecked(const PreviewEngine& engine, const FrequencyDomainPreview& frequency,
                                        const std::vector<double>& tp_ms);

}  // namespace spm::design
