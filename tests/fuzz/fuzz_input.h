#pragma once
// Shared scaffolding of the libFuzzer targets (`make fuzz`, tests/fuzz/README.md): the readers
// under test take file paths, so each input is written to one per-process scratch file; the
// contract checked is that bad input ends in spm::InputError (exit 2 in a stage) or
// spm::NumericalError (exit 1), never another exception, a crash or a sanitizer report.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include "spm/sim/errors.h"

namespace spm::fuzz {

/// Writes `data` to /tmp/spm_fuzz_<pid><suffix> and returns the path.
inline std::string WriteScratch(const uint8_t* data, size_t size, const std::string& suffix) {
  const std::string path = "/tmp/spm_fuzz_" + std::to_string(::getpid()) + suffix;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                 static_cast<std::streamsize>(size));
  return path;
}

/// Runs `body`; the stage's error types are accepted outcomes, any other exception aborts (the
/// stage would report it as an internal error, which bad input must never cause).
template <class F>
void ExpectCleanOutcome(F&& body) {
  try {
    body();
  } catch (const InputError&) {
  } catch (const NumericalError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: unexpected exception: %s\n", e.what());
    std::abort();
  }
}

}  // namespace spm::fuzz
