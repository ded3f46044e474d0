#include "spm/design/repetitive/rc_analysis.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spm/design/repetitive/rc_newton_step.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/siso_frequency_response.h"
#include "rc_lazy_table.h"

namespace spm::design {

using sim::Complex;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadToDeg = 180.0 / kPi;

// Throws unless T's sample time equals ts (1e-12 relative); ts <= 0 checks nothing.
void RequireSampleTimeOfQ(const sim::StateSpace& T, double ts, const char* where) {
  if (ts > 0.0 && std::abs(T.ts_s - ts) > 1e-12 * ts) {
    throw InputError("sample times of T and Q differ", fmt::format("{}.ts_s", where),
                     fmt::format("{} s vs {} s", T.ts_s, ts));
  }
}

// T as a discrete SISO model with its input delay (if any) appended as states.
sim::StateSpace CheckedT(const sim::StateSpace& T, double ts, const char* where) {
  sim::Validate(T, where);
  if (!T.IsDiscrete()) throw InputError("T must be a discrete model", fmt::format("{}.ts_s", where), ErrorValue(T.ts_s));
  if (T.NumInputs() != 1 || T.NumOutputs() != 1) {
    throw InputError("T must be SISO", where, fmt::format("{} outputs x {} inputs", T.NumOutputs(), T.NumInputs()));
  }
  RequireSampleTimeOfQ(T, ts, where);
  return T.input_delay_samples > 0 ? sim::AppendDelayStates(T) : T;
}

void RequireGrid(const Eigen::VectorXd& omega, const char* where) {
  if (omega.size() < 1) throw InputError("Violated constraint: at least 1 frequency", where, "0");
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    if (!std::isfinite(omega(i))) throw InputError("non-finite frequency", fmt::format("{}[{}]", where, i), ErrorValue(omega(i)));
  }
}

// Norms (|v|^2) between these are far from over- and underflow: sqrt(norm) is |v| to 1 ulp.
constexpr double kTinyNorm = 1e-290;
constexpr double kHugeNorm = 1e290;

// |v| as sqrt(re^2 + im^2): a few cycles where std::abs calls hypot (overflow-safe, ~10 times
// slower); std::abs where the squares would over- or underflow. Equal to std::abs(v) to 1 ulp:
// used where a magnitude only enters a comparison (the counting's refinement test), not a result.
double Magnitude(Complex v) {
  const double n = std::norm(v);
  return (n > kTinyNorm && n < kHugeNorm) ? std::sqrt(n) : std::abs(v);
}

// The branch integer c of one step of the winding sum: for a, b != 0 with principal arguments
// phi_a, phi_b (std::arg, in (-pi, pi], -pi for a negative real with a -0 imaginary part),
//   arg(b / a) = phi_b - phi_a + 2 pi c,  c in {-1, 0, 1},
// so that the sum of the principal increments arg(b / a) over a chain of samples is
// phi_last - phi_first + 2 pi (sum of c): the winding count without an arctangent per step.
// c != 0 when the step crosses the cut (the negative real axis): from the upper half (sign bit
// of Im clear) to the lower turning counterclockwise (Im(b conj(a)) > 0), c = +1; from the
// lower to the upper turning clockwise, c = -1; a step along the negative real axis from one
// side of the cut to the other (Im(b conj(a)) = 0, both real parts < 0) crosses it too.
int CutCrossing(Complex a, Complex b) {
  const bool a_upper = !std::signbit(a.imag()), b_upper = !std::signbit(b.imag());
  if (a_upper == b_upper) return 0;
  const double cross = a.real() * b.imag() - a.imag() * b.real();
  if (cross == 0.0) return (a.real() < 0.0 && b.real() < 0.0) ? (a_upper ? 1 : -1) : 0;
  if (a_upper) return cross > 0.0 ? 1 : 0;
  return cross < 0.0 ? -1 : 0;
}

double WrapPi(double x) {
  x = std::remainder(x, 2.0 * kPi);
  return x;
}

// One Hessenberg reduction A = U H U^T of a SISO T: T(z) = d + c (zI - H)^-1 b; and one complex
// Schur form A = V S V^H (S upper triangular, V unitary): T(z) = d + c_s (zI - S)^-1 b_s with
// b_s = V^H b, c_s = c V (schur_ok false when the Schur iteration did not converge).
struct HessenbergForm {
  int n = 0;
  double d = 0.0;
  Eigen::MatrixXd H;
  Eigen::VectorXd b, c;
  bool schur_ok = false;
  Eigen::MatrixXcd S;
  Eigen::VectorXcd bs, cs;

  explicit HessenbergForm(const sim::StateSpace& T) : n(T.NumStates()), d(T.D(0, 0)) {
    if (n > 0) {
      Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(T.A);
      H = hd.matrixH();
      const Eigen::MatrixXd U = hd.matrixQ();
      b = (U.transpose() * T.B).col(0);
      c = (T.C * U).row(0).transpose();
      Eigen::ComplexSchur<Eigen::MatrixXcd> schur(T.A.cast<Complex>());
      schur_ok = schur.info() == Eigen::Success;
      if (schur_ok) {
        S = schur.matrixT();
        const Eigen::MatrixXcd& V = schur.matrixU();
        bs = V.adjoint() * T.B.col(0).cast<Complex>();
        cs = (T.C.row(0).cast<Complex>() * V).transpose();
      }
    }
  }
};

// T(z) and T'(z) at complex z from a HessenbergForm:
// T(z) = d + c (zI - H)^-1 b, T'(z) = -c (zI - H)^-2 b. O(n^2) per point (Gaussian elimination
// with adjacent-row pivoting on the Hessenberg matrix, as sim::FrequencyResponse does).
// Counting (the winding count's samples, whose values enter comparisons only): from the Schur
// form, two back substitutions with zI - S (no elimination, about 2.5 times fewer operations,
// backward stable as the elimination is), divisions as products with reciprocals; the values
// differ from the Hessenberg path's (Newton's) in rounding only.
class ResolventEvaluator {
 public:
  explicit ResolventEvaluator(const HessenbergForm& h) : h_(h), n_(h.n), d_(h.d), H_(h.H), b_(h.b), c_(h.c) {
    if (n_ > 0) {
      W_.resize(n_, n_);
      x_.resize(n_);
      y_.resize(n_);
      piv_.resize(n_);
      mult_.resize(n_);
      inv_diag_.resize(n_);
    }
  }

