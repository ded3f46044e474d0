#include "spm/ident/refine.h"

#include <unsupported/Eigen/NonLinearOptimization>

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "spm/ident/balanced_truncation.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"

namespace spm::ident {

void RefineOptions::Validate() const {
  Require(order >= 0, "RefineOptions::order", order, "order >= 0");
  Require(std::isfinite(min_freq_hz) && min_freq_hz >= 0.0, "RefineOptions::min_freq_hz", min_freq_hz,
          "min_freq_hz >= 0");
  Require(std::isfinite(max_freq_hz) && (max_freq_hz == 0.0 || max_freq_hz > min_freq_hz),
          "RefineOptions::max_freq_hz", max_freq_hz, "max_freq_hz = 0 or > min_freq_hz");
  Require(noise_floor > 0.0, "RefineOptions::noise_floor", noise_floor, "noise_floor > 0");
  Require(max_evaluations >= 1, "RefineOptions::max_evaluations", max_evaluations, "max_evaluations >= 1");
  Require(tolerance > 0.0 && tolerance < 1.0, "RefineOptions::tolerance", tolerance, "0 < tolerance < 1");
}

namespace {

// Bounded parametrization (ModalFunctor): real poles stay within this radius (tanh rounds to
// +-1 for |theta| > ~19, the factor keeps them off the unit circle) ...
constexpr double kRealPoleRadius = 1.0 - 1e-12;
// ... and a start pair is bounded when its zeta lies in (kZetaMargin, 1 - kZetaMargin).
constexpr double kZetaMargin = 1e-12;

using cd = std::complex<double>;

const char* LmStatusName(int code) {
  switch (code) {
    case Eigen::LevenbergMarquardtSpace::ImproperInputParameters: return "ImproperInputParameters";
    case Eigen::LevenbergMarquardtSpace::RelativeReductionTooSmall: return "RelativeReductionTooSmall";
    case Eigen::LevenbergMarquardtSpace::RelativeErrorTooSmall: return "RelativeErrorTooSmall";
    case Eigen::LevenbergMarquardtSpace::RelativeErrorAndReductionTooSmall: return "RelativeErrorAndReductionTooSmall";
    case Eigen::LevenbergMarquardtSpace::CosinusTooSmall: return "CosinusTooSmall";
    case Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation: return "TooManyFunctionEvaluation";
    case Eigen::LevenbergMarquardtSpace::FtolTooSmall: return "FtolTooSmall";
    case Eigen::LevenbergMarquardtSpace::XtolTooSmall: return "XtolTooSmall";
    case Eigen::LevenbergMarquardtSpace::GtolTooSmall: return "GtolTooSmall";
    case Eigen::LevenbergMarquardtSpace::UserAsked: return "UserAsked";
    default: return "Unknown";
  }
}

// The report's status: kConverged / kMaxIterations as RefineStatus; kFailed -> kInvalidInput
// (ImproperInputParameters), kFailed (UserAsked) or kNumericalFailure (non-finite parameters or
// model).
spm::sim::SolverStatus SolverStatusOf(RefineStatus status, int lm_code) {
  using spm::sim::SolverStatus;
  if (status == RefineStatus::kConverged) return SolverStatus::kConverged;
  if (status == RefineStatus::kMaxEvaluations) return SolverStatus::kMaxIterations;
  if (lm_code == Eigen::LevenbergMarquardtSpace::ImproperInputParameters) return SolverStatus::kInvalidInput;
  if (lm_code == Eigen::LevenbergMarquardtSpace::UserAsked) return SolverStatus::kFailed;
  return SolverStatus::kNumericalFailure;
}

// Residuals e_k = c_k G_1(z_k) - t_k, c_k = w_k e^{-j w_k ts n_d} / s_k, t_k = w_k G_k / s_k,
// stacked [Re e; Im e]. Parameters: per pair (omega_n / omega_n0, zeta, Re R, Im R), per real
// pole (theta, r), then d when fitted. Stability-preserving where the start is stable: a pair's
// zeta = 1 / (1 + e^(-2 phi)) in (0, 1), a real pole p = kRealPoleRadius tanh(theta) inside the
// unit circle even where tanh rounds to +-1 (a free p was
// seen to run off to z ~ 1e5 with a vanishing residue on a plant whose fast roll-off pole sits
// near z = 0.06); an unstable start pole keeps the plain parameter.
struct ModalFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;

