// The demonstration recorder against the dataset file: a demonstration read
// back from its HDF5 file, replayed from its recorded start in a fresh
// simulator, ends in the same state (bitwise, by hash) with the same metrics;
// and the TCP pose of frame t is that of the frame's joint positions.
#include "benchmark/demo_recorder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "common/text.h"
#include "scenes/render/renderer.h"
#include "scenes/world.h"
#include "tasks/demo_file.h"
#include "tasks/metrics.h"
#include "tests/support/test_world.h"

namespace wiser::benchmark {
namespace {

using tasks::DemoFileInfo;
using tasks::DemoFileWriter;
using tasks::DemoTrajectory;
using tasks::EpisodeMetricsAccumulator;
using tasks::ListDemoTrajectories;
using tasks::MetricInputFrom;
using tasks::ReadDemoTrajectory;
using tasks::Split;
using tasks::Task;
using tasks::TaskId;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("wiser-demo-recorder-test-" + name)).string();
}

Task MakeTask() {
  Task task;
  task.id = TaskId{Split::kTrain, "animal", 7};  // cube slot 2, picture slot 1
  task.cube_phrase = "the blue cube";
  task.picture_phrase = "the image of a zebra";
  task.instruction = tasks::MakeInstruction(task.cube_phrase, task.picture_phrase);
  return task;
}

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
  EXPECT_EQ(read.physics_version, scenes::kLatestPhysicsVersion);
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
  EXPECT_EQ(common::Hex64(replay.StateHash()), read.final_state_hash);
  EXPECT_EQ(metrics.result().success, read.success);
  std::filesystem::remove(path);
}

// tcp_pose[t] is the forward kinematics of joint_positions[t] (the pose
// shown in frame t, before action t), not of the state after the step.
TEST(DemoFile, TcpPoseIsTheForwardKinematicsOfTheFramesJoints) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  scenes::Renderer renderer(world->visuals());
  const DemoTrajectory recorded = RecordDemo(sim, renderer, world, MakeTask(), 0, 17);
  ASSERT_EQ(recorded.joint_positions.size(), static_cast<size_t>(recorded.frames) * 9);
  ASSERT_EQ(recorded.tcp_pose.size(), static_cast<size_t>(recorded.frames) * 7);
  scenes::RobotKinematics kinematics(world);
  // x, y, z, qw, qx, qy, qz at the joint positions of frame t.
  const auto tcp_at = [&](int t) {
    scenes::JointVector q{};
    std::copy(recorded.joint_positions.begin() + 9 * t,
              recorded.joint_positions.begin() + 9 * t + 9, q.begin());
    kinematics.SetJoints(q);
    const Eigen::Isometry3d X_WTcp = kinematics.TcpPose();
    const Eigen::Quaterniond r(X_WTcp.linear());
    const Eigen::Vector3d p = X_WTcp.translation();
    return std::array<double, 7>{p.x(), p.y(), p.z(), r.w(), r.x(), r.y(), r.z()};
  };
  const auto max_difference = [](const double* a, const std::array<double, 7>& b) {
    double d = 0;
    for (int k = 0; k < 7; ++k) d = std::max(d, std::abs(a[k] - b[k]));
    return d;
  };
  int moving = 0;
  for (int t = 0; t < recorded.frames; ++t) {
    const double* pose = recorded.tcp_pose.data() + 7 * t;
    const std::array<double, 7> now = tcp_at(t);
    EXPECT_LE(max_difference(pose, now), 1e-9) << "frame " << t;
    if (t + 1 == recorded.frames) continue;
    const std::array<double, 7> next = tcp_at(t + 1);
    if (max_difference(now.data(), next) < 1e-6) continue;  // the TCP hardly moved
    ++moving;
    EXPECT_GT(max_difference(pose, next), 1e-6)
        << "frame " << t << " holds the pose after the step";
  }
  EXPECT_GT(moving, recorded.frames / 2);
}

}  // namespace
}  // namespace wiser::benchmark
