#include "spm/sim/loop_margins.h"

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::sim {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Refinement on a model: each bracket is cut into kZoomPoints log-spaced intervals and the one with
// the crossing kept, kZoomRounds times (all brackets evaluated in one FrequencyResponse call per
// round: one Hessenberg reduction), so a bracket shrinks by 32^4 ~ 1e6 before the final linear
// interpolation (error ~ the square of the bracket's relative width).
constexpr int kZoomPoints = 32;
constexpr int kZoomRounds = 4;

/// L at many frequencies (Hz) at once; empty for points (no refinement).
using Evaluator = LoopResponse;

// Wraps an angle in degrees to (-180, 180].
double WrapDeg(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w <= 0.0) w += 360.0;
  return w - 180.0;
}

// Unwrapped phase of l continuing from the reference value ref_deg (less than 180 deg away).
double PhaseNear(Complex l, double ref_deg) { return ref_deg + WrapDeg(std::arg(l) * kRadToDeg - ref_deg); }

/// A crossing between two frequencies: L and its unwrapped phase at both ends; `target` the phase
/// crossed (deg) for a phase crossover, NaN for a gain crossover (log |L| = 0).
struct Bracket {
  double f_lo, f_hi;
  Complex l_lo, l_hi;
  double phase_lo, phase_hi;
  double target;
  bool IsPhase() const { return !std::isnan(target); }
  double Criterion(Complex l, double phase) const {
    return IsPhase() ? phase - target : std::log(std::abs(l));
  }
  double CriterionLo() const { return Criterion(l_lo, phase_lo); }
  double CriterionHi() const { return Criterion(l_hi, phase_hi); }
};

// Index of sub-point i (1..kZoomPoints-1) of bracket j in a round's frequency vector.
Eigen::Index Sub(size_t j, int i) { return static_cast<Eigen::Index>(j) * (kZoomPoints - 1) + i - 1; }

// Narrows every bracket kZoomRounds times on the model (sub-grids of kZoomPoints intervals).
void Zoom(std::vector<Bracket>& brackets, const Evaluator& eval) {
  if (!eval || brackets.empty()) return;
  const int k = kZoomPoints;
  for (int round = 0; round < kZoomRounds; ++round) {
    Eigen::VectorXd f(static_cast<Eigen::Index>(brackets.size()) * (k - 1));
    for (size_t j = 0; j < brackets.size(); ++j) {
      const Bracket& b = brackets[j];
      for (int i = 1; i < k; ++i) f(Sub(j, i)) = b.f_lo * std::pow(b.f_hi / b.f_lo, static_cast<double>(i) / k);
    }
    const Eigen::VectorXcd l = eval(f);
    for (size_t j = 0; j < brackets.size(); ++j) {
      Bracket& b = brackets[j];
      const bool neg_lo = b.CriterionLo() < 0.0;
      Bracket cur = b;
      for (int i = 1; i <= k; ++i) {
        const bool last = i == k;
        const Complex li = last ? b.l_hi : l(Sub(j, i));
        const double fi = last ? b.f_hi : f(Sub(j, i));
        const double ph = last ? b.phase_hi : PhaseNear(li, cur.phase_lo);
        cur.f_hi = fi, cur.l_hi = li, cur.phase_hi = ph;
        if ((cur.CriterionHi() < 0.0) != neg_lo) break;
        cur.f_lo = fi, cur.l_lo = li, cur.phase_lo = ph;
      }
      b = cur;
    }
  }
}

// The crossing of a bracket by linear interpolation in log f: frequency, |L| and phase there.
struct Crossing {
  double freq_hz, mag, phase_deg;
};
Crossing Interpolate(const Bracket& b) {
  const double c_lo = b.CriterionLo(), c_hi = b.CriterionHi();
  const double t = c_lo / (c_lo - c_hi);
  const double log_mag = (1 - t) * std::log(std::abs(b.l_lo)) + t * std::log(std::abs(b.l_hi));
  return {b.f_lo * std::pow(b.f_hi / b.f_lo, t), std::exp(log_mag), (1 - t) * b.phase_lo + t * b.phase_hi};
}

