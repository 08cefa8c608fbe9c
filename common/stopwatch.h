// A monotonic stopwatch for the timings wiser records and prints (episode
// wall time, policy latency, bench figures). Header-only; one per thread.
#pragma once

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

}  // namespace wiser::common
