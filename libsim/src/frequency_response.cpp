#include "spm/sim/frequency_response.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/siso_frequency_response.h"

namespace spm::sim {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Evaluates G at single frequencies after one Hessenberg reduction A = Q H Q^T:
// G(s) = D + (C Q) (sI - H)^-1 (Q^T B).
class FrfEvaluator {
 public:
  explicit FrfEvaluator(const StateSpace& sys) : sys_(sys), n_(sys.NumStates()) {
    if (n_ > 0) {
      Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(sys.A);
      H_ = hd.matrixH();
      minus_h_ = -H_.cast<Complex>();
      const Eigen::MatrixXd Q = hd.matrixQ();
      Bt_ = (Q.transpose() * sys.B).cast<Complex>();
      Ct_ = (sys.C * Q).cast<Complex>();
    }
    W_.resize(n_, n_);
    X_.resize(n_, sys.NumInputs());
  }

  Eigen::MatrixXcd Eval(double omega) {
    Complex s(0.0, omega);
    Complex delay(1.0, 0.0);
    if (sys_.IsDiscrete()) {
      s = std::polar(1.0, omega * sys_.ts_s);
      delay = std::polar(1.0, -omega * sys_.ts_s * sys_.input_delay_samples);
    }
    Eigen::MatrixXcd G = sys_.D.cast<Complex>();
    if (n_ > 0) {
      SolveShiftedHessenberg(s);
      G.noalias() += Ct_ * X_;
    }
    if (sys_.input_delay_samples != 0) G *= delay;
    return G;
  }

 private:
  // Solves (sI - H) X = Bt. Eigen has no solver that exploits Hessenberg structure (its LU
  // would cost O(n^3) per frequency), so this is Gaussian elimination with partial pivoting
  // restricted to the one subdiagonal: at step k only rows k and k+1 can be swapped and only
  // row k+1 is updated, O(n^2) per frequency (plus O(n^2 m) for the right-hand sides).
  // A zero pivot (s exactly an eigenvalue) gives infinite entries.
  void SolveShiftedHessenberg(Complex s) {
    const int n = n_;
    const int m = static_cast<int>(Bt_.cols());
    W_ = minus_h_;
    W_.diagonal().array() += s;
    X_ = Bt_;
    for (int k = 0; k + 1 < n; ++k) {
      if (std::abs(W_(k + 1, k)) > std::abs(W_(k, k))) {
        for (int j = k; j < n; ++j) std::swap(W_(k, j), W_(k + 1, j));
        for (int j = 0; j < m; ++j) std::swap(X_(k, j), X_(k + 1, j));
      }
      if (W_(k, k) == Complex(0.0, 0.0)) continue;  // column already zero below the diagonal
      const Complex l = W_(k + 1, k) / W_(k, k);
      W_(k + 1, k) = 0.0;
      for (int j = k + 1; j < n; ++j) W_(k + 1, j) -= l * W_(k, j);
      for (int j = 0; j < m; ++j) X_(k + 1, j) -= l * X_(k, j);
    }
    for (int j = 0; j < m; ++j) {
      for (int i = n - 1; i >= 0; --i) {
        Complex acc = X_(i, j);
        for (int l = i + 1; l < n; ++l) acc -= W_(i, l) * X_(l, j);
        if (W_(i, i) == Complex(0.0, 0.0)) {
          const double inf = std::numeric_limits<double>::infinity();
          X_(i, j) = Complex(inf, inf);
        } else {
          X_(i, j) = acc / W_(i, i);
        }
      }
    }
  }

  const StateSpace& sys_;
  int n_;
  Eigen::MatrixXd H_;
  Eigen::MatrixXcd minus_h_, Bt_, Ct_, W_, X_;
};

void RequireFiniteOmega(const Eigen::VectorXd& omega, const char* where) {
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    if (!std::isfinite(omega(i))) {
      throw InputError("non-finite frequency", fmt::format("{}[{}]", where, i), ErrorValue(omega(i)));
    }
  }
}