  // Returns T(z); tp = T'(z).
  Complex Eval(Complex z, Complex* tp, bool counting = false) {
    if (n_ == 0) {
      *tp = 0.0;
      return d_;
    }
    if (counting && h_.schur_ok) return EvalSchur(z, tp);
    const int n = n_;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) W_(i, j) = -H_(i, j);
      W_(i, i) += z;
    }
    // LU with adjacent pivoting: record swap and multiplier per step.
    for (int k = 0; k + 1 < n; ++k) {
      piv_[k] = std::abs(W_(k + 1, k)) > std::abs(W_(k, k));
      if (piv_[k]) {
        for (int j = k; j < n; ++j) std::swap(W_(k, j), W_(k + 1, j));
      }
      if (W_(k, k) == Complex(0.0, 0.0)) {
        mult_[k] = 0.0;
        continue;
      }
      const Complex l = W_(k + 1, k) / W_(k, k);
      mult_[k] = l;
      W_(k + 1, k) = 0.0;
      for (int j = k + 1; j < n; ++j) W_(k + 1, j) -= l * W_(k, j);
    }
    for (int i = 0; i < n; ++i) x_(i) = b_(i);
    Solve(x_);
    y_ = x_;
    Solve(y_);
    Complex t = d_, tpp = 0.0;
    for (int i = 0; i < n; ++i) {
      t += c_(i) * x_(i);
      tpp -= c_(i) * y_(i);
    }
    *tp = tpp;
    return t;
  }

 private:
  // 1 / w as conj(w) / |w|^2 where |w|^2 is far from over- and underflow, else 1.0 / w.
  static Complex Reciprocal(Complex w) {
    const double n = std::norm(w);
    return (n > kTinyNorm && n < kHugeNorm) ? std::conj(w) * (1.0 / n) : 1.0 / w;
  }

  // v := (zI - S)^-1 v by back substitution with the stored reciprocals of z - S(i, i).
  void BackSubstitute(Eigen::VectorXcd& v) const {
    const Eigen::MatrixXcd& S = h_.S;
    for (int i = n_ - 1; i >= 0; --i) {
      Complex acc = v(i);
      for (int l = i + 1; l < n_; ++l) acc += S(i, l) * v(l);  // (zI - S)(i, l) = -S(i, l)
      v(i) = acc * inv_diag_[i];  // a pole exactly at z gives inf/nan, handled by the caller
    }
  }

  // T(z) = d + c_s x, x = (zI - S)^-1 b_s; T'(z) = -c_s (zI - S)^-1 x.
  Complex EvalSchur(Complex z, Complex* tp) {
    for (int i = 0; i < n_; ++i) inv_diag_[i] = Reciprocal(z - h_.S(i, i));
    x_ = h_.bs;
    BackSubstitute(x_);
    y_ = x_;
    BackSubstitute(y_);
    Complex t = d_, tpp = 0.0;
    for (int i = 0; i < n_; ++i) {
      t += h_.cs(i) * x_(i);
      tpp -= h_.cs(i) * y_(i);
    }
    *tp = tpp;
    return t;
  }

  void Solve(Eigen::VectorXcd& v) {
    const int n = n_;
    for (int k = 0; k + 1 < n; ++k) {
      if (piv_[k]) std::swap(v(k), v(k + 1));
      v(k + 1) -= mult_[k] * v(k);
    }
    for (int i = n - 1; i >= 0; --i) {
      Complex acc = v(i);
      for (int l = i + 1; l < n; ++l) acc -= W_(i, l) * v(l);
      v(i) = acc / W_(i, i);  // a pole exactly at z gives inf/nan, handled by the caller
    }
  }

  const HessenbergForm& h_;
  int n_;
  double d_;
  const Eigen::MatrixXd& H_;
  const Eigen::VectorXd& b_;
  const Eigen::VectorXd& c_;
  Eigen::MatrixXcd W_;
  Eigen::VectorXcd x_, y_;
  std::vector<char> piv_;
  std::vector<Complex> mult_, inv_diag_;
};

}  // namespace

void RcParameters::Validate() const {
  Require(std::isfinite(krc) && krc > 0.0, "rc.krc", krc, "krc > 0");
  Require(m1 >= 0, "rc.m1", m1, "m1 >= 0");
  Require(m2 >= 0, "rc.m2", m2, "m2 >= 0");
  Require(samples_per_period >= 2, "samples_per_period", samples_per_period, "N >= 2");
  RequireLeadsWithinPeriod(m1, m2, samples_per_period, "rc.m1");
  Require(std::isfinite(q.a) && std::isfinite(q.b) && std::abs(std::abs(q.a) + std::abs(q.b) - 1.0) <= 1e-12,
          "rc.q", fmt::format("a = {}, b = {}", q.a, q.b), "|a| + |b| = 1");
  Require(q.b > -1.0 && q.b <= 0.0, "rc.q.b", q.b, "-1 < b <= 0 (low-pass with Q(1) = 1)");
  Require(std::isfinite(q.sample_time_s) && q.sample_time_s > 0.0, "rc.q.sample_time_s", q.sample_time_s,
          "sample_time_s > 0");
}

RcParameters MakeRcParameters(const RcOptions& rc, int samples_per_period, double sample_time_s) {
  rc.ValidateFor(samples_per_period, sample_time_s);
  RcParameters p;
  p.q = DesignQFilter(rc.q_cutoff_hz, sample_time_s);
  p.krc = rc.krc;
  p.m1 = rc.m1;
  p.m2 = rc.m2;
  p.samples_per_period = samples_per_period;
  return p;
}

Eigen::VectorXd NyquistGrid(double sample_time_s, int n) {
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "NyquistGrid(sample_time_s)", sample_time_s,
          "sample_time_s > 0");
  Require(n >= 2, "NyquistGrid(n)", n, "n >= 2");
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w(i) = kPi * i / ((n - 1) * sample_time_s);
  w(n - 1) = kPi / sample_time_s;
  return w;
}

Eigen::VectorXcd RcSensitivity(const sim::StateSpace& T_in, const RcParameters& rc, const Eigen::VectorXd& omega) {
  rc.Validate();
  RequireGrid(omega, "RcSensitivity(omega)");
  const sim::StateSpace T = CheckedT(T_in, rc.q.sample_time_s, "T");
  const Eigen::VectorXcd t = sim::FrequencyResponseSiso(T, omega);
  const Eigen::VectorXcd q = QFilterResponse(rc.q, omega);
  const double ts = rc.q.sample_time_s;
  const int d = rc.samples_per_period - rc.m1;
  Eigen::VectorXcd out(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const double wt = omega(i) * ts;
    const Complex h = q(i) * std::polar(1.0, -wt * d);
    const Complex p2 = std::polar(1.0, wt * rc.m2);
    const Complex s = 1.0 - t(i);
    out(i) = (1.0 - h) * s / (1.0 - h * (1.0 - rc.krc * p2 * t(i)));
  }
  return out;
}

TOnGrid MakeTOnGrid(const sim::StateSpace& T, const Eigen::VectorXd& omega) {
  RequireGrid(omega, "TOnGrid(omega)");
  TOnGrid g;
  g.T = CheckedT(T, 0.0, "T");
  g.omega = omega;
  g.response = sim::FrequencyResponseSiso(g.T, omega);
  return g;
}

