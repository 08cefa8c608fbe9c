// Turns SIGINT and SIGTERM into an orderly end of a long command (`wiser eval`,
// `wiser serve`): the command finishes the write under way, says what it
// recorded and how to resume, and exits 128 + the signal (130, 143), as a
// shell reports a process the signal ended.
//
// How: the constructor blocks both signals in the calling thread, so every
// thread started after it inherits the mask, and starts one watcher thread
// that waits for them. On a signal the watcher calls the handler set with
// SetHandler (none: it prints "<who>: interrupted by SIG...") on its own
// thread, flushes stdout and stderr, and ends the process with _exit (no
// destructors run: what the handler did not finish is left as a kill would
// leave it, which resuming tolerates).
//
// Construct it first thing in a command, before any other thread starts
// (a thread started earlier keeps the default action and would end the
// process without a word). One per process. Thread-safe.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace wiser::common {

class Interrupts {
 public:
  // `who` prefixes the default message ("wiser eval").
  explicit Interrupts(std::string who);
  // Stops the watcher and restores the signal mask of the constructing thread.
  ~Interrupts();

  Interrupts(const Interrupts&) = delete;
  Interrupts& operator=(const Interrupts&) = delete;

  // `handler(signo)` runs on the watcher thread when a signal comes; the
  // process exits when it returns. Empty: the default message. A handler
  // set or cleared while one runs waits for it (and so for the exit): the
  // object a handler uses may be destroyed as soon as it is cleared.
  void SetHandler(std::function<void(int)> handler);

  // "SIGINT", "SIGTERM".
  static const char* SignalName(int signo);

 private:
  void Watch();

  const std::string who_;
  std::mutex mutex_;  // guards handler_, and is held while it runs
  std::function<void(int)> handler_;
  std::atomic<bool> stop_{false};
  std::unique_ptr<unsigned char[]> old_mask_;  // the sigset_t before, opaque here
  std::thread watcher_;
};

}  // namespace wiser::common
