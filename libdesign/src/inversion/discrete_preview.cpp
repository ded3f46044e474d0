#include "spm/design/inversion/discrete_preview.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"

namespace spm::design {

namespace {

// The reference's sample time must equal the model's to this relative tolerance (a JSON round
// trip keeps 17 digits; 1e-9 also accepts h = 1 / (s_r N) computed in another order).
constexpr double kSampleTimeRelTol = 1e-9;

/// M^k by repeated squaring (k >= 0).
Eigen::MatrixXd MatrixPower(const Eigen::MatrixXd& M, long k) {
  Eigen::MatrixXd result = Eigen::MatrixXd::Identity(M.rows(), M.cols());
  Eigen::MatrixXd base = M;
  for (; k > 0; k >>= 1) {
    if (k & 1) result = result * base;
    base = base * base;
  }
  return result;
}

long Wrap(long k, long n) { return ((k % n) + n) % n; }

/// The bounded anticausal states x_k = A^-1 (x_{k+1} - B u_k) of one period (x_N = x_0), n x N.
Eigen::MatrixXd PeriodicAnticausalStates(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& u) {
  const long n_samples = u.size();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
  const Eigen::MatrixXd psi = lu.inverse();
  const Eigen::VectorXd b = B.col(0);
  Eigen::MatrixXd x(A.rows(), n_samples);
  // Preallocated: `next = psi * (next - b u_k)` allocated two temporaries per sample (issue 17:
  // with PeriodicDiscreteResponse's, most of the z scan's feedback+preview time). The same
  // products in the same order: bit-identical.
  Eigen::VectorXd diff(A.rows());
  auto sweep = [&](Eigen::VectorXd next) {  // from x_N = next down to x_0
    for (long k = n_samples - 1; k >= 0; --k) {
      diff = next - b * u(k);
      next.noalias() = psi * diff;
      x.col(k) = next;
    }
  };
  sweep(Eigen::VectorXd::Zero(A.rows()));
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(A.rows(), A.rows());
  const Eigen::VectorXd x0 = (I - MatrixPower(psi, n_samples)).partialPivLu().solve(Eigen::VectorXd(x.col(0)));
  sweep(x0);
  return x;
}

}  // namespace

Eigen::VectorXd PeriodicDiscreteResponse(const sim::StateSpace& sys, const Eigen::VectorXd& u) {
  const long n_samples = u.size();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(sys.NumStates(), sys.NumStates());
  // Preallocated products (no temporaries per sample; the same gemv kernels and sums as
  // `(C x)(0) + D u_k` and `x = A x + B u_k`: bit-identical).
  const Eigen::VectorXd b = sys.B.col(0);
  Eigen::VectorXd ax(sys.NumStates()), cx(sys.NumOutputs());
  auto run = [&](Eigen::VectorXd x, Eigen::VectorXd* y) {
    for (long k = 0; k < n_samples; ++k) {
      if (y) {
        cx.noalias() = sys.C * x;
        (*y)(k) = cx(0) + sys.D(0, 0) * u(k);
      }
      ax.noalias() = sys.A * x;
      x = ax + b * u(k);
    }
    return x;
  };
  const Eigen::VectorXd x_n = run(Eigen::VectorXd::Zero(sys.NumStates()), nullptr);
  const Eigen::VectorXd x0 = (I - MatrixPower(sys.A, n_samples)).partialPivLu().solve(x_n);
  Eigen::VectorXd y(n_samples);
  run(x0, &y);
  return y;
}

DiscretePreviewEngine::DiscretePreviewEngine(const sim::StateSpace& g, const StableUnstableSplit& split,
                                             const SampledSignal& y_d, bool with_output)
    : g1_(g), split_(split), y_d_(y_d), n_d_(g.input_delay_samples), h_(g.ts_s), with_output_(with_output) {
  sim::Validate(g, "DiscretePreviewEngine(g)");
  Require(g.IsDiscrete() && g.NumInputs() == 1 && g.NumOutputs() == 1, "DiscretePreviewEngine(g)", g.ts_s,
          "a discrete SISO model");
  Require(y_d.periodic && y_d.Size() >= 1, "DiscretePreviewEngine(y_d).periodic", y_d.Size(), "a periodic y_d");
  Require(std::abs(y_d.h_ms - h_) <= kSampleTimeRelTol * h_, "DiscretePreviewEngine(y_d).h_ms", y_d.h_ms,
          fmt::format("y_d sampled at the model's sample time {}", h_));
  Require(split.stable.NumInputs() == 1 && split.stable.NumOutputs() == 1, "DiscretePreviewEngine(split)",
          split.stable.NumInputs(), "a SISO split");
  for (const auto& p : sim::Poles(g)) {
    Require(std::abs(p) < 1.0, "DiscretePreviewEngine(g).a", std::abs(p), "a stable plant (|z| < 1)");
  }
  g1_.input_delay_samples = 0;
  const long n = y_d.Size();
  const Eigen::VectorXd v_s = PeriodicDiscreteResponse(split.stable, y_d.values);
  Eigen::VectorXd v = v_s;
  if (split.unstable.NumStates() > 0) {
    x_u_ = PeriodicAnticausalStates(split.unstable.A, split.unstable.B, y_d.values);
    v += (split.unstable.C * x_u_).transpose();
  } else {
    x_u_.resize(0, n);
  }
  u_opt_.resize(n);
  for (long k = 0; k < n; ++k) u_opt_(k) = v(Wrap(k + n_d_, n));
  if (with_output_) y_opt_ = PeriodicOutput(u_opt_);
}

void DiscretePreviewEngine::RequireOutput(const char* where) const {
  Require(with_output_, where, "with_output = false", "an engine built with its outputs");
}

Eigen::VectorXd DiscretePreviewEngine::PeriodicOutput(const Eigen::VectorXd& u) const {
  return PeriodicDelayedResponse(g1_, n_d_, u);
}

Eigen::VectorXd PeriodicDelayedResponse(const sim::StateSpace& g1, int delay_samples, const Eigen::VectorXd& u) {
  const Eigen::VectorXd y1 = PeriodicDiscreteResponse(g1, u);
  const long n = u.size();
  Eigen::VectorXd y(n);
  for (long k = 0; k < n; ++k) y(k) = y1(Wrap(k - delay_samples, n));  // y = G_1 z^-n_d u
  return y;
}

DcGainInverse InvertDiscreteByDcGain(const sim::StateSpace& g, const SampledSignal& y_d) {
  Require(g.IsDiscrete() && g.NumInputs() == 1 && g.NumOutputs() == 1, "InvertDiscreteByDcGain(g)", g.ts_s,
          "a discrete SISO model");
  Require(y_d.periodic, "InvertDiscreteByDcGain(y_d).periodic", y_d.Size(), "a periodic y_d");
  sim::StateSpace g1 = g;
  g1.input_delay_samples = 0;
  DcGainInverse out;
  out.u = y_d;
  out.u.values = y_d.values / sim::DcGain(g1)(0, 0);
  out.y = PeriodicDelayedResponse(g1, g.input_delay_samples, out.u.values);
  return out;
}

Eigen::VectorXd DiscretePreviewEngine::InputCorrection(int tp_samples) const {
  Require(tp_samples >= 0, "DiscretePreviewEngine::Evaluate(tp_samples)", tp_samples, "T_p >= 0 samples");
  const long n = y_d_.Size();
  const long p = static_cast<long>(tp_samples) - n_d_;
  const sim::StateSpace& gu = split_.unstable;
  Eigen::VectorXd du = Eigen::VectorXd::Zero(n);
  if (p >= 0) {
    if (gu.NumStates() == 0) return du;
    const Eigen::MatrixXd psi = gu.A.partialPivLu().inverse();
    const Eigen::RowVectorXd w = gu.C * MatrixPower(psi, p + 1);  // C_u A_u^-(p+1)
    for (long k = 0; k < n; ++k) du(k) = -(w * x_u_.col(Wrap(k + n_d_ + p + 1, n)))(0);  // minus the dropped tail
    return du;
  }
  // m < n_d: neither the anticausal part nor the causal terms on y_{k+n_d-l}, l < n_d - m.
  const sim::StateSpace& gs = split_.stable;
  std::vector<double> markov;  // g_s[0] = D_s, g_s[l] = C_s A_s^(l-1) B_s
  markov.push_back(gs.D(0, 0));
  Eigen::VectorXd ab = gs.B.col(0);
  for (long l = 1; l < -p; ++l, ab = gs.A * ab) markov.push_back((gs.C * ab)(0));
  for (long k = 0; k < n; ++k) {
    const long at = k + n_d_;
    double d = gu.NumStates() > 0 ? -(gu.C * x_u_.col(Wrap(at, n)))(0) : 0.0;
    for (long l = 0; l < -p; ++l) d -= markov[l] * y_d_.values(Wrap(at - l, n));
    du(k) = d;
  }
  return du;
}

Eigen::VectorXd DiscretePreviewEngine::Input(int tp_samples) const { return u_opt_ + InputCorrection(tp_samples); }

PreviewEngine::Finite DiscretePreviewEngine::Evaluate(int tp_samples) const {
  RequireOutput("DiscretePreviewEngine::Evaluate");
  const Eigen::VectorXd du = InputCorrection(tp_samples);
  return PreviewEngine::Finite{tp_samples * h_, u_opt_ + du, y_opt_ + PeriodicOutput(du)};
}

DiscretePreviewPoint DiscretePreviewEngine::Errors(int tp_samples) const {
  RequireOutput("DiscretePreviewEngine::Errors");
  const Eigen::VectorXd du = InputCorrection(tp_samples);
  const double u_inf = u_opt_.cwiseAbs().maxCoeff(), y_inf = y_opt_.cwiseAbs().maxCoeff();
  return DiscretePreviewPoint{tp_samples, tp_samples * h_, du.cwiseAbs().maxCoeff() / std::max(1e-300, u_inf),
                              PeriodicOutput(du).cwiseAbs().maxCoeff() / std::max(1e-300, y_inf)};
}

double ImpulseResponseL1Norm(const sim::StateSpace& g) {
  Require(g.NumInputs() == 1 && g.NumOutputs() == 1, "ImpulseResponseL1Norm(g)", g.NumInputs(), "a SISO model");
  double radius = 0.0;
  for (const auto& p : sim::Poles(g)) radius = std::max(radius, std::abs(p));
  Require(radius < 1.0, "ImpulseResponseL1Norm(g).a", radius, "a stable model (spectral radius < 1)");
  constexpr double kTailRel = 1e-13;
  constexpr long kMaxTerms = 10000000;
  const double c_norm = g.C.norm();
  double sum = std::abs(g.D(0, 0));
  Eigen::VectorXd ab = g.B.col(0);  // A^k B
  for (long k = 0; k < kMaxTerms; ++k, ab = g.A * ab) {
    sum += std::abs((g.C * ab)(0));
    if (c_norm * ab.norm() / (1.0 - radius) <= kTailRel * sum) break;
  }
  return sum;
}

DiscretePreviewAnalysis AnalyzeDiscretePreview(const DiscretePreviewEngine& engine, double rule_factor,
                                               double epsilon_y, int max_samples) {
  Require(rule_factor > 0.0, "AnalyzeDiscretePreview(rule_factor)", rule_factor, "rule_factor > 0");
  Require(epsilon_y > 0.0, "AnalyzeDiscretePreview(epsilon_y)", epsilon_y, "epsilon > 0");
  DiscretePreviewAnalysis out;
  const sim::StateSpace& gu = engine.Split().unstable;
  const int n_d = engine.DelaySamples();
  out.plant_l1_norm = ImpulseResponseL1Norm(engine.DelayFreePlant());
  if (gu.NumStates() == 0) {
    out.tp_rule_samples = n_d;
    out.tp_bound_samples = n_d;
    return out;
  }
  double nearest = 1e300;
  for (const auto& z : sim::Poles(gu)) {
    if (std::abs(z) < nearest || (std::abs(z) == nearest && z.imag() >= 0.0)) nearest = std::abs(z), out.dominant_unstable_pole = z;
  }
  if (out.dominant_unstable_pole.imag() < 0.0) out.dominant_unstable_pole = std::conj(out.dominant_unstable_pole);
  out.decay_per_sample = 1.0 / nearest;
  out.tp_rule_samples = rule_factor / std::log(nearest) + n_d;
  for (Eigen::Index k = 0; k < engine.AnticausalStates().cols(); ++k) {
    out.x_max = std::max(out.x_max, engine.AnticausalStates().col(k).norm());
  }
  const Eigen::MatrixXd psi = gu.A.partialPivLu().inverse();
  Eigen::RowVectorXd w = gu.C * psi;  // C_u A_u^-(p+1) at p = 0
  for (int p = 0; p + n_d <= max_samples; ++p, w = w * psi) {
    if (out.plant_l1_norm * w.norm() * out.x_max <= epsilon_y) {
      out.tp_bound_samples = p + n_d;
      break;
    }
  }
  return out;
}

double DiscretePreviewOutputBound(const DiscretePreviewEngine& engine, const DiscretePreviewAnalysis& analysis,
                                  int tp_samples) {
  const int p = tp_samples - engine.DelaySamples();
  Require(p >= 0, "DiscretePreviewOutputBound(tp_samples)", tp_samples,
          "tp_samples >= n_d = " + std::to_string(engine.DelaySamples()));
  const sim::StateSpace& gu = engine.Split().unstable;
  if (gu.NumStates() == 0) return 0.0;
  const Eigen::MatrixXd psi = gu.A.partialPivLu().inverse();
  const double w_norm = (gu.C * MatrixPower(psi, p + 1)).norm();
  return analysis.plant_l1_norm * w_norm * analysis.x_max;
}

}  // namespace spm::design
