// Threads that stay: a fixed set of worker threads for a loop that runs
// many short parallel rounds (the Python module's VectorEnv steps its n
// environments at every control step, a millisecond or so each), where
// ParallelFor's new pool per call would cost more than the work.
//
// Run(count, body) calls body(item) for every item in [0, count): item i
// always on thread i % threads, thread 0 being the caller, so per-item state
// (a simulator, a GL context) stays on one thread from round to round. One
// Run at a time: a WorkerThreads is driven from one thread.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace wiser::common {

class WorkerThreads {
 public:
  // `threads` < 1 counts as 1 (no thread is started: Run calls body inline).
  explicit WorkerThreads(int threads);
  ~WorkerThreads();
  WorkerThreads(const WorkerThreads&) = delete;
  WorkerThreads& operator=(const WorkerThreads&) = delete;

  // Returns when every item is done; rethrows the first exception a body
  // threw (the other items still run).
  void Run(std::size_t count, const std::function<void(std::size_t item)>& body);
  int threads() const { return static_cast<int>(threads_.size()) + 1; }

 private:
  void Work(int thread);
  void RunShare(int thread);

  std::mutex mutex_;  // guards everything below but threads_
  std::condition_variable start_, done_;
  const std::function<void(std::size_t)>* body_ = nullptr;
  std::size_t count_ = 0;
  std::uint64_t round_ = 0;  // incremented per Run: a new round for the helpers
  int busy_ = 0;             // helpers still working on this round
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;  // the helpers, threads 1..n-1
};

}  // namespace wiser::common
