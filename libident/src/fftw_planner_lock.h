#pragma once
// Internal to libident: FFTW's planner (plan creation and destruction) is not thread-safe; every
// fftw_plan_* / fftw_destroy_plan call of the library holds this one mutex (fftw_execute does not
// need it).
#include <mutex>

namespace spm::ident::detail {

/// The one mutex of the library around FFTW's planner (an inline function: one instance).
inline std::mutex& FftwPlanMutex() {
  static std::mutex m;
  return m;
}

}  // namespace spm::ident::detail
