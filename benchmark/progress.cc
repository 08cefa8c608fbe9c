#include "benchmark/progress.h"

#include <unistd.h>

#include <algorithm>

namespace wiser::benchmark {
namespace {

using Clock = std::chrono::steady_clock;

constexpr auto kRedrawInterval = std::chrono::milliseconds(100);
constexpr auto kLogInterval = std::chrono::seconds(60);

std::string FormatSeconds(double s) {
  char buffer[32];
  if (s < 90) {
    std::snprintf(buffer, sizeof buffer, "%.0f s", s);
  } else if (s < 5400) {
    std::snprintf(buffer, sizeof buffer, "%.1f min", s / 60);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.1f h", s / 3600);
  }
  return buffer;
}

}  // namespace

Progress::Progress(std::string label, std::size_t total, std::size_t already_done,
                   std::FILE* stream, int interactive)
    : label_(std::move(label)),
      total_(total),
      already_done_(std::min(already_done, total)),
      stream_(stream),
      interactive_(interactive < 0 ? isatty(fileno(stream)) != 0 : interactive != 0),
      start_(Clock::now()),
      last_print_(start_) {}

void Progress::Update(std::size_t done, const std::string& detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  done_ = done;
  detail_ = detail;
  const auto now = Clock::now();
  const std::size_t this_run = total_ - already_done_;  // what this run has to do
  const bool last = done_ >= this_run;
  if (interactive_) {
    if (printed_once_ && now - last_print_ < kRedrawInterval && !last) return;
  } else {
    const std::size_t tenth = std::max<std::size_t>(1, this_run / 10);
    if (done_ < last_printed_done_ + tenth && !last && now - last_print_ < kLogInterval) return;
  }
  Print(last);  // the last item's line gives the elapsed time
  last_print_ = now;
  last_printed_done_ = done_;
}

void Progress::Message(const std::string& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (line_open_) std::fputc('\n', stream_);
  line_open_ = false;
  std::fprintf(stream_, "%s\n", line.c_str());
  std::fflush(stream_);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  // A log already holding the last count needs no repeat.
  if (interactive_ || !printed_once_ || last_printed_done_ != done_) Print(true);
  if (line_open_) std::fputc('\n', stream_);
  line_open_ = false;
  finished_ = true;
  std::fflush(stream_);
}

void Progress::Print(bool final) {
  const double s = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = s > 0 ? static_cast<double>(done_) / s : 0;
  const std::size_t shown = std::min(total_, already_done_ + done_);
  const std::size_t remaining = total_ - shown;
  std::string line = label_ + ": ";
  if (interactive_) {
    constexpr int kWidth = 24;
    const int filled =
        static_cast<int>(kWidth * static_cast<double>(shown) / std::max<std::size_t>(total_, 1));
    line += "[" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "] ";
  }
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, "%zu/%zu", shown, total_);
  line += buffer;
  if (!detail_.empty()) line += ", " + detail_;
  if (final) {
    line += ", " + FormatSeconds(s);
  } else if (rate > 0) {
    std::snprintf(buffer, sizeof buffer, ", %.2f/s, ETA %s", rate,
                  FormatSeconds(static_cast<double>(remaining) / rate).c_str());
    line += buffer;
  }
  if (interactive_) {
    // Clear what a longer earlier line left behind.
    std::fprintf(stream_, "\r%s\033[K", line.c_str());
    line_open_ = true;
  } else {
    std::fprintf(stream_, "%s\n", line.c_str());
  }
  printed_once_ = true;
  std::fflush(stream_);
}

}  // namespace wiser::benchmark