void RequirePoints(const Eigen::VectorXd& f, const Eigen::VectorXcd& l) {
  Require(f.size() >= 2, "LoopMargins(freq_hz)", f.size(), "at least 2 frequencies");
  Require(l.size() == f.size(), "LoopMargins(loop)", l.size(), "one loop value per frequency");
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    Require(std::isfinite(f(i)) && f(i) > 0.0, "LoopMargins(freq_hz)", f(i), "frequencies > 0 and finite");
    Require(i == 0 || f(i) > f(i - 1), "LoopMargins(freq_hz)", f(i), "strictly increasing frequencies");
    Require(std::isfinite(l(i).real()) && std::isfinite(l(i).imag()) && std::abs(l(i)) > 0.0, "LoopMargins(loop)",
            f(i), "finite nonzero loop values (the frequency given)");
  }
}

// Every gain crossover (|L| = 1) and phase crossover (-180 + 360 k) between neighbouring points.
std::vector<Bracket> FindBrackets(const Eigen::VectorXd& f, const Eigen::VectorXcd& l, const Eigen::VectorXd& phase) {
  std::vector<Bracket> out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::Index i = 0; i + 1 < f.size(); ++i) {
    const Bracket gain{f(i), f(i + 1), l(i), l(i + 1), phase(i), phase(i + 1), nan};
    if ((gain.CriterionLo() < 0.0) != (gain.CriterionHi() < 0.0)) out.push_back(gain);
    const double k_lo = std::floor((phase(i) + 180.0) / 360.0), k_hi = std::floor((phase(i + 1) + 180.0) / 360.0);
    if (k_lo != k_hi) {
      Bracket ph = gain;
      ph.target = -180.0 + 360.0 * std::max(k_lo, k_hi);
      out.push_back(ph);
    }
  }
  return out;
}

// The worst margins over the crossings.
void AddCrossing(const Bracket& b, LoopMargins& m) {
  const Crossing c = Interpolate(b);
  if (b.IsPhase()) {
    const double gm_db = -20.0 * std::log10(c.mag);
    ++m.phase_crossovers;
    if (!m.gain_margin_db || gm_db < *m.gain_margin_db) {
      m.gain_margin_db = gm_db;
      m.phase_crossover_hz = c.freq_hz;
    }
    return;
  }
  const double pm = WrapDeg(180.0 + c.phase_deg);
  const double dm = pm <= 0.0 ? 0.0 : pm / kRadToDeg / (2.0 * std::numbers::pi * c.freq_hz);
  ++m.gain_crossovers;
  if (!m.phase_margin_deg || pm < *m.phase_margin_deg) {
    m.phase_margin_deg = pm;
    m.gain_crossover_hz = c.freq_hz;
  }
  if (!m.delay_margin_s || dm < *m.delay_margin_s) m.delay_margin_s = dm;
}

LoopMargins ComputeLoopMargins(const Eigen::VectorXd& f, const Eigen::VectorXcd& l, const Evaluator& eval) {
  RequirePoints(f, l);
  LoopMargins m;
  std::vector<Bracket> brackets = FindBrackets(f, l, UnwrappedPhaseDeg(l));
  Zoom(brackets, eval);
  for (const Bracket& b : brackets) AddCrossing(b, m);
  m.peak_sensitivity_db = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double s_db = -20.0 * std::log10(std::abs(1.0 + l(i)));
    if (s_db > m.peak_sensitivity_db) {
      m.peak_sensitivity_db = s_db;
      m.peak_sensitivity_hz = f(i);
    }
  }
  return m;
}

}  // namespace

LoopMargins LoopMarginsFromPoints(const Eigen::VectorXd& freq_hz, const Eigen::VectorXcd& loop) {
  return ComputeLoopMargins(freq_hz, loop, nullptr);
}

