#include "common/interrupts.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace wiser::common {
namespace {

sigset_t InterruptSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

}  // namespace

Interrupts::Interrupts(std::string who)
    : who_(std::move(who)), old_mask_(new unsigned char[sizeof(sigset_t)]) {
  const sigset_t set = InterruptSignals();
  if (const int e = pthread_sigmask(SIG_BLOCK, &set, reinterpret_cast<sigset_t*>(old_mask_.get()));
      e != 0) {
    throw std::runtime_error(who_ + ": cannot block SIGINT and SIGTERM: " + std::strerror(e));
  }
  watcher_ = std::thread([this] { Watch(); });
}

Interrupts::~Interrupts() {
  stop_ = true;
  watcher_.join();
  pthread_sigmask(SIG_SETMASK, reinterpret_cast<const sigset_t*>(old_mask_.get()), nullptr);
}

void Interrupts::SetHandler(std::function<void(int)> handler) {
  std::lock_guard<std::mutex> lock(mutex_);
  handler_ = std::move(handler);
}

const char* Interrupts::SignalName(int signo) {
  switch (signo) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

void Interrupts::Watch() {
  const sigset_t set = InterruptSignals();
  // Polled, so the destructor can stop the watcher without a signal of its own.
  const timespec poll{0, 200 * 1000 * 1000};
  while (!stop_) {
    const int signo = sigtimedwait(&set, nullptr, &poll);
    if (signo < 0) continue;  // EAGAIN (no signal in time) or EINTR
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (handler_) {
        handler_(signo);
      } else {
        std::fprintf(stderr, "\n%s: interrupted by %s\n", who_.c_str(), SignalName(signo));
      }
      std::fflush(stdout);
      std::fflush(stderr);
      _exit(128 + signo);
    }
  }
}

}  // namespace wiser::common
