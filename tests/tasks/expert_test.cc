#include "tasks/expert.h"

#include <filesystem>
#include <random>

#include <gtest/gtest.h>

namespace wiser::tasks {
namespace {

std::shared_ptr<const scenes::World> DefaultWorld() {
  static auto world = scenes::World::Build(scenes::DefaultSceneDescription(
      (std::filesystem::temp_directory_path() / "wiser-test-assets").string()));
  return world;
}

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