namespace {

// theta_T + theta_2 (deg) from T's response on omega (LeadPhaseDeg's arithmetic).
Eigen::VectorXd LeadPhaseFromResponse(const Eigen::VectorXcd& t, double ts, int m2, const Eigen::VectorXd& omega) {
  Eigen::VectorXd ph = sim::UnwrappedPhaseDeg(t);
  for (Eigen::Index i = 0; i < omega.size(); ++i) ph(i) += m2 * omega(i) * ts * kRadToDeg;
  return ph;
}

void RequireIncreasingGrid(const Eigen::VectorXd& omega) {
  Require(omega.size() >= 2, "LeadPhaseCrossover(omega)", omega.size(), "at least 2 frequencies");
  for (Eigen::Index i = 1; i < omega.size(); ++i) {
    Require(omega(i) > omega(i - 1), fmt::format("LeadPhaseCrossover(omega)[{}]", i), omega(i),
            "frequencies strictly increasing");
  }
}

// The crossover of eq. (10) for m2 from g's response; the bisection evaluates g.T with `t_at`
// (one Hessenberg reduction for all its steps).
PhaseCrossover CrossoverFromResponse(const TOnGrid& g, int m2, sim::SisoFrequencyResponse& t_at) {
  const Eigen::VectorXd& omega = g.omega;
  const Eigen::VectorXd ph = LeadPhaseFromResponse(g.response, g.T.ts_s, m2, omega);
  const double ts = g.T.ts_s;
  PhaseCrossover out;
  for (Eigen::Index i = 1; i < omega.size(); ++i) {
    if (std::abs(ph(i)) < 90.0) continue;
    const double boundary = ph(i) > 0.0 ? 90.0 : -90.0;
    // Phase followed continuously from omega[i-1]: the T part by its increment from there.
    const double w0 = omega(i - 1);
    const Complex t0 = t_at.At(w0);
    const double base_t_deg = ph(i - 1) - m2 * w0 * ts * kRadToDeg;
    auto phase_at = [&](double w) {
      const Complex t = t_at.At(w);
      return base_t_deg + WrapPi(std::arg(t / t0)) * kRadToDeg + m2 * w * ts * kRadToDeg;
    };
    double lo = w0, hi = omega(i);
    double glo = phase_at(lo) - boundary;
    for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      const double gm = phase_at(mid) - boundary;
      if ((gm < 0.0) == (glo < 0.0)) {
        lo = mid;
        glo = gm;
      } else {
        hi = mid;
      }
    }
    out.freq_hz = 0.5 * (lo + hi) / (2.0 * kPi);
    out.boundary_deg = boundary;
    return out;
  }
  return out;
}

}  // namespace

Eigen::VectorXd LeadPhaseDeg(const sim::StateSpace& T_in, int m2, const Eigen::VectorXd& omega) {
  Require(m2 >= 0, "rc.m2", m2, "m2 >= 0");
  RequireGrid(omega, "LeadPhaseDeg(omega)");
  const sim::StateSpace T = CheckedT(T_in, 0.0, "T");
  return LeadPhaseFromResponse(sim::FrequencyResponseSiso(T, omega), T.ts_s, m2, omega);
}

PhaseCrossover LeadPhaseCrossover(const sim::StateSpace& T_in, int m2, const Eigen::VectorXd& omega) {
  RequireIncreasingGrid(omega);
  Require(m2 >= 0, "rc.m2", m2, "m2 >= 0");
  const TOnGrid g = MakeTOnGrid(T_in, omega);
  sim::SisoFrequencyResponse t_at(g.T);
  return CrossoverFromResponse(g, m2, t_at);
}

std::vector<PhaseCrossover> CrossoverVsM2(const TOnGrid& g, int m2_max) {
  Require(m2_max >= 0, "CrossoverVsM2(m2_max)", m2_max, "m2_max >= 0");
  RequireIncreasingGrid(g.omega);
  sim::SisoFrequencyResponse t_at(g.T);
  std::vector<PhaseCrossover> out;
  for (int m2 = 0; m2 <= m2_max; ++m2) out.push_back(CrossoverFromResponse(g, m2, t_at));
  return out;
}

std::vector<PhaseCrossover> CrossoverVsM2(const sim::StateSpace& T, int m2_max, const Eigen::VectorXd& omega) {
  Require(m2_max >= 0, "CrossoverVsM2(m2_max)", m2_max, "m2_max >= 0");
  RequireIncreasingGrid(omega);
  return CrossoverVsM2(MakeTOnGrid(T, omega), m2_max);
}

KrcBound KrcBoundEq9(const sim::StateSpace& T_in, int m2, const Eigen::VectorXd& omega, double gamma) {
  Require(std::isfinite(gamma) && gamma >= 0.0, "KrcBoundEq9(gamma)", gamma, "gamma >= 0");
  Require(m2 >= 0, "rc.m2", m2, "m2 >= 0");
  RequireGrid(omega, "KrcBoundEq9(omega)");
  const sim::StateSpace T = CheckedT(T_in, 0.0, "T");
  const Eigen::VectorXcd t = sim::FrequencyResponseSiso(T, omega);
  KrcBound b;
  b.krc_max = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const double A = std::abs(t(i));
    if (!(A > 0.0) || !std::isfinite(A)) continue;
    const double phi = std::arg(t(i)) + m2 * omega(i) * T.ts_s;
    const double k = 2.0 * std::cos(phi) / (A * (1.0 + gamma));
    if (k < b.krc_max) {
      b.krc_max = k;
      b.at_freq_hz = omega(i) / (2.0 * kPi);
    }
  }
  b.satisfiable = b.krc_max > 0.0;
  return b;
}

KrcPassBand KrcPassBandOf(const sim::StateSpace& T, int m2, double q_cutoff_hz, const Eigen::VectorXd& omega) {
  const PhaseCrossover c = LeadPhaseCrossover(T, m2, omega);
  KrcPassBand band;
  band.band_hz = std::min(q_cutoff_hz, c.freq_hz.value_or(0.5 / T.ts_s));
  std::vector<double> w_band;
  for (Eigen::Index i = 1; i < omega.size(); ++i) {
    if (omega(i) / (2 * kPi) < band.band_hz) w_band.push_back(omega(i));
  }
  band.omega = Eigen::Map<const Eigen::VectorXd>(w_band.data(), static_cast<Eigen::Index>(w_band.size()));
  return band;
}

KrcPassBandBounds KrcBoundsOverPassBand(const sim::StateSpace& T, int m2, double q_cutoff_hz,
                                        const Eigen::VectorXd& omega, double gamma) {
  const KrcPassBand band = KrcPassBandOf(T, m2, q_cutoff_hz, omega);
  KrcPassBandBounds b;
  b.m2 = m2;
  b.band_hz = band.band_hz;
  b.gamma = gamma;
  b.eq9 = KrcBoundEq9(T, m2, band.omega, 0.0);
  b.eq12 = KrcBoundEq9(T, m2, band.omega, gamma);
  return b;
}

