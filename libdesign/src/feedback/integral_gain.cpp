#include "spm/design/feedback/integral_gain.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "spm/design/repetitive/pid.h"
#include "spm/sim/afm_zscan.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

// First trial gain as a fraction of 1 / (T_s G(1)) (the gain whose integral loop would settle
// in one sample on a static plant: far below any K_max of a plant with lag or delay). Each
// doubling that stays stable moves it up; at most kMaxDoublings of them (2^80 ~ 1e24: the
// NumericalError bound of the header).
constexpr double kStartFraction = 1e-6;
constexpr int kMaxDoublings = 80;
// FRF check grid: log-spaced from this fraction of the Nyquist frequency up to it.
constexpr double kCheckLowFraction = 1e-5;
constexpr int kCheckPoints = 20000;

sim::StateSpace LoopAt(const sim::StateSpace& plant, double ki_per_s) {
  PidOptions pid;
  pid.kp = 0.0;
  pid.kd_s = 0.0;
  pid.ki_per_s = ki_per_s;
  pid.sample_time_s = plant.ts_s;
  return sim::TrackingLoop(plant, sim::ErrorFeedbackLaw(PidToStateSpace(pid)));
}

bool StableAt(const sim::StateSpace& plant, double ki_per_s) {
  return sim::SpectralRadius(LoopAt(plant, ki_per_s).A) < 1.0;
}

// Gain margin of L = C G at K_i on the model's FRF (the check of the header).
void AddFrfCheck(const sim::StateSpace& plant, double ki_per_s, IntegralGainDesign& d) {
  PidOptions pid;
  pid.kp = 0.0;
  pid.kd_s = 0.0;
  pid.ki_per_s = ki_per_s;
  pid.sample_time_s = plant.ts_s;
  const sim::StateSpace open = sim::Series(PidToStateSpace(pid), plant);
  const double nyquist_rad = std::numbers::pi / plant.ts_s;
  const sim::Margins m = sim::ComputeMargins(open, sim::LogSpace(kCheckLowFraction * nyquist_rad, nyquist_rad, kCheckPoints));
  d.frf_gain_margin_db = m.gain_margin_db;
  if (m.phase_crossover_rad) d.frf_phase_crossover_hz = *m.phase_crossover_rad / (2.0 * std::numbers::pi);
}

}  // namespace

IntegralGainDesign DesignIntegralGain(const sim::StateSpace& plant, const IntegralGainOptions& options) {
  options.Validate();
  sim::Validate(plant, "DesignIntegralGain: plant");
  Require(plant.IsDiscrete() && plant.NumInputs() == 1 && plant.NumOutputs() == 1, "DesignIntegralGain: plant",
          fmt::format("{} inputs, {} outputs, ts_s {}", plant.NumInputs(), plant.NumOutputs(), plant.ts_s),
          "discrete SISO plant");
  const double rho = sim::SpectralRadius(plant.A);
  Require(rho < 1.0, "DesignIntegralGain: plant", fmt::format("spectral radius {:.9g}", rho),
          "stable plant (an integral loop needs one)");
  const double dc = (plant.C * (Eigen::MatrixXd::Identity(plant.NumStates(), plant.NumStates()) - plant.A)
                                   .partialPivLu()
                                   .solve(plant.B) +
                     plant.D)(0, 0);
  Require(dc > 0.0, "DesignIntegralGain: plant", fmt::format("G(1) = {:.9g}", dc),
          "positive DC gain (positive integral action is then negative feedback)");
  IntegralGainDesign d;
  double lo = 0.0, hi = kStartFraction / (plant.ts_s * dc);
  while (StableAt(plant, hi)) {
    if (++d.iterations > kMaxDoublings) {
      throw NumericalError("no destabilizing integral gain found", "DesignIntegralGain: plant",
                           fmt::format("stable up to K_i = {:.9g} 1/s", hi));
    }
    lo = hi;
    hi *= 2.0;
  }
  if (lo == 0.0) lo = hi / 1024.0;  // the first trial already unstable: search below it
  while (!StableAt(plant, lo)) {
    if (++d.iterations > kMaxDoublings) {
      throw NumericalError("no stabilizing integral gain found", "DesignIntegralGain: plant",
                           fmt::format("unstable down to K_i = {:.9g} 1/s", lo));
    }
    hi = lo;
    lo /= 2.0;
  }
  while (hi - lo > options.rel_tol * hi) {
    const double mid = std::sqrt(lo * hi);
    (StableAt(plant, mid) ? lo : hi) = mid;
    ++d.iterations;
  }
  d.ki_max_per_s = hi;
  d.ki_per_s = hi * std::pow(10.0, -options.gain_margin_db / 20.0);
  d.gain_margin_db = 20.0 * std::log10(d.ki_max_per_s / d.ki_per_s);
  d.spectral_radius = sim::SpectralRadius(LoopAt(plant, d.ki_per_s).A);
  AddFrfCheck(plant, d.ki_per_s, d);
  return d;
}

}  // namespace spm::design
