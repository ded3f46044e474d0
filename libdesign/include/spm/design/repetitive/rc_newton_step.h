#pragma once
// The Newton step and stop rule shared by the RC root searches: ExactStability's refinement of
// the dominant pole (rc_analysis.cpp) and the predicted-radius path of the z scan
// (feedback/rc_predicted_radius.cpp). One rule, so that both certify the same kind of root.
#include <cmath>
#include <complex>
#include <limits>

namespace spm::design {

/// Newton has converged when the step reaches the rounding floor of Phi (~ (D + 1) eps relative
/// in z^D, i.e. ~ eps in z: kRcNewtonFloorEps eps |z|) or is below kRcNewtonStallRelStep |z| and
/// no longer shrinks by kRcNewtonStallRatio.
inline constexpr double kRcNewtonFloorEps = 8.0;
inline constexpr double kRcNewtonStallRelStep = 1e-13;
inline constexpr double kRcNewtonStallRatio = 0.5;

enum class RcNewtonStep { kContinue, kConverged, kFailed };

/// One step z -= f / df of a Newton iteration on a characteristic function (value f, derivative
/// df at z), the step's modulus capped at max_step (|z| / (D + 1) in the callers: one root
/// spacing). last_step_abs holds the previous step's modulus (infinity before the first) and is
/// updated. Returns kFailed for a non-finite step, kConverged by the rule above, else kContinue.
inline RcNewtonStep TakeRcNewtonStep(std::complex<double> f, std::complex<double> df, double max_step,
                                     double& last_step_abs, std::complex<double>& z) {
  std::complex<double> step = f / df;
  if (!std::isfinite(std::abs(step))) return RcNewtonStep::kFailed;
  if (std::abs(step) > max_step) step *= max_step / std::abs(step);
  z -= step;
  const double as = std::abs(step);
  if (as <= kRcNewtonFloorEps * std::numeric_limits<double>::epsilon() * std::abs(z) ||
      (as <= kRcNewtonStallRelStep * std::abs(z) && as >= kRcNewtonStallRatio * last_step_abs)) {
    return RcNewtonStep::kConverged;
  }
  last_step_abs = as;
  return RcNewtonStep::kContinue;
}

}  // namespace spm::design