Assumption2Check CheckAssumption2(const sim::StateSpace& T) {
  Assumption2Check check;
  check.holds = true;
  for (const auto& p : sim::Poles(T)) {
    check.spectral_radius = std::max(check.spectral_radius, std::abs(p));
    check.holds = check.holds && std::abs(p) < 1.0;
  }
  return check;
}

Assumption2Check RequireAssumption2(const sim::StateSpace& T, const std::string& where) {
  const Assumption2Check check = CheckAssumption2(T);
  if (!check.holds) {
    throw InputError("Violated constraint: Assumption 2, the PID loop without RC is asymptotically stable "
                     "(closed-loop spectral radius < 1)",
                     where, fmt::format("spectral radius {}", check.spectral_radius));
  }
  return check;
}

KrcBound KrcBoundSmallGain(const sim::StateSpace& T_in, const RcParameters& rc, const Eigen::VectorXd& omega) {
  RcParameters probe = rc;
  probe.krc = 1.0;  // ignored here
  probe.Validate();
  RequireGrid(omega, "KrcBoundSmallGain(omega)");
  const sim::StateSpace T = CheckedT(T_in, rc.q.sample_time_s, "T");
  const Eigen::VectorXcd t = sim::FrequencyResponseSiso(T, omega);
  const Eigen::VectorXcd q = QFilterResponse(rc.q, omega);
  KrcBound b;
  b.krc_max = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const double A = std::abs(t(i));
    const double qa = std::abs(q(i));
    if (!(A > 0.0) || !std::isfinite(A) || !(qa > 0.0)) continue;
    const double c = std::cos(std::arg(t(i)) + rc.m2 * omega(i) * T.ts_s);
    const double k = (c + std::sqrt(c * c + 1.0 / (qa * qa) - 1.0)) / A;
    if (k < b.krc_max) {
      b.krc_max = k;
      b.at_freq_hz = omega(i) / (2.0 * kPi);
    }
  }
  b.satisfiable = b.krc_max > 0.0;
  return b;
}

SmallGainMargin SmallGainMarginOver(const TOnGrid& g, const RcParameters& rc, bool include_q) {
  rc.Validate();
  RequireSampleTimeOfQ(g.T, rc.q.sample_time_s, "T");
  const Eigen::VectorXd& omega = g.omega;
  const Eigen::VectorXcd& t = g.response;
  const Eigen::VectorXcd q = QFilterResponse(rc.q, omega);
  SmallGainMargin m;
  m.margin.resize(omega.size());
  m.min_margin = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const Complex p2 = std::polar(1.0, rc.m2 * omega(i) * g.T.ts_s);
    const double qa = include_q ? std::abs(q(i)) : 1.0;
    m.margin(i) = 1.0 - qa * std::abs(1.0 - rc.krc * p2 * t(i));
    if (m.margin(i) < m.min_margin) {
      m.min_margin = m.margin(i);
      m.at_freq_hz = omega(i) / (2.0 * kPi);
    }
  }
  return m;
}

SmallGainMargin SmallGainMarginOver(const sim::StateSpace& T_in, const RcParameters& rc, const Eigen::VectorXd& omega,
                                    bool include_q) {
  rc.Validate();
  RequireGrid(omega, "SmallGainMarginOver(omega)");
  return SmallGainMarginOver(MakeTOnGrid(T_in, omega), rc, include_q);
}

void RcStabilityOptions::Validate() const {
  Require(samples_per_turn >= 4 && samples_per_turn <= 64, "RcStabilityOptions::samples_per_turn", samples_per_turn,
          "4 <= samples_per_turn <= 64");
  Require(max_refine_depth >= 10 && max_refine_depth <= 60, "RcStabilityOptions::max_refine_depth", max_refine_depth,
          "10 <= max_refine_depth <= 60");
  Require(std::isfinite(radius_rel_tol) && radius_rel_tol >= 1e-15 && radius_rel_tol <= 1e-3,
          "RcStabilityOptions::radius_rel_tol", radius_rel_tol, "1e-15 <= radius_rel_tol <= 1e-3");
  Require(max_newton_iterations >= 1 && max_newton_iterations <= 100, "RcStabilityOptions::max_newton_iterations",
          max_newton_iterations, "1 <= max_newton_iterations <= 100");
}

namespace {

// z = e^{j theta} on the unit circle with T(z) and T'(z).
struct TSample {
  Complex z, t, tp;
};

// Angle of initial sample i of the half circle with m0 intervals (exactly 0 and pi at the ends).
double GridAngle(int i, int m0) { return (i == m0) ? kPi : kPi * i / m0; }

// Bisection levels of each initial interval whose midpoints a UnitCircleTable holds (the
// refinements of the count are mostly 1 or 2 levels deep), and the midpoints per interval: a
// binary tree in heap order (node 1 = midpoint of the interval, nodes 2k, 2k + 1 = midpoints of
// its left and right halves).
constexpr int kTableLevels = 2;
constexpr int kTreeNodes = (1 << kTableLevels) - 1;

// T on |z| = 1 at the initial samples GridAngle(i, m0), i = 0..m0, and at the midpoints of
// the first kTableLevels bisections of each interval (the angles the count's bisection uses).
struct UnitCircleTable {
  std::vector<TSample> base;  // m0 + 1
  std::vector<TSample> tree;  // m0 kTreeNodes: interval i at i kTreeNodes, node k at k - 1
};

// z^D and z^-D at z = e^{j theta} (the delay part of Phi, Psi, which depends on D, not on T).
struct PowerSample {
  Complex zd, zmd;
};
// PowerSample at the initial samples GridAngle(i, m0), i = 0..m0, for one D.
using UnitCirclePowers = std::vector<PowerSample>;

// Characteristic function of the RC loop: Phi(z) = z^D (z - p) - (1 - p) g(z), g = 1 - k z^m2 T(z),
// or Psi = Phi z^-D for |z| >= 1 (no overflow of z^D).
class CharacteristicFunction {
 public:
  // with_scale: Value::scale is computed (the radius search needs it; the count alone does not).
  CharacteristicFunction(const HessenbergForm& T, const RcParameters& rc, bool with_scale)
      : eval_(T), p_(-rc.q.b), a_(rc.q.a), k_(rc.krc), m2_(rc.m2), d_(rc.samples_per_period - rc.m1),
        with_scale_(with_scale) {}

  struct Value {
    Complex f;      // Phi or Psi
    Complex df;     // derivative w.r.t. z
    double scale;   // sum of the magnitudes of the two terms (for "how close to 0"); 0 without with_scale
  };

