// sim::ParallelFor, the project's one thread pool: every index exactly once for any thread count,
// and a job's exception carried back to the caller instead of terminating the process.
#include "spm/sim/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <stdexcept>
#include <vector>

#include "spm/sim/errors.h"

namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnceForAnyThreadCount) {
  for (int threads : {0, 1, 2, 7}) {
    constexpr long kCount = 1000;
    std::vector<std::atomic<int>> runs(kCount);
    spm::sim::ParallelFor(kCount, threads, [&](long i) { ++runs[static_cast<size_t>(i)]; });
    for (long i = 0; i < kCount; ++i) EXPECT_EQ(runs[static_cast<size_t>(i)].load(), 1) << "index " << i << ", " << threads;
  }
}

TEST(ParallelFor, ResultsWrittenBySlotDoNotDependOnTheThreadCount) {
  auto squares = [](int threads) {
    std::vector<double> out(257);
    spm::sim::ParallelFor(static_cast<long>(out.size()), threads,
                          [&](long i) { out[static_cast<size_t>(i)] = 0.5 * static_cast<double>(i * i); });
    return out;
  };
  EXPECT_EQ(squares(1), squares(4));
  EXPECT_EQ(squares(1)[16], 128.0);
}

TEST(ParallelFor, AJobsExceptionReachesTheCallerWithItsTypeAndStopsTheHandingOut) {
  std::atomic<long> ran{0};
  try {
    spm::sim::ParallelFor(100000, 4, [&](long i) {
      ++ran;
      if (i == 37) throw spm::InputError("bad point", "job", "37");
      // Jobs of some length, as the sweeps' are: without the stop the other workers would need
      // seconds for the rest; with it they end within the few jobs already handed out.
      if (i > 37) std::this_thread::sleep_for(std::chrono::microseconds(100));
    });
    FAIL() << "no exception";
  } catch (const spm::InputError& e) {
    EXPECT_EQ(e.Value(), "37");
  }
  // Indices after the failure are no longer handed out (a few may already be running).
  EXPECT_LT(ran.load(), 100000);
}

TEST(ParallelFor, RunsNothingForAnEmptyRange) {
  bool ran = false;
  spm::sim::ParallelFor(0, 3, [&](long) { ran = true; });
  spm::sim::ParallelFor(-5, 3, [&](long) { ran = true; });
  EXPECT_FALSE(ran);
}

}  // namespace