  Eigen::VectorXcd z, c, t;
  std::vector<double> wn0;
  std::vector<char> bounded_real;  // per real pole: p = kRealPoleRadius tanh(theta)
  std::vector<char> bounded_pair;  // per pair: zeta = 1 / (1 + e^(-2 phi))
  int np = 0, nr = 0;
  bool fit_d = false;
  double d_fixed = 0.0, ts = 0.0;

  int inputs() const { return 4 * np + 2 * nr + (fit_d ? 1 : 0); }
  int values() const { return static_cast<int>(2 * z.size()); }

  Eigen::VectorXd Pack(const ModalModel& m) const {
    Eigen::VectorXd x(inputs());
    int k = 0;
    for (int i = 0; i < np; ++i) {
      x(k++) = m.pairs[i].omega_n_rad_s / wn0[i];
      const double zeta = m.pairs[i].zeta;
      x(k++) = bounded_pair[i] ? 0.5 * std::log(zeta / (1.0 - zeta)) : zeta;
      x(k++) = m.pairs[i].residue.real();
      x(k++) = m.pairs[i].residue.imag();
    }
    for (int i = 0; i < nr; ++i) {
      x(k++) = bounded_real[i] ? std::atanh(m.reals[i].pole_z / kRealPoleRadius) : m.reals[i].pole_z;
      x(k++) = m.reals[i].residue;
    }
    if (fit_d) x(k++) = m.d;
    return x;
  }

  ModalModel Unpack(const Eigen::VectorXd& x, const ModalModel& like) const {
    ModalModel m = like;
    int k = 0;
    for (int i = 0; i < np; ++i) {
      m.pairs[i].omega_n_rad_s = x(k++) * wn0[i];
      m.pairs[i].zeta = Zeta(x, i);
      k++;
      const double rr = x(k++);
      m.pairs[i].residue = cd(rr, x(k++));
    }
    for (int i = 0; i < nr; ++i) {
      m.reals[i].pole_z = RealPole(x, i);
      k++;
      m.reals[i].residue = x(k++);
    }
    m.d = fit_d ? x(k++) : d_fixed;
    return m;
  }

  // Real pole i and its derivative with respect to its parameter theta.
  double RealPole(const Eigen::VectorXd& x, int i, double* dp_dtheta = nullptr) const {
    const double theta = x(4 * np + 2 * i);
    const double t = std::tanh(theta);
    if (dp_dtheta) *dp_dtheta = bounded_real[i] ? kRealPoleRadius * (1.0 - t * t) : 1.0;
    return bounded_real[i] ? kRealPoleRadius * t : theta;
  }

  // Damping of pair i and its derivative with respect to its parameter phi.
  double Zeta(const Eigen::VectorXd& x, int i, double* dzeta_dphi = nullptr) const {
    const double phi = x(4 * i + 1);
    const double zeta = bounded_pair[i] ? 1.0 / (1.0 + std::exp(-2.0 * phi)) : phi;
    if (dzeta_dphi) *dzeta_dphi = bounded_pair[i] ? 2.0 * zeta * (1.0 - zeta) : 1.0;
    return zeta;
  }

