#include "benchmark/work_selection.h"

#include <gtest/gtest.h>

#include <string>
#include <tuple>
#include <vector>

namespace wiser::benchmark {
namespace {

// Two tasks x two rounds, in plan order.
class WorkSelectionTest : public ::testing::Test {
 protected:
  WorkSelectionTest() {
    a_.id = tasks::TaskId{tasks::Split::kTest, "animal", 4};
    b_.id = tasks::TaskId{tasks::Split::kTrain, "number", 0};
    int index = 0;
    for (int round = 0; round < 2; ++round) {
      for (const tasks::Task* t : {&a_, &b_}) {
        EpisodeJob job;
        job.task = t;
        job.episode = round;
        job.plan_index = index++;
        plan_.push_back(job);
      }
    }
  }

  static runs::EpisodeRecord Record(const tasks::Task& task, int episode, runs::Outcome outcome,
                                    int attempt = 1) {
    runs::EpisodeRecord r;
    r.task_id = task.id.ToString();
    r.episode = episode;
    r.outcome = outcome;
    r.attempt = attempt;
    return r;
  }

  // The plan indices to run, the episodes kept and those retried.
  using Summary = std::tuple<std::vector<int>, int, int>;
  static Summary Summarize(const WorkSelection& s) {
    std::vector<int> indices;
    for (const EpisodeJob& job : s.todo) indices.push_back(job.plan_index);
    return {indices, s.kept, s.retried};
  }

  tasks::Task a_, b_;
  std::vector<EpisodeJob> plan_;
};

TEST_F(WorkSelectionTest, ANewRunRunsThePlan) {
  const WorkSelection s = SelectWork(plan_, {}, true);
  EXPECT_EQ(Summarize(s), Summary({0, 1, 2, 3}, 0, 0));
  for (const EpisodeJob& job : s.todo) EXPECT_EQ(job.attempt, 1);
}

TEST_F(WorkSelectionTest, RecordedEpisodesAreKeptAndTheRestRuns) {
  const std::vector<runs::EpisodeRecord> held = {Record(a_, 0, runs::Outcome::kSuccess),
                                                 Record(b_, 1, runs::Outcome::kFailure)};
  EXPECT_EQ(Summarize(SelectWork(plan_, held, true)), Summary({1, 2}, 2, 0));
}

TEST_F(WorkSelectionTest, AnErrorRunsAgainAsItsNextAttempt) {
  const WorkSelection s = SelectWork(
      plan_, {Record(a_, 0, runs::Outcome::kSuccess), Record(b_, 0, runs::Outcome::kError, 2)},
      true);
  EXPECT_EQ(Summarize(s), Summary({1, 2, 3}, 1, 1));
  ASSERT_EQ(s.todo.size(), 3u);
  EXPECT_EQ(s.todo[0].attempt, 3);  // b, round 0: attempt 2 ended in error
  EXPECT_EQ(s.todo[1].attempt, 1);
}

TEST_F(WorkSelectionTest, WithoutRetryErrorsAnErrorIsKept) {
  EXPECT_EQ(Summarize(SelectWork(plan_, {Record(b_, 0, runs::Outcome::kError)}, false)),
            Summary({0, 2, 3}, 1, 0));
}

TEST_F(WorkSelectionTest, TheLaterOfTwoRecordsOfAnEpisodeCounts) {
  const std::vector<runs::EpisodeRecord> held = {Record(a_, 1, runs::Outcome::kError),
                                                 Record(a_, 1, runs::Outcome::kSuccess, 2)};
  EXPECT_EQ(Summarize(SelectWork(plan_, held, true)), Summary({0, 1, 3}, 1, 0));
}

TEST_F(WorkSelectionTest, RecordsOutsideThePlanAreIgnored) {
  tasks::Task other;
  other.id = tasks::TaskId{tasks::Split::kTest, "food", 2};
  const WorkSelection s = SelectWork(plan_, {Record(other, 0, runs::Outcome::kSuccess)}, true);
  EXPECT_EQ(s.todo.size(), 4u);
  EXPECT_EQ(s.kept, 0);
}

TEST_F(WorkSelectionTest, CountMissingCountsPlannedEpisodesWithoutARecord) {
  EXPECT_EQ(CountMissing(plan_, {}), 4);
  EXPECT_EQ(CountMissing(plan_, {Record(a_, 0, runs::Outcome::kError),
                                 Record(b_, 1, runs::Outcome::kSuccess)}),
            2);
  tasks::Task other;
  other.id = tasks::TaskId{tasks::Split::kTest, "food", 2};
  EXPECT_EQ(CountMissing(plan_, {Record(other, 0, runs::Outcome::kSuccess)}), 4);
}

}  // namespace
}  // namespace wiser::benchmark