LoopMargins LoopMarginsOfResponse(const LoopResponse& loop, const Eigen::VectorXd& freq_hz) {
  Require(static_cast<bool>(loop), "LoopMarginsOfResponse(loop)", "empty", "a loop response function");
  const Eigen::VectorXcd l_all = loop(freq_hz);
  Require(l_all.size() == freq_hz.size(), "LoopMarginsOfResponse(loop)", l_all.size(), "one loop value per frequency");
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < l_all.size(); ++i) {
    const bool usable = std::isfinite(l_all(i).real()) && std::isfinite(l_all(i).imag()) && std::abs(l_all(i)) > 0.0;
    if (usable) keep.push_back(i);
  }
  Eigen::VectorXd f(static_cast<Eigen::Index>(keep.size()));
  Eigen::VectorXcd l(static_cast<Eigen::Index>(keep.size()));
  for (size_t k = 0; k < keep.size(); ++k) {
    f(static_cast<Eigen::Index>(k)) = freq_hz(keep[k]);
    l(static_cast<Eigen::Index>(k)) = l_all(keep[k]);
  }
  LoopMargins m = ComputeLoopMargins(f, l, loop);
  m.excluded_points = static_cast<int>(freq_hz.size() - f.size());
  return m;
}

LoopMargins LoopMarginsOfModel(const StateSpace& loop, const Eigen::VectorXd& freq_hz) {
  Validate(loop, "LoopMarginsOfModel(loop)");
  Require(loop.NumInputs() == 1 && loop.NumOutputs() == 1, "LoopMarginsOfModel(loop)",
          std::to_string(loop.NumInputs()) + "x" + std::to_string(loop.NumOutputs()), "SISO loop");
  return LoopMarginsOfResponse(
      [&loop](const Eigen::VectorXd& f_hz) { return FrequencyResponseSiso(loop, 2.0 * std::numbers::pi * f_hz); },
      freq_hz);
}

LoopMargins LoopMarginsOfSeries(const StateSpace& g1, const StateSpace& g2, const Eigen::VectorXd& freq_hz) {
  for (const StateSpace* g : {&g1, &g2}) {
    Validate(*g, "LoopMarginsOfSeries");
    Require(g->NumInputs() == 1 && g->NumOutputs() == 1, "LoopMarginsOfSeries",
            std::to_string(g->NumInputs()) + "x" + std::to_string(g->NumOutputs()), "SISO models");
  }
  RequireSameSampleTime(g1, g2, "LoopMarginsOfSeries");
  return LoopMarginsOfResponse(
      [&g1, &g2](const Eigen::VectorXd& f_hz) -> Eigen::VectorXcd {
        const Eigen::VectorXd w = 2.0 * std::numbers::pi * f_hz;
        return FrequencyResponseSiso(g2, w).cwiseProduct(FrequencyResponseSiso(g1, w));
      },
      freq_hz);
}

bool MarginsViolated(const LoopMargins& margins, double peak_sensitivity_limit_db) {
  return (margins.phase_margin_deg && *margins.phase_margin_deg <= 0.0) ||
         (margins.gain_margin_db && *margins.gain_margin_db <= 0.0) ||
         margins.peak_sensitivity_db > peak_sensitivity_limit_db;
}

double WindingAboutMinusOne(const Eigen::VectorXcd& loop) {
  Require(loop.size() >= 2, "WindingAboutMinusOne(loop)", loop.size(), "at least 2 points");
  double turns = 0.0;
  for (Eigen::Index i = 0; i < loop.size(); ++i) {
    const Complex d = 1.0 + loop(i);
    Require(std::isfinite(d.real()) && std::isfinite(d.imag()) && std::abs(d) > 0.0, "WindingAboutMinusOne(loop)", i,
            "finite points off L = -1 (the index given)");
    if (i > 0) turns += std::arg(d / (1.0 + loop(i - 1))) / (2.0 * std::numbers::pi);
  }
  return turns;
}

}  // namespace spm::sim
