#pragma once
// The one thread pool of the project: a parallel loop over independent indices whose workers
// carry their exceptions back to the caller.
#include <functional>

namespace spm::sim {

/// Runs job(i) for i = 0..count-1 on `threads` workers (0 = std::thread::hardware_concurrency();
/// never more than count; the calling thread is one of them). Each index is run exactly once,
/// handed out in increasing order; a job that writes its result to slot i gives results that do
/// not depend on the thread count. The first exception a job throws stops the handing out of
/// further indices (jobs already running finish) and is rethrown to the caller once every worker
/// has joined: an exception never reaches std::terminate. count <= 0 runs nothing.
void ParallelFor(long count, int threads, const std::function<void(long)>& job);

}  // namespace spm::sim
