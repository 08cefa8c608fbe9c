#include "benchmark/demo_recorder.h"

#include <cstdio>
#include <utility>

#include "common/text.h"
#include "tasks/expert.h"
#include "tasks/metrics.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {

using tasks::DemoTrajectory;
using tasks::Split;
using tasks::Task;

int DemosPerTask(Split split) { return split == Split::kTrain ? 6 : 1; }

DemoTrajectory RecordDemo(scenes::Simulation& sim, scenes::Renderer& renderer,
                          std::shared_ptr<const scenes::World> world, const Task& task, int episode,
                          std::uint64_t seed) {
  DemoTrajectory t;
  RecordDemo(sim, renderer, std::move(world), task, episode, seed, &t);
  return t;
}

void RecordDemo(scenes::Simulation& sim, scenes::Renderer& renderer,
                std::shared_ptr<const scenes::World> world, const Task& task, int episode,
                std::uint64_t seed, DemoTrajectory* out) {
  DemoTrajectory& t = *out;
  t.id = task.id;
  t.episode = episode;
  t.seed = seed;
  t.instruction = task.instruction;
  const scenes::JointVector start = tasks::DemoStart(task.id, episode, seed);
  t.start_joint_positions.assign(start.begin(), start.end());
  sim.Reset(start);
  const int cube = task.id.cube_slot(), picture = task.id.picture_slot();
  const std::vector<std::vector<double>> actions =
      tasks::PlanExpert(world, cube, picture, start, sim.CubePoses()[cube].translation());
  const scenes::CameraSpec main = world->main_camera(), wrist = world->wrist_camera();
  const Eigen::Isometry3d X_WMain = world->X_WMainCamera();
  t.frames = static_cast<int>(actions.size());
  t.main_width = main.width;
  t.main_height = main.height;
  t.wrist_width = wrist.width;
  t.wrist_height = wrist.height;
  const size_t main_pixels = static_cast<size_t>(main.width) * main.height;
  const size_t wrist_pixels = static_cast<size_t>(wrist.width) * wrist.height;
  // Images are rendered straight into their frame's slot; resize() keeps the
  // buffers (and does nothing) when the previous trajectory had the same size.
  t.main_rgb.resize(t.frames * main_pixels * 3);
  t.main_robot_only_rgb.resize(t.frames * main_pixels * 3);
  t.main_segmentation.resize(t.frames * main_pixels);
  t.wrist_rgb.resize(t.frames * wrist_pixels * 3);
  for (auto* v : {&t.joint_positions, &t.joint_velocities, &t.actions, &t.tcp_pose}) v->clear();
  for (auto* v : {&t.grasp, &t.reach, &t.success_flags}) v->clear();

  scenes::RenderRequest main_request;
  main_request.segmentation = true;
  scenes::RenderRequest robot_request;
  robot_request.mode = scenes::RenderMode::kRobotOnly;
  const scenes::RenderRequest wrist_request;
  tasks::EpisodeMetricsAccumulator metrics(cube, picture);
  const auto append = [](auto& to, const auto& from) {
    to.insert(to.end(), from.begin(), from.end());
  };
  for (size_t frame = 0; frame < actions.size(); ++frame) {
    const std::vector<double>& action = actions[frame];
    const auto poses = sim.VisualPoses();
    scenes::RenderTargets main_to;
    main_to.rgb = t.main_rgb.data() + frame * main_pixels * 3;
    main_to.segmentation = t.main_segmentation.data() + frame * main_pixels;
    renderer.RenderInto(main, X_WMain, poses, main_request, main_to);
    scenes::RenderTargets robot_to;
    robot_to.rgb = t.main_robot_only_rgb.data() + frame * main_pixels * 3;
    renderer.RenderInto(main, X_WMain, poses, robot_request, robot_to);
    scenes::RenderTargets wrist_to;
    wrist_to.rgb = t.wrist_rgb.data() + frame * wrist_pixels * 3;
    renderer.RenderInto(wrist, sim.WristCameraPose(), poses, wrist_request, wrist_to);
    const scenes::RobotObservation robot = sim.Robot();
    append(t.joint_positions, robot.q);
    append(t.joint_velocities, robot.qd);
    const Eigen::Quaterniond q(robot.X_WTcp.linear());
    const Eigen::Vector3d p = robot.X_WTcp.translation();
    for (double v : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()}) t.tcp_pose.push_back(v);
    append(t.actions, action);

    sim.Step(action);
    metrics.Add(tasks::MetricInputFrom(sim));
    const tasks::StepMetrics& m = metrics.result().per_step.back();
    t.grasp.push_back(m.grasp);
    t.reach.push_back(m.reach);
    t.success_flags.push_back(m.success);
  }
  t.success = metrics.result().success;
  t.final_state_hash = common::Hex64(sim.StateHash());
  t.physics_version = world->description().physics.version;
}

}  // namespace wiser::benchmark
