#include "common/process_pool.h"

#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <stdexcept>
#include <vector>

namespace wiser::common {
namespace {

// A worker's messages on its pipe: a 4-byte length, a kind byte, the text.
constexpr char kMessage = 'm';
constexpr char kError = 'e';

// State the workers of one ProcessParallelFor share (anonymous shared memory).
struct Shared {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
};
static_assert(std::atomic<std::size_t>::is_always_lock_free &&
                  std::atomic<bool>::is_always_lock_free,
              "the shared counters must work across processes");

[[noreturn]] void SystemError(const std::string& what) {
  throw std::runtime_error("process pool: " + what + ": " + std::strerror(errno));
}

// In a worker: writes the whole frame or ends the worker (the caller is gone).
void WriteFrame(int fd, char kind, const std::string& text) {
  std::string frame(5, '\0');
  const auto length = static_cast<std::uint32_t>(text.size());
  std::memcpy(frame.data(), &length, 4);
  frame[4] = kind;
  frame += text;
  std::size_t sent = 0;
  while (sent < frame.size()) {
    const ssize_t n = write(fd, frame.data() + sent, frame.size() - sent);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) _exit(3);
    sent += static_cast<std::size_t>(n);
  }
}

struct Worker {
  pid_t pid = -1;
  int fd = -1;  // read end of the worker's pipe, -1 once at end of file
  std::string buffer;
  std::string error;  // the exception text the worker sent, if any
};

std::string HowItEnded(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "was killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "ended with wait status " + std::to_string(status);
}

void KillAll(std::vector<Worker>& workers) {
  for (Worker& w : workers) {
    if (w.pid > 0) kill(w.pid, SIGKILL);
  }
  for (Worker& w : workers) {
    if (w.fd >= 0) close(w.fd);
    w.fd = -1;
    if (w.pid > 0) {
      int status = 0;
      while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
      }
      w.pid = -1;
    }
  }
}

// Delivers the complete frames in w.buffer; returns false at a malformed one.
bool Deliver(int index, Worker& w, const OnMessage& on_message, std::atomic<bool>* failed) {
  while (w.buffer.size() >= 5) {
    std::uint32_t length = 0;
    std::memcpy(&length, w.buffer.data(), 4);
    if (w.buffer.size() < 5 + static_cast<std::size_t>(length)) return true;
    const char kind = w.buffer[4];
    std::string text = w.buffer.substr(5, length);
    w.buffer.erase(0, 5 + static_cast<std::size_t>(length));
    if (kind == kMessage) {
      on_message(index, text);
    } else if (kind == kError) {
      if (failed != nullptr) *failed = true;
      if (w.error.empty()) w.error = std::move(text);
    } else {
      return false;
    }
  }
  return true;
}

void RunProcesses(int count, const std::function<void(int, const PostMessage&)>& body,
                  const OnMessage& on_message, std::atomic<bool>* failed) {
  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t parent = getpid();
  std::vector<Worker> workers(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    int fds[2];
    if (pipe(fds) != 0) {
      KillAll(workers);
      SystemError("pipe");
    }
    const pid_t pid = fork();
    if (pid < 0) {
      close(fds[0]);
      close(fds[1]);
      KillAll(workers);
      SystemError("fork");
    }
    if (pid == 0) {
      // The worker: ends with its caller, keeps only its own pipe's write end.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(4);
      close(fds[0]);
      for (int k = 0; k < i; ++k) close(workers[static_cast<std::size_t>(k)].fd);
      const int out = fds[1];
      try {
        body(i, [out](const std::string& text) { WriteFrame(out, kMessage, text); });
      } catch (const std::exception& e) {
        if (failed != nullptr) *failed = true;
        WriteFrame(out, kError, e.what());
        _exit(1);
      } catch (...) {
        if (failed != nullptr) *failed = true;
        WriteFrame(out, kError, "an exception that is not a std::exception");
        _exit(1);
      }
      close(out);
      _exit(0);
    }
    close(fds[1]);
    workers[static_cast<std::size_t>(i)].pid = pid;
    workers[static_cast<std::size_t>(i)].fd = fds[0];
  }

  std::string first_failure;
  const auto note_failure = [&](const std::string& text) {
    if (failed != nullptr) *failed = true;
    if (first_failure.empty()) first_failure = text;
  };
  try {
    std::vector<pollfd> polls;
    std::vector<int> polled;  // worker index of each pollfd
    char chunk[65536];
    for (;;) {
      polls.clear();
      polled.clear();
      for (int i = 0; i < count; ++i) {
        if (workers[static_cast<std::size_t>(i)].fd < 0) continue;
        polls.push_back(pollfd{workers[static_cast<std::size_t>(i)].fd, POLLIN, 0});
        polled.push_back(i);
      }
      if (polls.empty()) break;
      if (poll(polls.data(), polls.size(), -1) < 0) {
        if (errno == EINTR) continue;
        SystemError("poll");
      }
      for (std::size_t p = 0; p < polls.size(); ++p) {
        if (polls[p].revents == 0) continue;
        Worker& w = workers[static_cast<std::size_t>(polled[p])];
        const ssize_t n = read(w.fd, chunk, sizeof chunk);
        if (n < 0 && errno == EINTR) continue;
        if (n > 0) {
          w.buffer.append(chunk, static_cast<std::size_t>(n));
          if (!Deliver(polled[p], w, on_message, failed)) {
            note_failure("worker " + std::to_string(polled[p]) + " sent a malformed message");
            kill(w.pid, SIGKILL);
          }
          continue;
        }
        // End of file (or a read error): the worker has ended or is ending.
        close(w.fd);
        w.fd = -1;
        int status = 0;
        while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
        }
        w.pid = -1;
        if (!w.error.empty()) {
          note_failure(w.error);
        } else if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
          note_failure("worker " + std::to_string(polled[p]) + " " + HowItEnded(status));
        } else if (!w.buffer.empty()) {
          note_failure("worker " + std::to_string(polled[p]) + " ended in the middle of a message");
        }
      }
    }
  } catch (...) {
    KillAll(workers);
    throw;
  }
  if (!first_failure.empty()) throw std::runtime_error(first_failure);
}

}  // namespace

void OnEachProcess(int workers,
                   const std::function<void(int worker, const PostMessage& post)>& body,
                   const OnMessage& on_message) {
  workers = std::max(workers, 1);
  if (workers == 1) {
    body(0, [&on_message](const std::string& text) { on_message(0, text); });
    return;
  }
  RunProcesses(workers, body, on_message, nullptr);
}

void ProcessParallelFor(
    std::size_t count, int jobs,
    const std::function<void(int worker, std::size_t item, const PostMessage& post)>& body,
    const OnMessage& on_message) {
  if (count == 0) return;
  const int workers = static_cast<int>(std::min<std::size_t>(std::max(jobs, 1), count));
  if (workers == 1) {
    const PostMessage post = [&on_message](const std::string& text) { on_message(0, text); };
    for (std::size_t item = 0; item < count; ++item) body(0, item, post);
    return;
  }
  void* memory =
      mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) SystemError("mmap");
  Shared* shared = new (memory) Shared;
  struct Unmap {
    Shared* shared;
    ~Unmap() {
      shared->~Shared();
      munmap(shared, sizeof(Shared));
    }
  } unmap{shared};
  RunProcesses(
      workers,
      [&](int worker, const PostMessage& post) {
        while (!shared->failed) {
          const std::size_t item = shared->next.fetch_add(1);
          if (item >= count) return;
          body(worker, item, post);
        }
      },
      on_message, &shared->failed);
}

}  // namespace wiser::common