  // z = r e^{j theta}; zd = z^D passed in to keep the angle exact. known: T(z), T'(z) if
  // already evaluated (from a table), else nullptr. zmd: z^-D (else 1 / zd), inv_z: 1 / z (else
  // divisions by z), both given by the counting path (AtPolar), not by Newton (AtPoint).
  Value At(Complex z, Complex zd, bool psi, const TSample* known, const Complex* zmd_in, const Complex* inv_z) {
    ++evaluations;
    Complex tp;
    Complex t;
    if (known) {
      t = known->t;
      tp = known->tp;
    } else {
      t = eval_.Eval(z, &tp, inv_z != nullptr);  // the counting path gives inv_z
    }
    const Complex zm2 = m2_ == 0 ? Complex(1.0) : std::pow(z, m2_);
    const Complex zm2m1 = m2_ == 0 ? Complex(0.0) : (m2_ == 1 ? Complex(1.0) : std::pow(z, m2_ - 1));
    const Complex g = 1.0 - k_ * zm2 * t;
    const Complex dg = -k_ * (static_cast<double>(m2_) * zm2m1 * t + zm2 * tp);
    Value v;
    v.scale = 0.0;
    if (!psi) {
      const Complex zdm1 = inv_z ? zd * *inv_z : zd / z;
      v.f = zd * (z - p_) - a_ * g;
      v.df = zdm1 * (static_cast<double>(d_ + 1) * z - static_cast<double>(d_) * p_) - a_ * dg;
      if (with_scale_) v.scale = Magnitude(zd * (z - p_)) + Magnitude(a_ * g);
    } else {
      const Complex zmd = zmd_in ? *zmd_in : 1.0 / zd;
      const Complex dgz = static_cast<double>(d_) * g * zmd;
      v.f = (z - p_) - a_ * g * zmd;
      v.df = 1.0 - a_ * (dg * zmd - (inv_z ? dgz * *inv_z : dgz / z));
      if (with_scale_) v.scale = Magnitude(z - p_) + Magnitude(a_ * g * zmd);
    }
    return v;
  }

  // The counting path: z = r e^{j theta} (known->z from a table), z^D and z^-D from known_pow or
  // from one cosine and sine of D theta (z^D as ZToD, z^-D = r^-D e^{-j D theta}), 1 / z as
  // conj(z) / r^2: no complex division (the values differ from AtPoint's in rounding only).
  Value AtPolar(double r, double theta, bool psi, const TSample* known, const PowerSample* known_pow) {
    const Complex z = known ? known->z : std::polar(r, theta);
    const Complex inv_z = std::conj(z) * (1.0 / (r * r));
    const PowerSample pow = known_pow ? *known_pow : Powers(r, theta, d_);
    return At(z, pow.zd, psi, known, &pow.zmd, &inv_z);
  }

  // z^D and z^-D at z = r e^{j theta} from one cosine and sine of D theta: z^D as ZToD
  // (std::polar's arithmetic), z^-D = r^-D e^{-j D theta} (no division; 0 where r^D overflows).
  static PowerSample Powers(double r, double theta, int d) {
    const double angle = static_cast<double>(d) * theta;
    const double c = std::cos(angle), s = std::sin(angle);
    const double rd = std::pow(r, d), rmd = std::pow(r, -d);
    return {Complex(rd * c, rd * s), Complex(rmd * c, -rmd * s)};
  }

  // The Newton path: z^D = pow(z, D), divisions by z^D and z.
  Value AtPoint(Complex z) {
    const bool psi = std::abs(z) >= 1.0;
    return At(z, std::pow(z, d_), psi, nullptr, nullptr, nullptr);
  }

  int D() const { return d_; }
  bool WithScale() const { return with_scale_; }
  // z^D at z = r e^{j theta}, from the polar form (keeps the angle exact).
  Complex ZToD(double r, double theta) const { return ZToD(r, theta, d_); }
  static Complex ZToD(double r, double theta, int d) {
    return std::polar(std::pow(r, d), static_cast<double>(d) * theta);
  }
  long evaluations = 0;

 private:
  ResolventEvaluator eval_;
  double p_, a_, k_;
  int m2_, d_;
  bool with_scale_;
};

struct CircleCount {
  bool decided = false;
  int n_out = 0;          // poles with |z| > r (when decided)
  double theta_min = 0.0;  // angle of the sample closest (relative to scale) to a zero (0 when not tracked)
  double rel_min = std::numeric_limits<double>::infinity();
};

// Initial intervals of the half circle per count for D + m2 and n states of T.
int InitialSamples(const RcStabilityOptions& o, int d, int m2, int n_t) { return o.samples_per_turn * (d + m2 + n_t + 2); }

class Counter {
 public:
  // unit_table: T, T' at GridAngle(i, M0) on |z| = 1, i = 0..M0, or nullptr (evaluated here);
  // unit_powers: z^D, z^-D there, or nullptr.
  Counter(CharacteristicFunction& f, const Eigen::VectorXcd& poles_T, int order, int n_t, int m2,
          const RcStabilityOptions& o, const UnitCircleTable* unit_table, const UnitCirclePowers* unit_powers)
      : f_(f), poles_(poles_T), order_(order), o_(o), m0_(InitialSamples(o, f.D(), m2, n_t)),
        unit_table_(unit_table), unit_powers_(unit_powers), track_closest_(f.WithScale()) {}

  CircleCount Count(double r) {
    CircleCount out;
    psi_ = r >= 1.0;
    r_ = r;
    rel_min_ = std::numeric_limits<double>::infinity();
    theta_min_ = 0.0;
    undecided_ = false;
    long crossings = 0;
    const UnitCircleTable* table = r == 1.0 ? unit_table_ : nullptr;
    const PowerSample* powers = r == 1.0 && unit_powers_ ? unit_powers_->data() : nullptr;
    Sample a = SampleAt(GridAngle(0, m0_), table ? &table->base[0] : nullptr, powers);
    const Complex f_first = a.v.f;
    if (a.v.f == Complex(0.0, 0.0)) undecided_ = true;
    for (int i = 1; i <= m0_ && !undecided_; ++i) {
      Sample b = SampleAt(GridAngle(i, m0_), table ? &table->base[i] : nullptr, powers ? powers + i : nullptr);
      crossings += Segment(a, b, 0, table ? &table->tree[static_cast<size_t>(i - 1) * kTreeNodes] : nullptr, 1);
      a = b;
    }
    out.theta_min = theta_min_;
    out.rel_min = rel_min_;
    if (undecided_) return out;
    // The argument's change over the half circle in units of pi (see CutCrossing).
    const double w = (std::arg(a.v.f) - std::arg(f_first)) / kPi + 2.0 * static_cast<double>(crossings);
    const double wr = std::round(w);
    if (std::abs(w - wr) > 0.25) return out;  // should not happen: f(0), f(pi) are real
    int inside = static_cast<int>(wr) + (psi_ ? f_.D() : 0);
    for (Eigen::Index i = 0; i < poles_.size(); ++i) {
      if (std::abs(poles_(i)) < r) ++inside;
    }
    out.n_out = order_ - inside;
    out.decided = out.n_out >= 0 && out.n_out <= order_;
    return out;
  }

