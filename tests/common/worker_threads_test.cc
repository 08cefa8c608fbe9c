#include "common/worker_threads.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

namespace wiser::common {
namespace {

// Every item runs once per round, item i always on the same thread (i % n,
// thread 0 the caller), over many rounds: what VectorEnv relies on to keep
// each environment's GL context on one thread.
TEST(WorkerThreadsTest, EachItemOncePerRoundOnItsOwnThread) {
  WorkerThreads workers(3);
  EXPECT_EQ(workers.threads(), 3);
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<std::thread::id> first(7);
  for (int round = 0; round < 50; ++round) {
    std::vector<int> calls(7, 0);
    std::vector<std::thread::id> ids(7);
    workers.Run(7, [&](std::size_t i) {
      ++calls[i];
      ids[i] = std::this_thread::get_id();
    });
    for (std::size_t i = 0; i < 7; ++i) {
      EXPECT_EQ(calls[i], 1) << "item " << i << " round " << round;
      if (round == 0) first[i] = ids[i];
      EXPECT_EQ(ids[i], first[i]) << "item " << i << " moved thread in round " << round;
      EXPECT_EQ(ids[i] == caller, i % 3 == 0) << "item " << i;
    }
  }
  EXPECT_NE(first[1], first[2]);
}

TEST(WorkerThreadsTest, RethrowsTheErrorAfterEveryItemRan) {
  WorkerThreads workers(2);
  std::atomic<int> ran{0};
  EXPECT_THROW(workers.Run(4,
                           [&](std::size_t i) {
                             ++ran;
                             if (i == 1) throw std::runtime_error("item 1 failed");
                           }),
               std::runtime_error);
  EXPECT_EQ(ran, 4);
  ran = 0;
  workers.Run(4, [&](std::size_t) { ++ran; });  // usable after an error
  EXPECT_EQ(ran, 4);
}

TEST(WorkerThreadsTest, OneThreadRunsInline) {
  WorkerThreads workers(0);
  EXPECT_EQ(workers.threads(), 1);
  std::vector<std::thread::id> ids;
  workers.Run(3, [&](std::size_t) { ids.push_back(std::this_thread::get_id()); });
  EXPECT_EQ(ids, std::vector<std::thread::id>(3, std::this_thread::get_id()));
}

}  // namespace
}  // namespace wiser::common