  // Pole lambda of pair i and its derivatives with respect to x = omega_n / omega_n0 and phi.
  void Pole(const Eigen::VectorXd& x, int i, cd& lam, cd& dl_dx, cd& dl_dz) const {
    double dzeta = 1.0;
    const double wn = x(4 * i) * wn0[i], zeta = Zeta(x, i, &dzeta);
    const double sq = std::sqrt(std::max(1.0 - zeta * zeta, 1e-12));
    const cd s = wn * cd(-zeta, sq);
    lam = std::exp(s * ts);
    dl_dx = ts * lam * (s / wn) * wn0[i];
    dl_dz = ts * lam * wn * cd(-1.0, -zeta / sq) * dzeta;
  }

  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& fvec) const {
    const auto m = z.size();
    std::vector<cd> lam(np);
    cd dx, dz;
    for (int i = 0; i < np; ++i) Pole(x, i, lam[i], dx, dz);
    const double d = fit_d ? x(inputs() - 1) : d_fixed;
    for (Eigen::Index k = 0; k < m; ++k) {
      cd g = d;
      for (int i = 0; i < np; ++i) {
        const cd R(x(4 * i + 2), x(4 * i + 3));
        g += R / (z(k) - lam[i]) + std::conj(R) / (z(k) - std::conj(lam[i]));
      }
      for (int i = 0; i < nr; ++i) g += x(4 * np + 2 * i + 1) / (z(k) - RealPole(x, i));
      const cd e = c(k) * g - t(k);
      fvec(k) = e.real();
      fvec(m + k) = e.imag();
    }
    return 0;
  }

  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    const auto m = z.size();
    std::vector<cd> lam(np), dlx(np), dlz(np);
    for (int i = 0; i < np; ++i) Pole(x, i, lam[i], dlx[i], dlz[i]);
    auto put = [&](Eigen::Index k, int col, cd v) {
      J(k, col) = v.real();
      J(m + k, col) = v.imag();
    };
    for (Eigen::Index k = 0; k < m; ++k) {
      for (int i = 0; i < np; ++i) {
        const cd R(x(4 * i + 2), x(4 * i + 3));
        const cd q1 = 1.0 / (z(k) - lam[i]), q2 = 1.0 / (z(k) - std::conj(lam[i]));
        const cd a1 = R * q1 * q1, a2 = std::conj(R) * q2 * q2;
        put(k, 4 * i, c(k) * (a1 * dlx[i] + a2 * std::conj(dlx[i])));
        put(k, 4 * i + 1, c(k) * (a1 * dlz[i] + a2 * std::conj(dlz[i])));
        put(k, 4 * i + 2, c(k) * (q1 + q2));
        put(k, 4 * i + 3, c(k) * cd(0, 1) * (q1 - q2));
      }
      for (int i = 0; i < nr; ++i) {
        double dp = 1.0;
        const double p = RealPole(x, i, &dp), r = x(4 * np + 2 * i + 1);
        const cd q = 1.0 / (z(k) - p);
        put(k, 4 * np + 2 * i, c(k) * r * q * q * dp);
        put(k, 4 * np + 2 * i + 1, c(k) * q);
      }
      if (fit_d) put(k, inputs() - 1, c(k));
    }
    return 0;
  }
};

}  // namespace

