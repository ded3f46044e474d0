#include "spm/pipeline/progress.h"

#include <fmt/format.h>

#include <cstdio>

namespace spm::pipeline {

Progress::Progress(std::string stage, std::string step, long total, bool quiet)
    : stage_(std::move(stage)), step_(std::move(step)), total_(total), quiet_(quiet),
      start_(std::chrono::steady_clock::now()), last_print_(start_) {}

void Progress::Update(long done) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_print_ < std::chrono::milliseconds(500) && done < total_) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double eta = done > 0 ? elapsed * static_cast<double>(total_ - done) / static_cast<double>(done) : 0.0;
  std::fprintf(stderr, "%s: %s %ld/%ld, %.1f s, ETA %.1f s\n", stage_.c_str(), step_.c_str(), done,
               total_, elapsed, eta);
}

void Progress::Finish() {
  if (quiet_) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s: %s done, %ld in %.2f s\n", stage_.c_str(), step_.c_str(), total_, elapsed);
}

}  // namespace spm::pipeline