void RequireSiso(const StateSpace& sys, const char* where) {
  if (sys.NumInputs() != 1 || sys.NumOutputs() != 1) {
    throw InputError("a SISO model is needed", where,
                     fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()));
  }
}

void RequireIncreasingPositiveGrid(const Eigen::VectorXd& omega, const char* where) {
  RequireFiniteOmega(omega, where);
  if (omega.size() < 2) {
    throw InputError("Violated constraint: at least 2 frequencies", where, ErrorValue(omega.size()));
  }
  if (!(omega(0) > 0.0)) {
    throw InputError("Violated constraint: frequencies > 0", fmt::format("{}[0]", where), ErrorValue(omega(0)));
  }
  for (Eigen::Index i = 1; i < omega.size(); ++i) {
    if (!(omega(i) > omega(i - 1))) {
      throw InputError("Violated constraint: frequencies strictly increasing",
                       fmt::format("{}[{}]", where, i), ErrorValue(omega(i)));
    }
  }
}

// Wraps an angle in degrees to (-180, 180].
double WrapDeg(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w <= 0.0) w += 360.0;
  return w - 180.0;
}

// Bisection of a sign change of f(w) on [lo, hi] in log frequency. f(lo) and f(hi) of opposite
// sign (or zero). Stops at relative width kBisectionRelWidth.
template <class F>
double Bisect(F&& f, double lo, double hi) {
  // 4 ulp of relative width: further halving does not change the frequency in double.
  constexpr double kBisectionRelWidth = 1e-15;
  double flo = f(lo);
  if (flo == 0.0) return lo;
  for (int it = 0; it < 200 && (hi - lo) > kBisectionRelWidth * hi; ++it) {
    const double mid = std::sqrt(lo * hi);
    const double fm = f(mid);
    if (fm == 0.0) return mid;
    if ((fm > 0.0) == (flo > 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// Phase (deg) of L(jw) at a point w between grid points i and i+1, on the branch nearest the
// unwrapped grid phase interpolated linearly in log w.
double BranchPhaseDeg(Complex value, double w, const Eigen::VectorXd& omega, const Eigen::VectorXd& phase,
                      Eigen::Index i) {
  const double t = std::log(w / omega(i)) / std::log(omega(i + 1) / omega(i));
  const double ref = phase(i) + t * (phase(i + 1) - phase(i));
  const double raw = std::arg(value) * kRadToDeg;
  return raw + 360.0 * std::round((ref - raw) / 360.0);
}

// Crossings of the unwrapped phase with target (+ 360 k for every integer k when modulo360).
std::vector<double> FindPhaseCrossings(const StateSpace& sys, const Eigen::VectorXd& omega,
                                       double target_deg, bool modulo360) {
  FrfEvaluator eval(sys);
  Eigen::VectorXcd resp(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) resp(i) = eval.Eval(omega(i))(0, 0);
  const Eigen::VectorXd phase = UnwrappedPhaseDeg(resp);
  std::vector<double> out;
  for (Eigen::Index i = 0; i + 1 < omega.size(); ++i) {
    // Level crossed between i and i+1 (the nearest level to phase(i) in the direction of travel).
    double level = target_deg;
    if (modulo360) {
      const double lo = std::min(phase(i), phase(i + 1)), hi = std::max(phase(i), phase(i + 1));
      level = target_deg + 360.0 * std::ceil((lo - target_deg) / 360.0);
      if (level > hi) continue;
    }
    const double f0 = phase(i) - level, f1 = phase(i + 1) - level;
    const bool crosses = (f0 == 0.0) || ((f0 > 0.0) != (f1 > 0.0) && f1 != 0.0);
    if (!crosses) continue;
    auto f = [&](double w) { return BranchPhaseDeg(eval.Eval(w)(0, 0), w, omega, phase, i) - level; };
    out.push_back(Bisect(f, omega(i), omega(i + 1)));
  }
  return out;
}

}  // namespace

std::vector<Eigen::MatrixXcd> FrequencyResponse(const StateSpace& sys, const Eigen::VectorXd& omega) {
  Validate(sys, "FrequencyResponse(sys)");
  RequireFiniteOmega(omega, "FrequencyResponse(omega)");
  FrfEvaluator eval(sys);
  std::vector<Eigen::MatrixXcd> out;
  out.reserve(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) out.push_back(eval.Eval(omega(i)));
  return out;
}

Eigen::VectorXcd FrequencyResponseSiso(const StateSpace& sys, const Eigen::VectorXd& omega) {
  Validate(sys, "FrequencyResponseSiso(sys)");
  RequireSiso(sys, "FrequencyResponseSiso(sys)");
  RequireFiniteOmega(omega, "FrequencyResponseSiso(omega)");
  FrfEvaluator eval(sys);
  Eigen::VectorXcd out(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) out(i) = eval.Eval(omega(i))(0, 0);
  return out;
}

struct SisoFrequencyResponse::Impl {
  StateSpace sys;
  FrfEvaluator eval;
  explicit Impl(const StateSpace& s) : sys(s), eval(sys) {}
};

SisoFrequencyResponse::SisoFrequencyResponse(const StateSpace& sys) {
  Validate(sys, "SisoFrequencyResponse(sys)");
  RequireSiso(sys, "SisoFrequencyResponse(sys)");
  impl_ = std::make_unique<Impl>(sys);
}
SisoFrequencyResponse::~SisoFrequencyResponse() = default;
SisoFrequencyResponse::SisoFrequencyResponse(SisoFrequencyResponse&&) noexcept = default;
SisoFrequencyResponse& SisoFrequencyResponse::operator=(SisoFrequencyResponse&&) noexcept = default;

Complex SisoFrequencyResponse::At(double omega) {
  if (!std::isfinite(omega)) throw InputError("non-finite frequency", "SisoFrequencyResponse::At(omega)", ErrorValue(omega));
  return impl_->eval.Eval(omega)(0, 0);
}

Eigen::VectorXd UnwrappedPhaseDeg(const Eigen::VectorXcd& response) {
  Eigen::VectorXd out(response.size());
  double prev = 0.0, offset = 0.0;
  for (Eigen::Index i = 0; i < response.size(); ++i) {
    const double raw = std::arg(response(i));
    if (i > 0) {
      const double d = raw + offset - prev;
      offset -= 2.0 * std::numbers::pi * std::round(d / (2.0 * std::numbers::pi));
    }
    prev = raw + offset;
    out(i) = prev * kRadToDeg;
  }
  return out;
}

Margins ComputeMargins(const StateSpace& loop, const Eigen::VectorXd& omega) {
  Validate(loop, "ComputeMargins(loop)");
  RequireSiso(loop, "ComputeMargins(loop)");
  RequireIncreasingPositiveGrid(omega, "ComputeMargins(omega)");
  Margins m;
  FrfEvaluator eval(loop);
  Eigen::VectorXcd resp(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) resp(i) = eval.Eval(omega(i))(0, 0);
  const Eigen::VectorXd phase = UnwrappedPhaseDeg(resp);
  // Gain crossover: first sign change of log|L|.
  for (Eigen::Index i = 0; i + 1 < omega.size(); ++i) {
    const double f0 = std::log(std::abs(resp(i))), f1 = std::log(std::abs(resp(i + 1)));
    if (!((f0 == 0.0) || ((f0 > 0.0) != (f1 > 0.0) && f1 != 0.0))) continue;
    auto f = [&](double w) { return std::log(std::abs(eval.Eval(w)(0, 0))); };
    const double wc = Bisect(f, omega(i), omega(i + 1));
    const double ph = BranchPhaseDeg(eval.Eval(wc)(0, 0), wc, omega, phase, i);
    m.gain_crossover_rad = wc;
    m.phase_margin_deg = WrapDeg(ph + 180.0);
    break;
  }
  // Phase crossover: first crossing of -180 deg (mod 360).
  const std::vector<double> pc = FindPhaseCrossings(loop, omega, -180.0, true);
  if (!pc.empty()) {
    m.phase_crossover_rad = pc.front();
    m.gain_margin_db = -20.0 * std::log10(std::abs(eval.Eval(pc.front())(0, 0)));
  }
  return m;
}

std::vector<double> PhaseCrossings(const StateSpace& sys, const Eigen::VectorXd& omega, double phase_deg) {
  Validate(sys, "PhaseCrossings(sys)");
  RequireSiso(sys, "PhaseCrossings(sys)");
  RequireIncreasingPositiveGrid(omega, "PhaseCrossings(omega)");
  Require(std::isfinite(phase_deg), "PhaseCrossings(phase_deg)", phase_deg, "phase_deg finite");
  return FindPhaseCrossings(sys, omega, phase_deg, false);
}

std::vector<double> MagnitudeCrossings(const StateSpace& sys, const Eigen::VectorXd& omega, double level,
                                       const StateSpace* divisor) {
  Validate(sys, "MagnitudeCrossings(sys)");
  RequireSiso(sys, "MagnitudeCrossings(sys)");
  if (divisor) {
    Validate(*divisor, "MagnitudeCrossings(divisor)");
    RequireSiso(*divisor, "MagnitudeCrossings(divisor)");
    Require((divisor->ts_s == 0.0) == (sys.ts_s == 0.0), "MagnitudeCrossings(divisor)", divisor->ts_s,
            "same time domain as sys");
  }
  RequireIncreasingPositiveGrid(omega, "MagnitudeCrossings(omega)");
  Require(std::isfinite(level) && level > 0.0, "MagnitudeCrossings(level)", level, "level > 0 and finite");
  FrfEvaluator num(sys);
  std::optional<FrfEvaluator> den;
  if (divisor) den.emplace(*divisor);
  // log |G / H| - log level: a sign change brackets a crossing.
  auto f = [&](double w) {
    const double g = std::abs(num.Eval(w)(0, 0)), h = den ? std::abs(den->Eval(w)(0, 0)) : 1.0;
    return std::log(g) - std::log(h) - std::log(level);
  };
  std::vector<double> out;
  double f0 = f(omega(0));
  for (Eigen::Index i = 0; i + 1 < omega.size(); ++i) {
    const double f1 = f(omega(i + 1));
    if (f0 == 0.0 || ((f0 > 0.0) != (f1 > 0.0) && f1 != 0.0)) out.push_back(Bisect(f, omega(i), omega(i + 1)));
    f0 = f1;
  }
  return out;
}

Eigen::VectorXd MagnitudeDb(const Eigen::VectorXcd& response) {
  Eigen::VectorXd out(response.size());
  for (Eigen::Index i = 0; i < response.size(); ++i) out(i) = 20.0 * std::log10(std::abs(response(i)));
  return out;
}

std::optional<double> BandwidthRad(const StateSpace& sys, const Eigen::VectorXd& omega) {
  Validate(sys, "BandwidthRad(sys)");
  RequireSiso(sys, "BandwidthRad(sys)");
  const double dc = std::abs(DcGain(sys)(0, 0));
  const std::vector<double> c = MagnitudeCrossings(sys, omega, dc / std::sqrt(2.0));
  if (c.empty()) return std::nullopt;
  return c.front();
}

Eigen::VectorXd LogSpace(double lo, double hi, int n) {
  Require(std::isfinite(lo) && lo > 0.0, "LogSpace(lo)", lo, "lo > 0 and finite");
  Require(std::isfinite(hi) && hi > lo, "LogSpace(hi)", hi, "hi > lo and finite");
  Require(n >= 2, "LogSpace(n)", n, "n >= 2");
  Eigen::VectorXd out(n);
  const double a = std::log10(lo), b = std::log10(hi);
  for (int i = 0; i < n; ++i) out(i) = std::pow(10.0, a + (b - a) * i / (n - 1));
  out(0) = lo;
  out(n - 1) = hi;
  return out;
}

}  // namespace spm::sim