 private:
  struct Sample {
    double theta;
    CharacteristicFunction::Value v;
    double f_abs;       // |F|
    double dtheta_abs;  // |dF/dtheta| = |z F'(z)|
  };

  // known, known_pow: T and z^D at this angle on |z| = 1 from the tables, or nullptr.
  Sample SampleAt(double th, const TSample* known, const PowerSample* known_pow = nullptr) {
    Sample s;
    s.theta = th;
    s.v = f_.AtPolar(r_, th, psi_, known, known_pow);
    s.f_abs = Magnitude(s.v.f);
    s.dtheta_abs = r_ * Magnitude(s.v.df);
    if (track_closest_) {
      const double rel = s.f_abs / s.v.scale;
      if (rel < rel_min_) {
        rel_min_ = rel;
        theta_min_ = th;
      }
    }
    if (!std::isfinite(s.f_abs) || !std::isfinite(s.dtheta_abs)) undecided_ = true;
    return s;
  }

  // Cut crossings (CutCrossing) of the refined samples from a to b, whose principal increments
  // are then the winding increment from a to b; tree: the table's midpoints of the initial
  // interval containing [a, b] (nullptr: none), node: the heap index of [a, b] in that tree.
  long Segment(const Sample& a, const Sample& b, int depth, const TSample* tree, int node) {
    if (undecided_) return 0;
    const double fa = a.f_abs, fb = b.f_abs;
    const double width = b.theta - a.theta;
    const double lip = 2.0 * std::max(a.dtheta_abs, b.dtheta_abs);
    if (lip * width < std::max(fa, fb) && fa > 0.0 && fb > 0.0) {
      return CutCrossing(a.v.f, b.v.f);
    }
    if (depth >= o_.max_refine_depth || width <= 8.0 * std::numeric_limits<double>::epsilon() * kPi) {
      undecided_ = true;
      return 0;
    }
    const bool in_table = tree != nullptr && node <= kTreeNodes;
    const Sample m = SampleAt(0.5 * (a.theta + b.theta), in_table ? &tree[node - 1] : nullptr);
    const TSample* sub = in_table ? tree : nullptr;
    // Heap children inside the table; 0 outside it (deep refinements would overflow 2 node).
    const int left = in_table ? 2 * node : 0;
    return Segment(a, m, depth + 1, sub, left) + Segment(m, b, depth + 1, sub, in_table ? left + 1 : 0);
  }

  CharacteristicFunction& f_;
  const Eigen::VectorXcd& poles_;
  int order_;
  const RcStabilityOptions& o_;
  int m0_;
  const UnitCircleTable* unit_table_;
  const UnitCirclePowers* unit_powers_;
  bool track_closest_;  // theta_min, rel_min of the samples (the radius search's Newton start)
  bool psi_ = false, undecided_ = false;
  double r_ = 1.0, rel_min_ = 0.0, theta_min_ = 0.0;
};

// Eigenvalues of A_T (a dense n x n eigensolver, n low). Throws NumericalError.
Eigen::VectorXcd PolesOf(const sim::StateSpace& T) {
  const int n_t = T.NumStates();
  Eigen::VectorXcd poles_t(n_t);
  if (n_t > 0) {
    Eigen::EigenSolver<Eigen::MatrixXd> es(T.A, false);
    if (es.info() != Eigen::Success) {
      throw NumericalError("eigenvalue iteration did not converge", "ExactStability(T.a)", ErrorValue(n_t));
    }
    poles_t = es.eigenvalues();
  }
  return poles_t;
}

// The checks of ExactStability that do not involve T.
void ValidateStabilityInputs(const RcParameters& rc, const RcStabilityOptions& options) {
  rc.Validate();
  options.Validate();
  Require(rc.samples_per_period - rc.m1 <= 1000000, "samples_per_period", rc.samples_per_period, "N - m1 <= 1e6");
}

// The UnitCircleTable for m0 (the same evaluations as CharacteristicFunction's).
UnitCircleTable MakeUnitCircleTable(const HessenbergForm& hessenberg, int m0) {
  UnitCircleTable table;
  table.base.resize(static_cast<size_t>(m0) + 1);
  table.tree.resize(static_cast<size_t>(m0) * kTreeNodes);
  ResolventEvaluator eval(hessenberg);
  auto sample = [&](double theta, TSample& t) {
    t.z = std::polar(1.0, theta);
    t.t = eval.Eval(t.z, &t.tp, true);
  };
  // Midpoints of [a, b] and its halves, as Counter::Segment bisects.
  auto fill_tree = [&](auto& self, double a, double b, int node, TSample* tree) -> void {
    if (node > kTreeNodes) return;
    const double m = 0.5 * (a + b);
    sample(m, tree[node - 1]);
    self(self, a, m, 2 * node, tree);
    self(self, m, b, 2 * node + 1, tree);
  };
  for (int i = 0; i <= m0; ++i) sample(GridAngle(i, m0), table.base[static_cast<size_t>(i)]);
  for (int i = 1; i <= m0; ++i) {
    fill_tree(fill_tree, GridAngle(i - 1, m0), GridAngle(i, m0), 1, &table.tree[static_cast<size_t>(i - 1) * kTreeNodes]);
  }
  return table;
}

// The UnitCirclePowers for m0 and d (CharacteristicFunction::Powers, as AtPolar without a table).
UnitCirclePowers MakeUnitCirclePowers(int m0, int d) {
  UnitCirclePowers p(static_cast<size_t>(m0) + 1);
  for (int i = 0; i <= m0; ++i) {
    p[static_cast<size_t>(i)] = CharacteristicFunction::Powers(1.0, GridAngle(i, m0), d);
  }
  return p;
}

}  // namespace

struct RcStabilityCache::Impl {
  sim::StateSpace T;        // checked, input delay as states
  Eigen::VectorXcd poles;   // eig(A_T)
  HessenbergForm hessenberg;
  detail::LazyTableMap<int, UnitCircleTable> tables{kMaxTableSamples};  // by M0
  detail::LazyTableMap<std::pair<int, int>, UnitCirclePowers> powers{kMaxTableSamples};  // by (M0, D)

  explicit Impl(const sim::StateSpace& T_in)
      : T(CheckedT(T_in, 0.0, "T")), poles(PolesOf(T)), hessenberg(T) {}

