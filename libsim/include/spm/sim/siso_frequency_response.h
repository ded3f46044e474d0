#pragma once
// One SISO model's frequency response at frequencies given one at a time (a bisection, a
// refinement), after one Hessenberg reduction: the evaluator of FrequencyResponseSiso kept.
#include <memory>

#include "spm/sim/state_space.h"

namespace spm::sim {

/// G of a SISO model at single frequencies after one Hessenberg reduction at construction (a
/// class for that state and the solver's scratch): At(w) is FrequencyResponseSiso(sys, [w])(0)
/// bit for bit, without the O(n^3) reduction and the checks of each call. Holds a copy of sys.
/// Not thread-safe (shared scratch): one per thread.
class SisoFrequencyResponse {
 public:
  /// Throws InputError as FrequencyResponseSiso (invalid or non-SISO sys).
  explicit SisoFrequencyResponse(const StateSpace& sys);
  ~SisoFrequencyResponse();
  SisoFrequencyResponse(SisoFrequencyResponse&&) noexcept;
  SisoFrequencyResponse& operator=(SisoFrequencyResponse&&) noexcept;

  /// G(jw) (continuous) or G(e^{jw ts}) e^{-jw ts n_d} (discrete) at one angular frequency w
  /// (rad per the model's time unit). Throws InputError for a non-finite w.
  Complex At(double omega);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spm::sim