RefineResult Refine(const FrfData& data, const spm::sim::StateSpace& start, int delay_samples,
                    const RefineOptions& options, const Eigen::VectorXd& rel_std) {
  options.Validate();
  Validate(data);
  spm::sim::Validate(start, "Refine start model");
  if (!start.IsDiscrete()) throw InputError("Refine needs a discrete start model", "start.ts_s", ErrorValue(start.ts_s));
  if (start.NumInputs() != 1 || start.NumOutputs() != 1) {
    throw InputError("Refine needs a SISO start model", "start", fmt::format("{}x{}", start.NumOutputs(), start.NumInputs()));
  }
  Require(delay_samples >= 0, "delay_samples", delay_samples, "delay_samples >= 0");
  if (options.weighting == RefineWeighting::kNoise && rel_std.size() != data.freq_hz.size()) {
    throw InputError("noise weighting needs rel_std with one value per FRF point", "RefineOptions::weighting",
                     fmt::format("{} values for {} points", rel_std.size(), data.freq_hz.size()));
  }
  const double ts = start.ts_s;
  RefineResult res;

  // Start model at the requested order.
  spm::sim::StateSpace g0 = start;
  g0.input_delay_samples = 0;
  const int n0 = g0.NumStates();
  const int order = options.order == 0 ? n0 : options.order;
  if (order > n0) {
    throw InputError("refinement order above the start model's order", "RefineOptions::order",
                     fmt::format("{} > {}", order, n0));
  }
  res.start_reduction = "none";
  if (order < n0) {
    const double rho = g0.A.eigenvalues().cwiseAbs().maxCoeff();
    if (rho < 1.0) {
      g0 = BalancedTruncation(g0, order).reduced;
      res.start_reduction = fmt::format("balanced truncation {} -> {}", n0, order);
    } else {
      // ERA realizations are ordered by Hankel singular value: the leading states are ERA at
      // the lower order.
      g0.A = Eigen::MatrixXd(g0.A.topLeftCorner(order, order));
      g0.B = Eigen::MatrixXd(g0.B.topRows(order));
      g0.C = Eigen::MatrixXd(g0.C.leftCols(order));
      res.start_reduction = fmt::format("leading states {} -> {} (unstable start, rho {:.6f})", n0, order, rho);
    }
  }
  ModalModel modal0 = ToModal(g0);
  modal0.delay_samples = delay_samples;
  res.start = modal0;

  // Points in the band and their weights.
  const double hi = options.max_freq_hz > 0 ? options.max_freq_hz : std::numeric_limits<double>::infinity();
  std::vector<Eigen::Index> idx;
  for (Eigen::Index k = 0; k < data.freq_hz.size(); ++k) {
    if (data.freq_hz(k) >= options.min_freq_hz && data.freq_hz(k) <= hi) idx.push_back(k);
  }
  const bool no_coherence = options.weighting == RefineWeighting::kCoherence && data.coherence.size() == 0;
  const RefineWeighting weighting = no_coherence ? RefineWeighting::kNone : options.weighting;
  res.weighting_used = no_coherence ? "none (no coherence in data)" : std::string(NameOf(weighting));
  ModalFunctor f;
  f.np = static_cast<int>(modal0.pairs.size());
  f.nr = static_cast<int>(modal0.reals.size());
  f.fit_d = options.fit_feedthrough;
  f.d_fixed = modal0.d;
  f.ts = ts;
  for (const auto& p : modal0.pairs) f.wn0.push_back(p.omega_n_rad_s > 0 ? p.omega_n_rad_s : 1.0);
  for (const auto& p : modal0.reals) f.bounded_real.push_back(std::abs(p.pole_z) < kRealPoleRadius ? 1 : 0);
  for (const auto& p : modal0.pairs) f.bounded_pair.push_back(p.zeta > kZetaMargin && p.zeta < 1.0 - kZetaMargin ? 1 : 0);
  const auto m = static_cast<Eigen::Index>(idx.size());
  res.points = static_cast<int>(m);
  if (2 * m < f.inputs()) {
    throw InputError("fewer FRF values in the fit band than parameters", "RefineOptions::min_freq_hz/max_freq_hz",
                     fmt::format("{} points (2 values each) for {} parameters", m, f.inputs()));
  }
  f.z.resize(m);
  f.c.resize(m);
  f.t.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const auto k = idx[j];
    const double wt = 2.0 * std::numbers::pi * data.freq_hz(k) * ts;
    double w = 1.0;
    if (weighting == RefineWeighting::kCoherence) w = std::sqrt(data.coherence(k));
    if (weighting == RefineWeighting::kNoise) w = 1.0 / std::max(rel_std(k), options.noise_floor);
    const double s = options.error == RefineError::kRelative ? std::max(std::abs(data.response(k)), 1e-300) : 1.0;
    f.z(j) = std::polar(1.0, wt);
    f.c(j) = std::polar(w / s, -wt * delay_samples);
    f.t(j) = data.response(k) * (w / s);
  }

  Eigen::VectorXd x = f.Pack(modal0);
  Eigen::VectorXd fvec(f.values());
  f(x, fvec);
  res.initial_cost = fvec.squaredNorm();
  Eigen::LevenbergMarquardt<ModalFunctor> lm(f);
  lm.parameters.maxfev = options.max_evaluations;
  lm.parameters.ftol = options.tolerance;
  lm.parameters.xtol = options.tolerance;
  const auto status = lm.minimize(x);
  f(x, fvec);
  res.final_cost = fvec.squaredNorm();
  res.solver.native_code = static_cast<int>(status);
  res.solver.native_name = LmStatusName(res.solver.native_code);
  res.solver.iterations = static_cast<int>(lm.iter);
  res.solver.primal_residual = res.final_cost;
  res.evaluations = static_cast<int>(lm.nfev);
  using namespace Eigen::LevenbergMarquardtSpace;
  if (!x.allFinite() || !std::isfinite(res.final_cost) || status == ImproperInputParameters || status == UserAsked) {
    res.status = RefineStatus::kFailed;
  } else if (status == TooManyFunctionEvaluation) {
    res.status = RefineStatus::kMaxEvaluations;
  } else {
    res.status = RefineStatus::kConverged;
  }
  res.modal = f.Unpack(x, modal0);
  res.g1 = FromModal(res.modal);
  if (!x.allFinite() || !res.g1.A.allFinite() || !res.g1.C.allFinite()) {
    // Diverged (a pole overflowed): report failure and keep the start model usable.
    res.status = RefineStatus::kFailed;
    res.modal = modal0;
    res.g1 = FromModal(modal0);
  }
  res.solver.status = SolverStatusOf(res.status, res.solver.native_code);
  res.g1.input_delay_samples = 0;
  spm::sim::StateSpace delayed = res.g1;
  delayed.input_delay_samples = delay_samples;
  res.g2 = spm::sim::AppendDelayStates(delayed);
  return res;
}

}  // namespace spm::ident
