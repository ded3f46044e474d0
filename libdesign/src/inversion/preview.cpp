#include "spm/design/inversion/preview.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <unsupported/Eigen/FFT>
#include <unsupported/Eigen/MatrixFunctions>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

using Cd = std::complex<double>;

void RequireSiso(const sim::StateSpace& sys, const std::string& where) {
  sim::Validate(sys, where);
  if (sys.NumInputs() != 1 || sys.NumOutputs() != 1) {
    throw InputError("the preview computations are per axis (SISO models)", where,
                     fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()));
  }
  if (sys.IsDiscrete()) {
    throw InputError("continuous model expected", where + ".ts_s", ErrorValue(sys.ts_s));
  }
}

void RequireHurwitz(const Eigen::MatrixXd& A, const std::string& what, const std::string& where) {
  if (A.rows() == 0) return;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const auto l = es.eigenvalues()(i);
    if (!(l.real() < 0.0)) throw InputError(what, where, fmt::format("{}{:+}i", l.real(), l.imag()));
  }
}

Cd EvaluateSiso(const sim::StateSpace& g, Cd s) {
  const int n = g.NumStates();
  if (n == 0) return g.D(0, 0);
  Eigen::MatrixXcd M = -g.A.cast<Cd>();
  M.diagonal().array() += s;
  const Eigen::VectorXcd x = M.partialPivLu().solve(g.B.col(0).cast<Cd>());
  return (g.C.row(0).cast<Cd>() * x)(0) + g.D(0, 0);
}

double SpectralNorm(const Eigen::MatrixXd& P) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P.transpose() * P, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()(es.eigenvalues().size() - 1)));
}

double MatrixNorm2(const Eigen::MatrixXd& M) {
  if (M.size() == 0) return 0.0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues()(0);
}

}  // namespace

std::vector<double> DefaultPreviewTimesMs() {
  std::vector<double> t(60);
  for (int k = 0; k < 60; ++k) t[k] = 0.05 * std::pow(10.0 / 0.05, k / 59.0);
  t.back() = 10.0;
  return t;
}

void PreviewOptions::Validate() const {
  for (size_t i = 0; i < tp_ms.size(); ++i) {
    Require(std::isfinite(tp_ms[i]) && tp_ms[i] >= 0.0, fmt::format("PreviewOptions::tp_ms[{}]", i), tp_ms[i],
            "tp_ms >= 0");
  }
  Require(std::isfinite(epsilon) && epsilon > 0.0, "PreviewOptions::epsilon", epsilon, "epsilon > 0");
  Require(std::isfinite(rule_factor) && rule_factor > 0.0, "PreviewOptions::rule_factor", rule_factor, "rule_factor > 0");
  Require(alpha_fraction > 0.0 && alpha_fraction < 1.0, "PreviewOptions::alpha_fraction", alpha_fraction,
          "0 < alpha_fraction < 1");
  Require(beta_fraction > 0.0 && beta_fraction < 1.0, "PreviewOptions::beta_fraction", beta_fraction,
          "0 < beta_fraction < 1");
  Require(std::isfinite(bound_horizon) && bound_horizon > 0.0, "PreviewOptions::bound_horizon", bound_horizon,
          "bound_horizon > 0");
  Require(bound_step > 0.0 && bound_step <= 1.0, "PreviewOptions::bound_step", bound_step, "0 < bound_step <= 1");
}

double ExponentialBoundConstant(const Eigen::MatrixXd& M, double rate, double horizon, double step) {
  const int n = static_cast<int>(M.rows());
  if (n == 0) return 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, true);
  if (es.info() != Eigen::Success) {
    throw NumericalError("eigenvalue iteration did not converge", "ExponentialBoundConstant", "");
  }
  double max_re = -1e300, radius = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    max_re = std::max(max_re, es.eigenvalues()(i).real());
    radius = std::max(radius, std::abs(es.eigenvalues()(i)));
  }
  const double gap = -max_re - rate;
  if (!(gap > 0.0)) {
    throw InputError("Violated constraint: rate < min |Re eig(M)| (Remark 11)", "ExponentialBoundConstant(rate)",
                     fmt::format("rate {}, spectral abscissa {}", rate, max_re));
  }
  const double t_end = horizon / gap;
  double dt = step / std::max(radius, gap);
  long steps = static_cast<long>(std::ceil(t_end / dt));
  constexpr long kMaxSteps = 2000000;
  if (steps > kMaxSteps) {
    steps = kMaxSteps;
    dt = t_end / steps;
  }
  const Eigen::MatrixXd E = (M * dt).exp();
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n);
  double K = 1.0;
  for (long k = 1; k <= steps; ++k) {
    P = P * E;
    K = std::max(K, SpectralNorm(P) * std::exp(rate * dt * k));
  }
  // Tail t > t_end: ||e^{Mt}|| e^{rate t} <= kappa_2(V) e^{-gap t} <= kappa_2(V) e^{-horizon}.
  const Eigen::JacobiSVD<Eigen::MatrixXcd> sv(es.eigenvectors());
  const double kappa = sv.singularValues()(0) / sv.singularValues()(n - 1);
  return std::max(K, kappa * std::exp(-horizon));
}