  // The table for m0, or nullptr beyond kMaxTableSamples. Holding the shared_ptr keeps it.
  std::shared_ptr<const UnitCircleTable> Table(int m0) {
    const long size = (static_cast<long>(m0) + 1) + static_cast<long>(m0) * kTreeNodes;
    return tables.Get(m0, size, [&] { return MakeUnitCircleTable(hessenberg, m0); });
  }
  // The powers for m0 and d, or nullptr beyond kMaxTableSamples.
  std::shared_ptr<const UnitCirclePowers> Powers(int m0, int d) {
    return powers.Get({m0, d}, static_cast<long>(m0) + 1, [&] { return MakeUnitCirclePowers(m0, d); });
  }
};

RcStabilityCache::RcStabilityCache(const sim::StateSpace& T) : impl_(std::make_shared<Impl>(T)) {}

long RcStabilityCache::TableSamples() const {
  return impl_ ? impl_->tables.TotalSize() + impl_->powers.TotalSize() : 0;
}

namespace {

// Tolerances of the spectral-radius search of ExactStability (rc_analysis.h, step 2).
// A counting radius within kNearPoleRelTol (relative) of |lambda| for a pole lambda of T would
// put a pole of Phi on the contour: the radius is nudged by one of kRadiusNudges (relative, the
// smallest admissible first) off it.
constexpr double kNearPoleRelTol = 1e-10;
constexpr double kRadiusNudges[] = {0.0, 1e-9, -1e-9, 3e-9, -3e-9, 1e-8, -1e-8};
// The bracket search halves (stable loop) or doubles (unstable) the radius from 1: below
// kSmallestBracketRadius every pole is taken as at 0; beyond kLargestBracketRadius no circle
// encloses the poles (NumericalError).
constexpr double kSmallestBracketRadius = 1e-12;
constexpr double kLargestBracketRadius = 1e12;
// Relative bracket width the bisection reaches before the first Newton attempt (the final
// width is options.radius_rel_tol when that is larger), and the bound on bisection steps.
constexpr double kCoarseRelWidth = 1e-6;
constexpr int kMaxBisections = 200;
// After the fine bisection a Newton root is accepted within kRetryAcceptRelWidth hi of the bracket.
constexpr double kRetryAcceptRelWidth = 1e-6;

// Step 2 of ExactStability: the bracket [lo, hi] of the spectral radius (N_out(lo) >= 1,
// N_out(hi) = 0), its bisection, Newton on Phi and the certificate, over one Counter.
class RadiusSearch {
 public:
  RadiusSearch(CharacteristicFunction& f, Counter& counter, const Eigen::VectorXcd& poles_t,
               const RcStabilityOptions& options)
      : f_(f), counter_(counter), poles_t_(poles_t), options_(options) {}

  // True when r lies on a pole of T (kNearPoleRelTol).
  bool NearPole(double r) const {
    for (Eigen::Index i = 0; i < poles_t_.size(); ++i) {
      if (std::abs(std::abs(poles_t_(i)) - r) <= kNearPoleRelTol * r) return true;
    }
    return false;
  }

  // The count at r nudged off the poles of T (r updated), staying strictly inside (lo_b, hi_b)
  // when those are > 0. False when no nudge is admissible (the bracket sits on a pole of T).
  bool CountAt(double& r, CircleCount* c, double lo_b = 0.0, double hi_b = 0.0) {
    for (double s : kRadiusNudges) {
      const double rr = r * (1.0 + s);
      if ((lo_b > 0.0 && !(rr > lo_b)) || (hi_b > 0.0 && !(rr < hi_b)) || NearPole(rr)) continue;
      r = rr;
      *c = counter_.Count(rr);
      return true;
    }
    return false;
  }

  // CountAt without bounds: some nudge is always admissible (poles_t is finite).
  CircleCount CountFree(double& r) {
    CircleCount c;
    CountAt(r, &c);
    return c;
  }

  // The first bracket from the count c1 at |z| = 1: halving r while no pole lies outside
  // (stable), doubling while one does (unstable). False when every pole is at (or extremely
  // near) 0 (then hi is set, lo = 0). Throws NumericalError beyond kLargestBracketRadius.
  bool Bracket(const CircleCount& c1) {
    if (c1.decided && c1.n_out == 0) {
      hi_ = 1.0;
      for (double r = 0.5;; r *= 0.5) {
        double rr = r;
        const CircleCount c = CountFree(rr);
        if (!c.decided || c.n_out > 0) {
          lo_ = rr;
          c_lo_ = c;
          return true;
        }
        hi_ = rr;
        if (rr < kSmallestBracketRadius) return false;
        r = rr;
      }
    }
    lo_ = 1.0;
    c_lo_ = c1;
    for (double r = 2.0;; r *= 2.0) {
      double rr = r;
      const CircleCount c = CountFree(rr);
      if (c.decided && c.n_out == 0) {
        hi_ = rr;
        return true;
      }
      lo_ = rr;
      c_lo_ = c;
      if (rr > kLargestBracketRadius) {
        throw NumericalError("no circle encloses all closed-loop poles", "ExactStability", ErrorValue(rr));
      }
      r = rr;
    }
  }

  // Bisection of [lo, hi] to hi - lo <= rel hi; stops (on_t_pole) when the bracket sits on a
  // pole of T.
  void BisectTo(double rel) {
    for (int guard = 0; guard < kMaxBisections && hi_ - lo_ > rel * hi_; ++guard) {
      double mid = 0.5 * (lo_ + hi_);
      CircleCount c;
      if (!CountAt(mid, &c, lo_, hi_)) {
        on_t_pole_ = true;
        return;
      }
      if (c.decided && c.n_out == 0) {
        hi_ = mid;
      } else {
        lo_ = mid;
        c_lo_ = c;
      }
    }
  }

  // Newton on Phi (Psi for |z| >= 1) from radius e^{j theta}, steps capped at |z| / (D + 1).
  // True with *root (Im >= 0) when converged within options.max_newton_iterations.
  bool Newton(double radius, double theta, Complex* root) {
    Complex z = std::polar(radius, theta);
    const double max_step = std::abs(z) / (f_.D() + 1.0);
    double last_step = std::numeric_limits<double>::infinity();
    for (int it = 0; it < options_.max_newton_iterations; ++it) {
      const auto v = f_.AtPoint(z);
      if (!(std::abs(v.df) > 0.0)) return false;
      const RcNewtonStep taken = TakeRcNewtonStep(v.f, v.df, max_step, last_step, z);
      if (taken == RcNewtonStep::kFailed) return false;
      if (taken == RcNewtonStep::kConverged) {
        *root = z.imag() < 0.0 ? std::conj(z) : z;
        return true;
      }
    }
    return false;
  }

