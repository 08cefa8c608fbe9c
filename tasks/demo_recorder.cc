#include "tasks/demo_recorder.h"

#include <cstdio>

#include "tasks/expert.h"
#include "tasks/metrics.h"
#include "tasks/scene_setup.h"

namespace wiser::tasks {

int DemosPerTask(Split split) { return split == Split::kTrain ? 6 : 1; }

DemoTrajectory RecordDemo(scenes::Simulation& sim, scenes::Renderer& renderer,
                          std::shared_ptr<const scenes::World> world, const Task& task,
                          int episode, std::uint64_t seed) {
  DemoTrajectory t;
  t.id = task.id;
  t.episode = episode;
  t.seed = seed;
  t.instruction = task.instruction;
  const scenes::JointVector start = DemoStart(task.id, episode, seed);
  t.start_joint_positions.assign(start.begin(), start.end());
  sim.Reset(start);
  const int cube = task.id.cube_slot(), picture = task.id.picture_slot();
  const std::vector<std::vector<double>> actions =
      PlanExpert(world, cube, picture, start, sim.CubePoses()[cube].translation());
  const scenes::CameraSpec main = world->main_camera(), wrist = world->wrist_camera();
  const Eigen::Isometry3d X_WMain = world->X_WMainCamera();
  t.frames = static_cast<int>(actions.size());
  t.main_width = main.width;
  t.main_height = main.height;
  t.wrist_width = wrist.width;
  t.wrist_height = wrist.height;
  const size_t main_pixels = static_cast<size_t>(main.width) * main.height;
  const size_t wrist_pixels = static_cast<size_t>(wrist.width) * wrist.height;
  t.main_rgb.reserve(t.frames * main_pixels * 3);
  t.main_robot_only_rgb.reserve(t.frames * main_pixels * 3);
  t.main_segmentation.reserve(t.frames * main_pixels);
  t.wrist_rgb.reserve(t.frames * wrist_pixels * 3);

  scenes::RenderRequest main_request;
  main_request.segmentation = true;
  scenes::RenderRequest robot_request;
  robot_request.mode = scenes::RenderMode::kRobotOnly;
  const scenes::RenderRequest wrist_request;
  EpisodeMetricsAccumulator metrics(cube, picture);
  const auto append = [](auto& to, const auto& from) { to.insert(to.end(), from.begin(), from.end()); };
  for (const auto& action : actions) {
    const auto poses = sim.VisualPoses();
    const auto main_out = renderer.Render(main, X_WMain, poses, main_request);
    append(t.main_rgb, main_out.rgb.data);
    append(t.main_segmentation, main_out.segmentation.data);
    append(t.main_robot_only_rgb, renderer.Render(main, X_WMain, poses, robot_request).rgb.data);
    append(t.wrist_rgb, renderer.Render(wrist, sim.WristCameraPose(), poses, wrist_request).rgb.data);
    const scenes::RobotObservation robot = sim.Robot();
    append(t.joint_positions, robot.q);
    append(t.joint_velocities, robot.qd);
    const Eigen::Quaterniond q(robot.X_WTcp.linear());
    const Eigen::Vector3d p = robot.X_WTcp.translation();
    for (double v : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()}) t.tcp_pose.push_back(v);
    append(t.actions, action);

    sim.Step(action);
    metrics.Add(MetricInputFrom(sim));
    const StepMetrics& m = metrics.result().per_step.back();
    t.grasp.push_back(m.grasp);
    t.reach.push_back(m.reach);
    t.success_flags.push_back(m.success);
  }
  t.success = metrics.result().success;
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(sim.StateHash()));
  t.final_state_hash = hash;
  return t;
}

}  // namespace wiser::tasks
