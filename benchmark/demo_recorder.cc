#include "benchmark/demo_recorder.h"

#include <cstdio>
#include <utility>

#include "common/stopwatch.h"
#include "common/text.h"
#include "tasks/expert.h"
#include "tasks/rollout.h"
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

namespace {

// Writes every frame of a demonstration into its trajectory: the images and
// robot state before each step, the action and the metrics after it.
class TrajectoryWriter : public tasks::RolloutObserver {
 public:
  TrajectoryWriter(scenes::Renderer& renderer, const scenes::World& world, DemoTrajectory* out,
                   DemoRecordTimes* times)
      : renderer_(renderer),
        times_(times),
        t_(*out),
        main_(world.main_camera()),
        wrist_(world.wrist_camera()),
        X_WMain_(world.X_WMainCamera()),
        main_pixels_(static_cast<size_t>(main_.width) * main_.height),
        wrist_pixels_(static_cast<size_t>(wrist_.width) * wrist_.height) {
    main_request_.segmentation = true;
    robot_request_.mode = scenes::RenderMode::kRobotOnly;
  }

  // Sizes the trajectory for `frames` frames; resize() keeps the buffers
  // (and does nothing) when the previous trajectory had the same size.
  void Prepare(int frames) {
    t_.frames = frames;
    t_.main_width = main_.width;
    t_.main_height = main_.height;
    t_.wrist_width = wrist_.width;
    t_.wrist_height = wrist_.height;
    t_.main_rgb.resize(t_.frames * main_pixels_ * 3);
    t_.main_robot_only_rgb.resize(t_.frames * main_pixels_ * 3);
    t_.main_segmentation.resize(t_.frames * main_pixels_);
    t_.wrist_rgb.resize(t_.frames * wrist_pixels_ * 3);
    for (auto* v : {&t_.joint_positions, &t_.joint_velocities, &t_.actions, &t_.tcp_pose}) {
      v->clear();
    }
    for (auto* v : {&t_.grasp, &t_.reach, &t_.success_flags}) v->clear();
  }

  // Images are rendered straight into their frame's slot.
  void BeforeStep(int step, bool, const scenes::Simulation& sim) override {
    const size_t frame = static_cast<size_t>(step);
    const auto poses = sim.VisualPoses();
    scenes::RenderTargets main_to;
    main_to.rgb = t_.main_rgb.data() + frame * main_pixels_ * 3;
    main_to.segmentation = t_.main_segmentation.data() + frame * main_pixels_;
    double cpu = Clock();
    renderer_.RenderInto(main_, X_WMain_, poses, main_request_, main_to);
    Charge(&DemoRecordTimes::main_s, &cpu);
    scenes::RenderTargets robot_to;
    robot_to.rgb = t_.main_robot_only_rgb.data() + frame * main_pixels_ * 3;
    renderer_.RenderInto(main_, X_WMain_, poses, robot_request_, robot_to);
    Charge(&DemoRecordTimes::robot_only_s, &cpu);
    scenes::RenderTargets wrist_to;
    wrist_to.rgb = t_.wrist_rgb.data() + frame * wrist_pixels_ * 3;
    renderer_.RenderInto(wrist_, sim.WristCameraPose(), poses, wrist_request_, wrist_to);
    Charge(&DemoRecordTimes::wrist_s, &cpu);
    const scenes::RobotObservation robot = sim.Robot();
    Append(t_.joint_positions, robot.q);
    Append(t_.joint_velocities, robot.qd);
    const Eigen::Quaterniond q(robot.X_WTcp.linear());
    const Eigen::Vector3d p = robot.X_WTcp.translation();
    for (double v : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()}) t_.tcp_pose.push_back(v);
  }

  void AfterStep(int, const std::vector<double>& action, const scenes::Simulation&,
                 const tasks::StepMetrics& m) override {
    Append(t_.actions, action);
    t_.grasp.push_back(m.grasp);
    t_.reach.push_back(m.reach);
    t_.success_flags.push_back(m.success);
  }

 private:
  // CPU time of this thread, read only when times are wanted.
  double Clock() const { return times_ != nullptr ? common::ThreadCpuSeconds() : 0; }
  void Charge(double DemoRecordTimes::*part, double* since) const {
    if (times_ == nullptr) return;
    const double now = common::ThreadCpuSeconds();
    times_->*part += now - *since;
    *since = now;
  }

  template <typename To, typename From>
  static void Append(To& to, const From& from) {
    to.insert(to.end(), from.begin(), from.end());
  }

  scenes::Renderer& renderer_;
  DemoRecordTimes* times_;
  DemoTrajectory& t_;
  const scenes::CameraSpec main_, wrist_;
  const Eigen::Isometry3d X_WMain_;
  const size_t main_pixels_, wrist_pixels_;
  scenes::RenderRequest main_request_, robot_request_;
  const scenes::RenderRequest wrist_request_;
};

}  // namespace

void RecordDemo(scenes::Simulation& sim, scenes::Renderer& renderer,
                std::shared_ptr<const scenes::World> world, const Task& task, int episode,
                std::uint64_t seed, DemoTrajectory* out, DemoRecordTimes* times) {
  const double start_cpu = times != nullptr ? common::ThreadCpuSeconds() : 0;
  DemoTrajectory& t = *out;
  t.id = task.id;
  t.episode = episode;
  t.seed = seed;
  t.instruction = task.instruction;
  t.robot = world->robot().name;
  t.action_size = world->robot().action_size();
  const scenes::JointVector start = tasks::DemoStart(task.id, episode, seed, world->robot());
  t.start_joint_positions.assign(start.begin(), start.end());
  const int cube = task.id.cube_slot(), picture = task.id.picture_slot();
  const tasks::ExpertOptions expert;
  tasks::ExpertActions planned(world, cube, picture, expert);
  TrajectoryWriter writer(renderer, *world, &t, times);
  writer.Prepare(expert.episode_steps);
  tasks::Rollout rollout(sim, cube, picture);
  rollout.Run(start, expert.episode_steps, planned, {&writer});
  t.success = rollout.metrics().success;
  t.final_state_hash = common::Hex64(sim.StateHash());
  t.physics_version = world->description().physics.version;
  if (times != nullptr) times->total_s += common::ThreadCpuSeconds() - start_cpu;
}

}  // namespace wiser::benchmark
