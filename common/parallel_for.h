// The thread worker pool of wiser (eval, replay, expert and their
// benches), on a boost::asio::thread_pool.
//
// ParallelFor hands out items in index order to `jobs` workers; each takes the
// next item until none is left, so a worker can keep state (a simulator, a
// renderer, a policy connection) from one item to the next, indexed by its
// worker number. OnEachWorker runs one body on each of N threads at once (for
// benches that measure N workers side by side).
//
// Results must not depend on which worker runs an item: callers seed and store
// per item, never per worker.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>

namespace wiser::common {

// Calls body(worker) once on each of `workers` threads (workers < 1 counts as
// 1), all started together, and returns when all are done. The first exception
// a body threw is rethrown here after every body has returned.
void OnEachWorker(int workers, const std::function<void(int worker)>& body);

// Calls body(worker, item) for every item in [0, count), with min(jobs, count)
// workers numbered 0.. (jobs < 1 counts as 1). Once `stop` (may be null) is
// true, or a body has thrown, no further item is started; the first exception
// a body threw is rethrown here after every worker has finished its current
// item.
void ParallelFor(std::size_t count, int jobs,
                 const std::function<void(int worker, std::size_t item)>& body,
                 const std::atomic<bool>* stop = nullptr);

}  // namespace wiser::common
