// Progress of a long command on stderr, shared by `wiser eval`, `wiser
// expert`, `wiser demos` and replay verification (`wiser replay`, `wiser
// leaderboard`).
//
// On a terminal one line is redrawn in place (bar, count, rate, ETA, the
// caller's detail), at most ten times a second. When stderr is a file or a
// pipe (a CI log, `2> log`), whole lines are printed instead, one per tenth of
// the work or per minute, whichever comes first, so a log of a long run stays
// short and readable.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <mutex>
#include <string>

namespace wiser::benchmark {

class Progress {
 public:
  // `label` starts every line ("eval", "demos"); `total` counts all the
  // work, `already_done` what an earlier run finished (shown in the count,
  // left out of the rate). `stream` is for tests; `interactive` -1 asks
  // isatty(stream).
  Progress(std::string label, std::size_t total, std::size_t already_done = 0,
           std::FILE* stream = stderr, int interactive = -1);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // `done` items of this run are finished; `detail` is appended
  // ("3 success, 0 errors"). Thread-safe.
  void Update(std::size_t done, const std::string& detail = "");
  // A line of its own (a warning, an error) that does not garble the
  // redrawn line. Thread-safe.
  void Message(const std::string& line);
  // The final state, always printed, and the line ended. Idempotent.
  void Finish();

 private:
  void Print(bool final);

  std::string label_;
  std::size_t total_, already_done_;
  std::FILE* stream_;
  bool interactive_;
  std::chrono::steady_clock::time_point start_, last_print_;
  std::size_t done_ = 0, last_printed_done_ = 0;
  std::string detail_;
  bool line_open_ = false, finished_ = false, printed_once_ = false;
  std::mutex mutex_;
};

}  // namespace wiser::benchmark
