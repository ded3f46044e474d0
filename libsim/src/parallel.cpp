#include "spm/sim/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace spm::sim {

void ParallelFor(long count, int threads, const std::function<void(long)>& job) {
  if (count <= 0) return;
  const long wanted = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  const int workers = static_cast<int>(std::max(1L, std::min(wanted, count)));
  std::atomic<long> next{0};
  std::exception_ptr error;
  std::mutex mu;
  auto work = [&] {
    for (long i = next++; i < count; i = next++) {
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        next = count;  // no further index is handed out
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(workers - 1));
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace spm::sim
