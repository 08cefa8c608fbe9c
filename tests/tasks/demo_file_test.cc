#include "tasks/demo_file.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenes/render/renderer.h"
#include "tasks/demo_recorder.h"
#include "tasks/metrics.h"
#include "tests/support/test_world.h"

namespace wiser::tasks {
namespace {

using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("wiser-demo-test-" + name)).string();
}

Task MakeTask() {
  Task task;
  task.id = TaskId{Split::kTrain, "animal", 7};  // cube slot 2, picture slot 1
  task.cube_phrase = "the blue cube";
  task.picture_phrase = "the image of a zebra";
  task.instruction = MakeInstruction(task.cube_phrase, task.picture_phrase);
  return task;
}

// Open-loop replay check: a demonstration read back from its HDF5 file,
// replayed from its recorded start in a fresh simulator, ends in the same
// state (bitwise, by hash) with the same metrics.
TEST(DemoFile, RecordedDemoReplaysBitwiseFromTheFile) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  scenes::Renderer renderer(world->visuals());
  const Task task = MakeTask();
  const DemoTrajectory recorded = RecordDemo(sim, renderer, world, task, 2, 17);
  ASSERT_TRUE(recorded.success);
  const std::string path = TempPath("replay.h5");
  {
    DemoFileWriter writer(path, DemoFileInfo{"animal", Split::kTrain, "test-catalog", "[]"});
    writer.Add(recorded);
    writer.Commit();
  }
  ASSERT_EQ(ListDemoTrajectories(path), std::vector<std::string>{"task_07_start_2"});
  const DemoTrajectory read = ReadDemoTrajectory(path, "task_07_start_2", true);
  EXPECT_EQ(read.id, task.id);
  EXPECT_EQ(read.instruction, task.instruction);
  EXPECT_EQ(read.seed, 17u);
  EXPECT_EQ(read.episode, 2);
  EXPECT_EQ(read.frames, 120);
  EXPECT_EQ(read.actions, recorded.actions);
  EXPECT_EQ(read.joint_positions, recorded.joint_positions);
  EXPECT_EQ(read.main_rgb, recorded.main_rgb);
  EXPECT_EQ(read.main_segmentation, recorded.main_segmentation);
  EXPECT_EQ(read.wrist_rgb, recorded.wrist_rgb);
  EXPECT_EQ(read.main_robot_only_rgb, recorded.main_robot_only_rgb);
  EXPECT_EQ(read.main_height, 224);
  EXPECT_EQ(read.wrist_width, 128);

  const auto fresh_world = scenes::World::Build(world->description());
  scenes::Simulation replay(fresh_world);
  scenes::JointVector start{};
  std::copy(read.start_joint_positions.begin(), read.start_joint_positions.end(), start.begin());
  replay.Reset(start);
  EpisodeMetricsAccumulator metrics(task.id.cube_slot(), task.id.picture_slot());
  for (int t = 0; t < read.frames; ++t) {
    replay.Step(
        std::vector<double>(read.actions.begin() + 8 * t, read.actions.begin() + 8 * t + 8));
    metrics.Add(MetricInputFrom(replay));
    EXPECT_EQ(metrics.result().per_step.back().grasp, read.grasp[t] != 0) << "step " << t;
    EXPECT_EQ(metrics.result().per_step.back().success, read.success_flags[t] != 0) << "step " << t;
  }
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(replay.StateHash()));
  EXPECT_EQ(std::string(hash), read.final_state_hash);
  EXPECT_EQ(metrics.result().success, read.success);
  std::filesystem::remove(path);
}

TEST(DemoFile, UncommittedWriterLeavesNoFile) {
  const std::string path = TempPath("uncommitted.h5");
  {
    DemoFileWriter writer(path, DemoFileInfo{"animal", Split::kTest, "v", "[]"});
    EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(DemoFile, ReadingANonHdf5FileNamesIt) {
  const std::string path = TempPath("not.h5");
  std::ofstream(path) << "not hdf5";
  EXPECT_THAT(
      [&] { ListDemoTrajectories(path); },
      ::testing::ThrowsMessage<std::runtime_error>(HasSubstr(path + ": not a readable HDF5 file")));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace wiser::tasks
