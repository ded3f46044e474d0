#pragma once
// Progress on stderr for long work (conventions.md): "spm-preview: sweep x 12/60, 0.4 s, ETA 1.6 s",
// at most a few lines per second, and a summary line on Finish(). Silent when quiet.
#include <chrono>
#include <string>

namespace spm::pipeline {

class Progress {
 public:
  Progress(std::string stage, std::string step, long total, bool quiet);
  /// Reports that `done` of `total` units are finished (thread-safe enough for a counter
  /// updated by one thread; call from the coordinating thread).
  void Update(long done);
  /// Prints "<stage>: <step> done, N units in T s".
  void Finish();

 private:
  std::string stage_, step_;
  long total_;
  bool quiet_;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace spm::pipeline