PreviewAnalysis AnalyzePreview(const sim::StateSpace& g, const sim::ComplexVector& g_opt_poles,
                               const StableUnstableSplit& split, double k_y, const PreviewOptions& options) {
  options.Validate();
  RequireSiso(g, "G");
  RequireSiso(split.unstable, "G_opt^u");
  RequireHurwitz(g.A, "Lemma 7 needs a stable G (Condition 1, Remark 11)", "G");
  Require(std::isfinite(k_y) && k_y >= 0.0, "AnalyzePreview(k_y)", k_y, "K_y >= 0");
  PreviewAnalysis out;
  out.poles_rad_per_ms = g_opt_poles;
  const Eigen::MatrixXd& Au = split.unstable.A;
  const int nu = static_cast<int>(Au.rows());
  if (nu == 0) {
    out.dominance_reasoning = "G_opt has no unstable pole: the optimal inverse is causal, no preview needed";
    out.epsilon = options.epsilon;
    out.K_y = k_y;
    return out;
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(Au, true);
  if (es.info() != Eigen::Success) {
    throw NumericalError("eigenvalue iteration did not converge", "AnalyzePreview(A_u)", "");
  }
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::MatrixXcd W = V.inverse();  // rows w_i^T with w_i^T v_j = delta_ij
  const Eigen::RowVectorXcd Cu = split.unstable.C.row(0).cast<Cd>();
  const Eigen::VectorXcd Bu = split.unstable.B.col(0).cast<Cd>();
  out.l_min_rad_per_ms = 1e300;
  for (int i = 0; i < nu; ++i) {
    const Cd l = es.eigenvalues()(i);
    out.unstable_poles_rad_per_ms.push_back(l);
    out.l_min_rad_per_ms = std::min(out.l_min_rad_per_ms, l.real());
    if (l.imag() < -1e-12 * std::abs(l)) continue;  // the pair is represented by Im >= 0
    UnstableMode m;
    m.pole = l;
    m.input_residue = std::abs((Cu * V.col(i))(0)) * std::abs((W.row(i) * Bu)(0));
    m.output_residue = std::abs(EvaluateSiso(g, l)) * m.input_residue;
    m.tp_rule_ms = options.rule_factor / l.real();
    out.modes.push_back(m);
  }
  std::sort(out.unstable_poles_rad_per_ms.begin(), out.unstable_poles_rad_per_ms.end(),
            [](const Cd& a, const Cd& b) { return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag(); });
  std::sort(out.modes.begin(), out.modes.end(),
            [](const UnstableMode& a, const UnstableMode& b) { return a.pole.real() < b.pole.real(); });
  out.tp_rule_lmin_ms = options.rule_factor / out.l_min_rad_per_ms;
  double wmax = 0.0;
  for (const auto& m : out.modes) wmax = std::max(wmax, m.output_residue);
  size_t dom = 0;
  for (size_t i = 0; i < out.modes.size(); ++i) {
    auto& m = out.modes[i];
    m.relative_weight = wmax > 0.0 ? m.output_residue / wmax : 0.0;
    const double lw = m.relative_weight > 0.0 ? std::log(m.relative_weight) : -1e300;
    m.tp_needed_ms = std::max(0.0, options.rule_factor + lw) / m.pole.real();
    if (m.tp_needed_ms > out.modes[dom].tp_needed_ms) dom = i;
  }
  out.dominant_unstable_pole_rad_per_ms = out.modes[dom].pole;
  out.tp_rule_dominant_ms = options.rule_factor / out.modes[dom].pole.real();
  {
    std::string s = fmt::format(
        "The truncation error of mode i decays like w_i e^(-Re(p_i) T_p), with w_i = |G(p_i)| |C_u v_i| |w_i^T B_u| the "
        "residue of G G_u at p_i (what reaches the output through G). Mode i needs T_i = max(0, {0} + ln(w_i / w_max)) / "
        "Re(p_i) to fall below e^-{0} of the largest weight; the dominant pole is the one with the largest T_i "
        "(Section IV-B: the pair nearest the axis is not dominant when C_u v_i ~ 0).",
        options.rule_factor);
    for (const auto& m : out.modes) {
      s += fmt::format(" p = {:.4f}{:+.4f}i: |C_u v||w^T B_u| = {:.3e}, weight = {:.3e} ({:.2e} of max), T_i = {:.3f} ms, "
                       "rule {}/Re(p) = {:.3f} ms.",
                       m.pole.real(), m.pole.imag(), m.input_residue, m.output_residue, m.relative_weight,
                       m.tp_needed_ms, options.rule_factor, m.tp_rule_ms);
    }
    const auto& d = out.modes[dom];
    s += fmt::format(" Dominant: {:.4f}{:+.4f}i, preview rule of thumb {:.3f} ms (vs {:.3f} ms from L_min = {:.4f}).",
                     d.pole.real(), d.pole.imag(), out.tp_rule_dominant_ms, out.tp_rule_lmin_ms,
                     out.l_min_rad_per_ms);
    out.dominance_reasoning = std::move(s);
  }

  // Lemma 7 (Condition 1 with Remark 11's choice of alpha and beta).
  double min_abs_re = 1e300;
  {
    Eigen::EigenSolver<Eigen::MatrixXd> eg(g.A, false);
    for (Eigen::Index i = 0; i < eg.eigenvalues().size(); ++i) {
      min_abs_re = std::min(min_abs_re, std::abs(eg.eigenvalues()(i).real()));
    }
  }
  out.alpha = options.alpha_fraction * out.l_min_rad_per_ms;
  out.beta = options.beta_fraction * min_abs_re;
  out.K1 = ExponentialBoundConstant(g.A, out.beta, options.bound_horizon, options.bound_step);
  out.K2 = ExponentialBoundConstant(-Au, out.alpha, options.bound_horizon, options.bound_step);
  out.K_y = k_y;
  out.epsilon = options.epsilon;
  out.K_bar = out.K1 * out.K2 * out.K_y * MatrixNorm2(split.unstable.C) * MatrixNorm2(split.unstable.B) *
              MatrixNorm2(g.C) * MatrixNorm2(g.B);
  const double arg = out.K_bar / (out.alpha * out.beta * out.epsilon);
  out.tp_bound_ms = arg > 1.0 ? std::log(arg) / out.alpha : 0.0;
  return out;
}

// ---------------------------------------------------------------------------------------------
// PreviewEngine

PreviewEngine::PreviewEngine(const sim::StateSpace& g, const StableUnstableSplit& split, const SampledSignal& y_d,
                             double max_tp_ms)
    : y_d_(y_d), max_tp_ms_(max_tp_ms) {
  RequireSiso(g, "G");
  RequireSiso(split.stable, "G_opt^s");
  RequireSiso(split.unstable, "G_opt^u");
  RequireHurwitz(g.A, "the plant G must be stable to simulate the inverse inputs", "G");
  Require(std::isfinite(max_tp_ms) && max_tp_ms >= 0.0, "PreviewEngine(max_tp_ms)", max_tp_ms, "max_tp_ms >= 0");
  Require(y_d.Size() >= 2 && y_d.h_ms > 0.0, "PreviewEngine(y_d)", y_d.Size(), "at least 2 samples, h_ms > 0");
  const int N = y_d.Size(), n = g.NumStates();
  A_u_ = split.unstable.A;
  B_u_ = split.unstable.B;
  C_u_ = split.unstable.C;
  C_ = g.C;
  const int nu = static_cast<int>(A_u_.rows());
  z_ = nu > 0 ? BackwardStates(A_u_, B_u_, y_d) : Eigen::MatrixXd(0, N);
  u_s_ = StableResponse(split.stable, y_d);
  u_u_ = y_d.values * split.unstable.D(0, 0);
  if (nu > 0) u_u_ -= (C_u_ * z_).row(0).transpose();
  u_opt_ = u_s_ + u_u_;
  // G u_s from the stable cascade, G u_u = -(C xi + C Y z) + G D_u y_d.
  y_opt_ = StableResponse(sim::Series(split.stable, g), y_d);
  if (split.unstable.D(0, 0) != 0.0) {
    sim::StateSpace gd = g;
    gd.B *= split.unstable.D(0, 0);
    gd.D *= split.unstable.D(0, 0);
    y_opt_ += StableResponse(gd, y_d);
  }
  const int extra = y_d.periodic ? 0 : static_cast<int>(std::ceil(max_tp_ms / y_d.h_ms)) + 1;
  s_.resize(n, N + extra);
  for (int j = 0; j < n; ++j) {
    const Eigen::MatrixXd Xj = ForwardStates(g.A, Eigen::VectorXd::Unit(n, j), y_d, extra);
    s_.row(j) = g.C * Xj;
  }
  if (nu > 0) {
    Y_ = SolveSylvester(g.A, A_u_, -g.B * C_u_);
    const Eigen::VectorXd yb = Y_ * B_u_.col(0);
    const Eigen::RowVectorXd cy = g.C * Y_;
    for (int k = 0; k < N; ++k) {
      y_opt_(k) -= yb.dot(s_.col(k)) + cy.dot(z_.col(k));
    }
  }
  u_inf_ = u_opt_.cwiseAbs().maxCoeff();
  y_inf_ = y_opt_.cwiseAbs().maxCoeff();
}

int PreviewEngine::PreviewSamples(double tp_ms) const {
  Require(std::isfinite(tp_ms) && tp_ms >= 0.0, "preview.tp_ms", tp_ms, "tp_ms >= 0");
  if (!y_d_.periodic) {
    Require(tp_ms <= max_tp_ms_, "preview.tp_ms", tp_ms, fmt::format("tp_ms <= max_tp_ms = {}", max_tp_ms_));
  }
  // m = T_p / h must fit an int (a scan rate far beyond what the grid resolves makes h tiny).
  const double m = tp_ms / y_d_.h_ms;
  Require(m < 1e9, "preview.tp_ms", tp_ms,
          fmt::format("tp_ms / h < 1e9 preview samples (h = {} ms)", y_d_.h_ms));
  return static_cast<int>(std::lround(m));
}

void PreviewEngine::Corrections(int m, Eigen::VectorXd* du, Eigen::VectorXd* dy) const {
  const int N = y_d_.Size(), nu = static_cast<int>(A_u_.rows());
  du->setZero(N);
  dy->setZero(N);
  if (nu == 0) return;
  const Eigen::MatrixXd Psi = (-A_u_ * (m * y_d_.h_ms)).exp();
  const Eigen::RowVectorXd a = C_u_ * Psi;
  const Eigen::VectorXd b = Y_ * Psi * B_u_.col(0);
  const Eigen::RowVectorXd c = C_ * Y_ * Psi;
  for (int k = 0; k < N; ++k) {
    long iz, is;
    if (y_d_.periodic) {
      iz = is = (static_cast<long>(k) + m) % N;
    } else {
      is = static_cast<long>(k) + m;
      iz = std::min<long>(is, N - 1);  // z is constant (A_u^-1 B_u y_end) after the last sample
    }
    const auto zc = z_.col(iz);
    (*du)(k) = a.dot(zc);
    (*dy)(k) = b.dot(s_.col(is)) + c.dot(zc);
  }
}

PreviewEngine::Finite PreviewEngine::Evaluate(double tp_ms) const {
  const int m = PreviewSamples(tp_ms);
  Finite f;
  f.tp_ms = m * y_d_.h_ms;
  Eigen::VectorXd du, dy;
  Corrections(m, &du, &dy);
  f.u = u_opt_ + du;
  f.y = y_opt_ + dy;
  return f;
}

PreviewSweepPoint PreviewEngine::Errors(double tp_ms) const {
  const int m = PreviewSamples(tp_ms);
  Eigen::VectorXd du, dy;
  Corrections(m, &du, &dy);
  PreviewSweepPoint p;
  p.tp_ms = m * y_d_.h_ms;
  p.e_i = u_inf_ > 0.0 ? du.cwiseAbs().maxCoeff() / u_inf_ : 0.0;
  p.e_o = y_inf_ > 0.0 ? dy.cwiseAbs().maxCoeff() / y_inf_ : 0.0;
  return p;
}

std::vector<PreviewSweepPoint> SweepPreview(const PreviewEngine& engine, const std::vector<double>& tp_ms) {
  std::vector<PreviewSweepPoint> out;
  out.reserve(tp_ms.size());
  for (double tp : tp_ms) out.push_back(engine.Errors(tp));
  return out;
}

// ---------------------------------------------------------------------------------------------
// FrequencyDomainPreview

namespace {

// One FFT object per thread: Eigen's kissfft keeps its plans (the twiddles of each length and
// direction, computed the same way every time) in the object, so a new one per transform
// recomputed them (issue 17: a quarter of the transforms' time in the stm_preview sweep). The
// same plans give the same results, bit for bit.
Eigen::FFT<double>& ThreadFft() {
  thread_local Eigen::FFT<double> fft;
  return fft;
}

Eigen::VectorXd RealIfft(const std::vector<Cd>& spectrum) {
  Eigen::FFT<double>& fft = ThreadFft();
  std::vector<Cd> time;
  fft.inv(time, spectrum);
  Eigen::VectorXd out(static_cast<Eigen::Index>(time.size()));
  for (size_t k = 0; k < time.size(); ++k) out(static_cast<Eigen::Index>(k)) = time[k].real();
  return out;
}

}  // namespace

FrequencyDomainPreview::FrequencyDomainPreview(const sim::StateSpace& g, const sim::StateSpace& g_opt,
                                               const StableUnstableSplit& split, const SampledSignal& y_d) {
  RequireSiso(g, "G");
  RequireSiso(g_opt, "G_opt");
  RequireSiso(split.stable, "G_opt^s");
  RequireSiso(split.unstable, "G_opt^u");
  if (!y_d.periodic) {
    throw InputError("the frequency-domain path needs a periodic y_d", "FrequencyDomainPreview(y_d).periodic",
                     "false");
  }
  Require(y_d.Size() >= 2 && y_d.h_ms > 0.0, "FrequencyDomainPreview(y_d)", y_d.Size(), "at least 2 samples");
  const int N = y_d.Size();
  h_ms_ = y_d.h_ms;
  A_u_ = split.unstable.A;
  B_u_ = split.unstable.B;
  C_u_ = split.unstable.C;
  d_u_ = split.unstable.D(0, 0);
  const int half = N / 2;
  Eigen::VectorXd w(half + 1);
  for (int k = 0; k <= half; ++k) w(k) = 2.0 * M_PI * k / (N * h_ms_);
  const Eigen::VectorXcd gopt = sim::FrequencyResponseSiso(g_opt, w);
  const Eigen::VectorXcd gg = sim::FrequencyResponseSiso(g, w);
  const Eigen::VectorXcd gs = sim::FrequencyResponseSiso(split.stable, w);
  const int nu = static_cast<int>(A_u_.rows());
  x_u_.resize(nu, half + 1);
  if (nu > 0) {  // the states' responses: (A_u, B_u, I) by the Hessenberg solve of sim
    const sim::StateSpace states{A_u_, B_u_, Eigen::MatrixXd::Identity(nu, nu), Eigen::MatrixXd::Zero(nu, 1)};
    const std::vector<Eigen::MatrixXcd> x = sim::FrequencyResponse(states, w);
    for (int k = 0; k <= half; ++k) x_u_.col(k) = x[static_cast<size_t>(k)].col(0);
  }
  omega_.resize(N);
  G_.resize(N);
  Gs_.resize(N);
  std::vector<Cd> Gopt(N);
  for (int k = 0; k < N; ++k) {
    const bool neg = k > half;
    const int kk = neg ? N - k : k;
    omega_(k) = neg ? -w(kk) : w(kk);
    G_[k] = neg ? std::conj(gg(kk)) : gg(kk);
    Gs_[k] = neg ? std::conj(gs(kk)) : gs(kk);
    Gopt[k] = neg ? std::conj(gopt(kk)) : gopt(kk);
  }
  if (N % 2 == 0) {  // Nyquist bin: its own conjugate
    G_[half] = G_[half].real();
    Gs_[half] = Gs_[half].real();
    Gopt[half] = Gopt[half].real();
  }
  std::vector<Cd> yt(N);
  for (int k = 0; k < N; ++k) yt[k] = y_d.values(k);
  ThreadFft().fwd(Y_, yt);
  std::vector<Cd> U(N), Yo(N);
  for (int k = 0; k < N; ++k) {
    U[k] = Gopt[k] * Y_[k];
    Yo[k] = G_[k] * U[k];
  }
  u_opt_ = RealIfft(U);
  y_opt_ = RealIfft(Yo);
}

PreviewEngine::Finite FrequencyDomainPreview::Evaluate(double tp_ms) const {
  Require(std::isfinite(tp_ms) && tp_ms >= 0.0, "preview.tp_ms", tp_ms, "tp_ms >= 0");
  const int N = static_cast<int>(omega_.size()), nu = static_cast<int>(A_u_.rows());
  std::vector<Cd> U(N), Yt(N);
  const int half = N / 2;
  // H_u(jw) = d_u + C_u (jw - A_u)^-1 (I - e^{jw T_p} Psi) B_u with Psi = e^{-A_u T_p}, which
  // commutes with (jw - A_u)^-1: = d_u + C_u x_u(w) - e^{jw T_p} (C_u Psi) x_u(w), x_u from the
  // constructor (one product per T_p instead of an n_u x n_u solve per bin).
  Eigen::VectorXcd f_b = Eigen::VectorXcd::Zero(half + 1), f_psi_b = Eigen::VectorXcd::Zero(half + 1);
  if (nu > 0) {
    const Eigen::RowVectorXd c_psi = C_u_.row(0) * (-A_u_ * tp_ms).exp();
    f_b = (C_u_.row(0).cast<Cd>() * x_u_).transpose();
    f_psi_b = (c_psi.cast<Cd>() * x_u_).transpose();
  }
  std::vector<Cd> H(half + 1);
  for (int k = 0; k <= half; ++k) {
    const Cd jw(0.0, omega_(k));
    H[k] = Gs_[k] + d_u_ + f_b(k) - std::exp(jw * tp_ms) * f_psi_b(k);
  }
  if (N % 2 == 0) H[half] = H[half].real();
  for (int k = 0; k < N; ++k) {
    const Cd hk = k > half ? std::conj(H[N - k]) : H[k];
    U[k] = hk * Y_[k];
    Yt[k] = G_[k] * U[k];
  }
  PreviewEngine::Finite f;
  f.tp_ms = tp_ms;
  f.u = RealIfft(U);
  f.y = RealIfft(Yt);
  return f;
}

PreviewSweepPoint FrequencyDomainPreview::Errors(double tp_ms) const {
  const PreviewEngine::Finite f = Evaluate(tp_ms);
  PreviewSweepPoint p;
  p.tp_ms = tp_ms;
  p.e_i = (u_opt_ - f.u).cwiseAbs().maxCoeff() / u_opt_.cwiseAbs().maxCoeff();
  p.e_o = (y_opt_ - f.y).cwiseAbs().maxCoeff() / y_opt_.cwiseAbs().maxCoeff();
  return p;
}


bool PreviewTimeFitsSampleGrid(double tp_ms, double h_ms) {
  constexpr double kMaxPreviewSamples = 2147483647.0;  // INT_MAX
  return h_ms > 0.0 && tp_ms / h_ms <= kMaxPreviewSamples;
}

PreviewCase EvaluatePreviewCase(const PreviewEngine& engine, double tp_ms) {
  PreviewCase c;
  c.finite = engine.Evaluate(tp_ms);
  c.errors = engine.Errors(tp_ms);
  c.max_input_error_v = (c.finite.u - engine.UOpt()).cwiseAbs().maxCoeff();
  c.max_output_difference_angstrom = (c.finite.y - engine.YOpt()).cwiseAbs().maxCoeff();
  return c;
}

DcGainInverse InvertByDcGain(const sim::StateSpace& g, const SampledSignal& y_d) {
  DcGainInverse out;
  out.u = y_d;
  out.u.values = y_d.values / sim::DcGain(g)(0, 0);
  out.y = StableResponse(g, out.u);
  return out;
}

CheckedPreviewSweep SweepPreviewChecked(const PreviewEngine& engine, const FrequencyDomainPreview& frequency,
                                        const std::vector<double>& tp_ms) {
  CheckedPreviewSweep out;
  out.time_domain = SweepPreview(engine, tp_ms);
  for (const PreviewSweepPoint& p : out.time_domain) {
    const PreviewSweepPoint f = frequency.Errors(p.tp_ms);
    out.max_e_i_difference = std::max(out.max_e_i_difference, std::abs(p.e_i - f.e_i));
    out.max_e_o_difference = std::max(out.max_e_o_difference, std::abs(p.e_o - f.e_o));
    out.frequency_domain.push_back(f);
  }
  return out;
}

}  // namespace spm::design
