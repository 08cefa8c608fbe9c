#include "tasks/expert.h"

#include <cmath>

#include "tasks/scene_setup.h"

#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "tests/support/test_world.h"

namespace wiser::tasks {
namespace {

std::shared_ptr<const scenes::World> DefaultWorld() { return testing::DefaultTestWorld(); }

// A few tasks from the reset pose and from noisy starts (the full 576 + demo
// starts run in `wiser expert` and `wiser demos`, not in CI).
TEST(Expert, SolvesTasksFromResetAndNoisyStarts) {
  const auto world = DefaultWorld();
  scenes::Simulation sim(world);
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> noise(0.0, 0.05);
  const std::vector<std::pair<int, int>> tasks = {{0, 2}, {3, 0}, {1, 1}};
  for (const auto& [cube, picture] : tasks) {
    for (int start = 0; start < 2; ++start) {
      scenes::JointVector q(scenes::kResetJoints);
      if (start == 1) {
        for (int i = 0; i < scenes::kNumArmJoints; ++i) q[i] += noise(rng);
      }
      const ExpertEpisode e = RunExpertEpisode(sim, world, cube, picture, q);
      ASSERT_EQ(e.actions.size(), static_cast<size_t>(scenes::kEpisodeSteps));
      const EpisodeMetrics& m = e.metrics;
      EXPECT_TRUE(m.success) << "cube " << cube << " picture " << picture << " start " << start
                             << ": cube " << m.cube_to_goal_m << " m from goal";
      EXPECT_TRUE(m.grasp);
      EXPECT_TRUE(m.reach);
      EXPECT_EQ(m.held_cube_end, cube);
      EXPECT_EQ(m.cube_nearest_picture, picture);
      EXPECT_LT(m.cube_to_goal_m, 0.005);
      EXPECT_GT(m.first_grasp_step, 40);
    }
  }
}

TEST(Expert, RejectsBadSlotsAndSchedules) {
  const auto world = DefaultWorld();
  EXPECT_THROW(PlanExpert(world, 4, 0, scenes::JointVector(scenes::kResetJoints),
                          scenes::CubeRestPosition(0)),
               std::invalid_argument);
  ExpertOptions long_schedule;
  long_schedule.carry_steps = 100;
  EXPECT_THROW(PlanExpert(world, 0, 0, scenes::JointVector(scenes::kResetJoints),
                          scenes::CubeRestPosition(0), long_schedule),
               std::invalid_argument);
}

}  // namespace
}  // namespace wiser::tasks

namespace wiser::tasks {
namespace {

// Open-loop replay: the recorded actions of an expert episode, replayed in a
// fresh simulator built from the same description, reproduce the final
// state bitwise and the same metrics.
TEST(Expert, OpenLoopReplayReproducesTheEpisodeBitwise) {
  const auto description = scenes::DefaultSceneDescription(testing::TestAssetDir());
  const auto world = scenes::World::Build(description);
  scenes::Simulation sim(world);
  const TaskId id{Split::kTrain, "animal", 5};
  const scenes::JointVector start = DemoStart(id, 3, 42, scenes::PandaRobot());
  const ExpertEpisode recorded = RunExpertEpisode(sim, world, 1, 2, start);
  const std::string final_state = sim.StateBytes();

  const auto fresh_world = scenes::World::Build(description);
  scenes::Simulation replay(fresh_world);
  replay.Reset(start);
  EpisodeMetricsAccumulator metrics(1, 2);
  for (const auto& action : recorded.actions) {
    replay.Step(action);
    metrics.Add(MetricInputFrom(replay));
  }
  EXPECT_EQ(replay.StateBytes(), final_state);
  EXPECT_EQ(replay.StateHash(), sim.StateHash());
  const EpisodeMetrics& m = metrics.result();
  EXPECT_EQ(m.success, recorded.metrics.success);
  EXPECT_EQ(m.grasp, recorded.metrics.grasp);
  EXPECT_EQ(m.first_grasp_step, recorded.metrics.first_grasp_step);
  EXPECT_EQ(m.cube_to_goal_m, recorded.metrics.cube_to_goal_m);
}

TEST(DemoStart, IsResetForEpisodeZeroAndSeededNoiseOtherwise) {
  const TaskId id{Split::kTrain, "fruit", 7};
  EXPECT_EQ(DemoStart(id, 0, 1, scenes::PandaRobot()), scenes::JointVector(scenes::kResetJoints));
  const scenes::RobotSpec panda = scenes::PandaRobot();
  const scenes::JointVector a = DemoStart(id, 2, 1, panda);
  EXPECT_EQ(a, DemoStart(id, 2, 1, panda));                           // same inputs, same start
  EXPECT_NE(a, DemoStart(id, 3, 1, panda));                           // another episode
  EXPECT_NE(a, DemoStart(id, 2, 2, panda));                           // another seed
  EXPECT_NE(a, DemoStart({Split::kTrain, "fruit", 8}, 2, 1, panda));  // another task
  EXPECT_EQ(a[7], 0.04);                                       // fingers open, untouched
  EXPECT_EQ(a[8], 0.04);
  // The noise has the documented scale: over many starts, std ~ 0.05 rad.
  double sum2 = 0;
  int n = 0;
  for (int e = 1; e <= 200; ++e) {
    const scenes::JointVector q = DemoStart(id, e, 9, scenes::PandaRobot());
    for (int i = 0; i < scenes::kNumArmJoints; ++i, ++n) {
      const double d = q[i] - scenes::kResetJoints[i];
      sum2 += d * d;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.05, 0.004);
}

}  // namespace
}  // namespace wiser::tasks
