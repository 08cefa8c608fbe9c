#include "common/process_pool.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace wiser::common {
namespace {

using ::testing::HasSubstr;

// "item pid" as a worker posts it.
struct Report {
  std::size_t item;
  long pid;
};

Report Parse(const std::string& text) {
  Report r{};
  std::sscanf(text.c_str(), "%zu %ld", &r.item, &r.pid);
  return r;
}

TEST(ProcessPool, EveryItemRunsOnceInAWorkerProcess) {
  std::map<int, std::vector<Report>> by_worker;
  ProcessParallelFor(
      40, 2,
      [](int, std::size_t item, const PostMessage& post) {
        post(std::to_string(item) + " " + std::to_string(getpid()));
      },
      [&](int worker, const std::string& text) { by_worker[worker].push_back(Parse(text)); });
  std::multiset<std::size_t> items;
  std::set<long> pids;
  for (const auto& [worker, reports] : by_worker) {
    ASSERT_TRUE(worker == 0 || worker == 1) << worker;
    for (std::size_t k = 0; k < reports.size(); ++k) {
      items.insert(reports[k].item);
      pids.insert(reports[k].pid);
      // A worker takes items in index order, and its messages arrive in order.
      if (k > 0) {
        EXPECT_LT(reports[k - 1].item, reports[k].item);
      }
    }
  }
  std::multiset<std::size_t> expected;
  for (std::size_t i = 0; i < 40; ++i) expected.insert(i);
  EXPECT_EQ(items, expected);
  EXPECT_EQ(pids.count(static_cast<long>(getpid())), 0u) << "items ran in the caller";
  EXPECT_LE(pids.size(), 2u);
}

TEST(ProcessPool, OneWorkerRunsInTheCallerAndPassesExceptionsThrough) {
  std::vector<Report> reports;
  ProcessParallelFor(
      3, 1,
      [](int, std::size_t item, const PostMessage& post) {
        post(std::to_string(item) + " " + std::to_string(getpid()));
      },
      [&](int, const std::string& text) { reports.push_back(Parse(text)); });
  ASSERT_EQ(reports.size(), 3u);
  for (const Report& r : reports) EXPECT_EQ(r.pid, static_cast<long>(getpid()));
  EXPECT_THROW(
      ProcessParallelFor(
          2, 1,
          [](int, std::size_t, const PostMessage&) { throw std::invalid_argument("bad item"); },
          [](int, const std::string&) {}),
      std::invalid_argument);
}

TEST(ProcessPool, AWorkersExceptionComesBackWithItsText) {
  try {
    ProcessParallelFor(
        8, 2,
        [](int, std::size_t item, const PostMessage&) {
          if (item == 3) throw std::runtime_error("item 3 could not be recorded");
        },
        [](int, const std::string&) {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "item 3 could not be recorded");
  }
}

TEST(ProcessPool, AWorkerKilledByASignalIsAnErrorNamingIt) {
  try {
    OnEachProcess(
        2,
        [](int worker, const PostMessage&) {
          if (worker == 1) raise(SIGKILL);
        },
        [](int, const std::string&) {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("worker 1 was killed by signal 9"));
  }
}

TEST(ProcessPool, AnExceptionFromOnMessageEndsTheWorkersAtOnce) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(OnEachProcess(
                   2,
                   [](int, const PostMessage& post) {
                     post("hello");
                     std::this_thread::sleep_for(std::chrono::seconds(60));
                   },
                   [](int, const std::string&) { throw std::logic_error("unexpected message"); }),
               std::logic_error);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
}

// A process that is gone, or a zombie (whose command line reads empty).
bool Gone(long pid) {
  std::ifstream cmdline("/proc/" + std::to_string(pid) + "/cmdline");
  std::string text;
  return !cmdline || !std::getline(cmdline, text) || text.empty();
}

TEST(ProcessPool, WorkersDieWithTheirCaller) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t caller = fork();
  ASSERT_GE(caller, 0);
  if (caller == 0) {
    // The caller: runs two workers that tell their pids and sleep.
    close(fds[0]);
    try {
      OnEachProcess(
          2,
          [](int, const PostMessage& post) {
            post(std::to_string(getpid()));
            std::this_thread::sleep_for(std::chrono::seconds(60));
          },
          [&](int, const std::string& text) {
            const std::string line = text + "\n";
            if (write(fds[1], line.data(), line.size()) < 0) _exit(2);
          });
    } catch (...) {
    }
    _exit(0);
  }
  close(fds[1]);
  std::vector<long> workers;
  std::string pending;
  char chunk[64];
  while (workers.size() < 2) {
    const ssize_t n = read(fds[0], chunk, sizeof chunk);
    ASSERT_GT(n, 0) << "the caller ended before its workers reported";
    pending.append(chunk, static_cast<std::size_t>(n));
    for (std::size_t end; (end = pending.find('\n')) != std::string::npos;) {
      workers.push_back(std::stol(pending.substr(0, end)));
      pending.erase(0, end + 1);
    }
  }
  close(fds[0]);
  for (long pid : workers) EXPECT_FALSE(Gone(pid)) << pid;
  kill(caller, SIGKILL);
  int status = 0;
  waitpid(caller, &status, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (long pid : workers) {
    while (!Gone(pid) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_TRUE(Gone(pid)) << "worker " << pid << " outlived its caller";
  }
}

}  // namespace
}  // namespace wiser::common
