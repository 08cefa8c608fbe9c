// A monotonic stopwatch for the timings wiser records and prints (episode
// wall time, policy latency, bench figures). Header-only; one per thread.
#pragma once

#include <time.h>

#include <chrono>

namespace wiser::common {

class Stopwatch {
 public:
  using Clock = std::chrono::steady_clock;

  Stopwatch() : start_(Clock::now()) {}
  void Restart() { start_ = Clock::now(); }
  // Time since construction or the last Restart().
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  double milliseconds() const { return 1e3 * seconds(); }

 private:
  Clock::time_point start_;
};

// CPU time the calling thread has used, in seconds: beside wall time in
// benches, since it moves less when other processes share the cores.
inline double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace wiser::common