  // The certificate of a Newton root inside the coarse bracket: N_out(|z*| (1 + tol)) = 0 and
  // N_out(|z*| (1 - tol)) >= 1, tol = options.radius_rel_tol; then [lo, hi] becomes that bracket.
  bool Certify(const Complex& root, double coarse) {
    const double rz = std::abs(root);
    if (!(rz >= lo_ * (1.0 - coarse) && rz <= hi_ * (1.0 + coarse))) return false;
    double r_minus = rz * (1.0 - options_.radius_rel_tol);
    double r_plus = rz * (1.0 + options_.radius_rel_tol);
    const CircleCount cp = CountFree(r_plus);
    const CircleCount cm = CountFree(r_minus);
    if (!(cp.decided && cp.n_out == 0 && (!cm.decided || cm.n_out > 0))) return false;
    lo_ = r_minus;
    hi_ = r_plus;
    return true;
  }

  // Bisection to the coarse bracket, Newton and the certificate; without it (Newton found a pole
  // below the largest, or did not converge) the bisection continues to radius_rel_tol and Newton
  // is retried, accepted inside the bracket (widened by kRetryAcceptRelWidth hi). True with
  // *root when a root was accepted.
  bool Refine(Complex* root) {
    const double coarse = std::max(kCoarseRelWidth, options_.radius_rel_tol);
    BisectTo(coarse);
    if (Newton(0.5 * (lo_ + hi_), c_lo_.theta_min, root) && Certify(*root, coarse)) return true;
    if (on_t_pole_) return false;
    BisectTo(options_.radius_rel_tol);
    return Newton(0.5 * (lo_ + hi_), c_lo_.theta_min, root) && std::abs(*root) >= lo_ - kRetryAcceptRelWidth * hi_ &&
           std::abs(*root) <= hi_ + kRetryAcceptRelWidth * hi_;
  }

  // The radius, the dominant pole and the bracket into out: the accepted root; or, on a pole of
  // T (an unstable pole lambda of T: for large D a root of P lies within ~|lambda|^-D of it, since
  // z^D (z - p) d_T = (1 - p)(d_T - k z^m2 n_T) with |z^D| huge forces d_T(z) ~ 0), that pole;
  // else the bracket midpoint at the angle of the sample closest to a zero.
  void Report(bool certified, const Complex& root, RcStability& out) const {
    out.radius_lo = lo_;
    out.radius_hi = hi_;
    out.newton_converged = certified;
    if (certified) {
      out.dominant_pole = root;
      out.spectral_radius = std::abs(root);
    } else if (on_t_pole_) {
      Eigen::Index best = 0;
      const double mid = 0.5 * (lo_ + hi_);
      for (Eigen::Index i = 1; i < poles_t_.size(); ++i) {
        if (std::abs(std::abs(poles_t_(i)) - mid) < std::abs(std::abs(poles_t_(best)) - mid)) best = i;
      }
      out.dominant_pole = poles_t_(best).imag() < 0.0 ? std::conj(poles_t_(best)) : poles_t_(best);
      out.spectral_radius = std::abs(poles_t_(best));
    } else {
      out.spectral_radius = 0.5 * (lo_ + hi_);
      out.dominant_pole = std::polar(out.spectral_radius, c_lo_.theta_min);
    }
  }

  double Hi() const { return hi_; }

 private:
  CharacteristicFunction& f_;
  Counter& counter_;
  const Eigen::VectorXcd& poles_t_;
  const RcStabilityOptions& options_;
  double lo_ = 0.0, hi_ = 0.0;
  CircleCount c_lo_;
  bool on_t_pole_ = false;
};

// ExactStability after the input checks, from the prepared T (checked, with its poles and
// Hessenberg form) and, optionally (nullptr: evaluated here), the tables of T and of z^D on the
// initial unit-circle samples. Step 1 the count on |z| = 1, step 2 (compute_radius) the radius.
RcStability ExactStabilityPrepared(const sim::StateSpace& T, const Eigen::VectorXcd& poles_t,
                                   const HessenbergForm& hessenberg, const UnitCircleTable* unit_table,
                                   const UnitCirclePowers* unit_powers, const RcParameters& rc,
                                   const RcStabilityOptions& options) {
  const int n_t = T.NumStates();
  CharacteristicFunction f(hessenberg, rc, options.compute_radius);
  Counter counter(f, poles_t, f.D() + 1 + n_t, n_t, rc.m2, options, unit_table, unit_powers);
  RadiusSearch search(f, counter, poles_t, options);

  RcStability out;
  out.order = f.D() + 1 + n_t;
  double r1 = 1.0;
  const CircleCount c1 = search.CountFree(r1);
  // A pole of T on the unit circle (Assumption 2 violated at the margin) leaves the count
  // at |z| = 1 undecidable by the argument principle: reported as undecided (marginal).
  out.decided = c1.decided && !search.NearPole(1.0);
  out.unstable_poles = c1.decided ? c1.n_out : 0;
  out.stable = c1.decided && c1.n_out == 0;
  if (!options.compute_radius) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.spectral_radius = out.radius_lo = out.radius_hi = out.dominant_freq_hz = nan;
    out.dominant_pole = sim::Complex(nan, nan);
  } else if (!search.Bracket(c1)) {  // every pole at (or extremely near) 0
    out.spectral_radius = 0.0;
    out.radius_lo = 0.0;
    out.radius_hi = search.Hi();
    out.dominant_pole = 0.0;
  } else {
    Complex root;
    const bool certified = search.Refine(&root);
    search.Report(certified, root, out);
    out.dominant_freq_hz = std::arg(out.dominant_pole) / (2.0 * kPi * rc.q.sample_time_s);
  }
  out.evaluations = f.evaluations;
  return out;
}

}  // namespace

RcStability ExactStability(const sim::StateSpace& T_in, const RcParameters& rc, const RcStabilityOptions& options) {
  ValidateStabilityInputs(rc, options);
  const sim::StateSpace T = CheckedT(T_in, rc.q.sample_time_s, "T");
  const Eigen::VectorXcd poles_t = PolesOf(T);
  const HessenbergForm hessenberg(T);
  return ExactStabilityPrepared(T, poles_t, hessenberg, nullptr, nullptr, rc, options);
}

RcStability ExactStability(const RcStabilityCache& cache, const RcParameters& rc, const RcStabilityOptions& options) {
  ValidateStabilityInputs(rc, options);
  if (!cache.Valid()) throw InputError("ExactStability with an empty RcStabilityCache", "cache", "empty");
  RcStabilityCache::Impl& c = *cache.impl_;
  RequireSampleTimeOfQ(c.T, rc.q.sample_time_s, "T");
  const int d = rc.samples_per_period - rc.m1;
  const int m0 = InitialSamples(options, d, rc.m2, c.T.NumStates());
  const std::shared_ptr<const UnitCircleTable> table = c.Table(m0);
  const std::shared_ptr<const UnitCirclePowers> powers = c.Powers(m0, d);
  return ExactStabilityPrepared(c.T, c.poles, c.hessenberg, table.get(), powers.get(), rc, options);
}

}  // namespace spm::design
