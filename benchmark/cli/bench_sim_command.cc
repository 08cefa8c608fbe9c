// `wiser bench sim`: physics and camera speed on this machine (medians of
// repeated runs).
#include <cstdio>
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/scene_flags.h"
#include "common/numeric.h"
#include "common/stopwatch.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/grasp_check.h"

namespace wiser::benchmark {

using common::Median;
using common::Stopwatch;

int BenchSim(const std::vector<std::string>& args) {
  int repeats = 5;
  int frames = 50;
  bool physics_only = false;
  SceneFlags scene;
  FlagParser flags("bench sim",
                   "Physics and rendering speed on this machine (medians of repeated runs):\n"
                   "physics steps/s, a 120-step episode (arm + 4 cubes, grasping) without\n"
                   "rendering, per-frame time of each camera, and the episode with both\n"
                   "cameras rendered at every control step.");
  flags.AddInt("repeats", &repeats, "episodes per measurement", 1, 100);
  flags.AddInt("frames", &frames, "frames per camera measurement", 5, 10000);
  flags.AddBool("physics-only", &physics_only, "measure physics only (no cameras)");
  scene.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const auto world = scene.Build();
  scenes::Simulation sim(world);
  std::vector<tasks::GraspCheckStep> plan = tasks::PlanGraspCheck(world);
  plan.resize(scenes::kEpisodeSteps);

  std::vector<double> episode_s, steps_per_s, integrator_steps;
  for (int r = 0; r < repeats; ++r) {
    sim.Reset();
    const Stopwatch start;
    for (const auto& step : plan) sim.Step(step.action);
    const double s = start.seconds();
    episode_s.push_back(s);
    steps_per_s.push_back(scenes::kEpisodeSteps * (scenes::kPhysicsHz / scenes::kControlHz) / s);
    integrator_steps.push_back(static_cast<double>(sim.integrator_steps()));
    std::cerr << "  episode " << r + 1 << "/" << repeats << ": " << s << " s\n";
  }

  if (physics_only) {
    std::printf("| physics steps/s (100 Hz steps, no rendering)  | %10.0f |\n",
                Median(steps_per_s));
    std::printf("| integrator steps per episode                  | %10.0f |\n",
                Median(integrator_steps));
    std::printf("| 120-step episode, no rendering (s)            | %10.3f |\n", Median(episode_s));
    return 0;
  }
  scenes::Renderer renderer(world->visuals());
  sim.Reset();
  for (int i = 0; i < 40; ++i) sim.Step(plan[i].action);  // a pose mid-reach
  const auto poses = sim.VisualPoses();
  const auto time_frames = [&](const scenes::CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                               const scenes::RenderRequest& request) {
    std::vector<double> ms;
    for (int i = 0; i < frames + 3; ++i) {
      const Stopwatch start;
      renderer.Render(camera, X_WC, poses, request);
      if (i >= 3) ms.push_back(start.milliseconds());
    }
    return Median(ms);
  };
  scenes::RenderRequest rgb, all, robot_only;
  all.depth = all.segmentation = true;
  robot_only.mode = scenes::RenderMode::kRobotOnly;
  const double main_rgb_ms = time_frames(world->main_camera(), world->X_WMainCamera(), rgb);
  const double main_all_ms = time_frames(world->main_camera(), world->X_WMainCamera(), all);
  const double main_robot_ms =
      time_frames(world->main_camera(), world->X_WMainCamera(), robot_only);
  const double wrist_rgb_ms = time_frames(world->wrist_camera(), sim.WristCameraPose(), rgb);
  const double wrist_all_ms = time_frames(world->wrist_camera(), sim.WristCameraPose(), all);

  std::vector<double> rendered_episode_s;
  for (int r = 0; r < repeats; ++r) {
    sim.Reset();
    const Stopwatch start;
    for (const auto& step : plan) {
      sim.Step(step.action);
      const auto p = sim.VisualPoses();
      renderer.Render(world->main_camera(), world->X_WMainCamera(), p, rgb);
      renderer.Render(world->wrist_camera(), sim.WristCameraPose(), p, rgb);
    }
    rendered_episode_s.push_back(start.seconds());
  }

  std::printf("wiser bench sim  (%d repeats, %d frames per camera; renderer %s)\n", repeats, frames,
              renderer.GlRenderer().c_str());
  std::printf("| measurement                                   | median     |\n");
  std::printf("|-----------------------------------------------|------------|\n");
  std::printf("| physics steps/s (100 Hz steps, no rendering)  | %10.0f |\n", Median(steps_per_s));
  std::printf("| integrator steps per episode                  | %10.0f |\n",
              Median(integrator_steps));
  std::printf("| 120-step episode, no rendering (s)            | %10.3f |\n", Median(episode_s));
  std::printf("| main camera 448x224 RGB (ms/frame)            | %10.2f |\n", main_rgb_ms);
  std::printf("| main camera RGB + depth + segmentation (ms)   | %10.2f |\n", main_all_ms);
  std::printf("| main camera robot-only (ms/frame)             | %10.2f |\n", main_robot_ms);
  std::printf("| wrist camera %dx%d RGB (ms/frame)           | %10.2f |\n",
              world->wrist_camera().width, world->wrist_camera().height, wrist_rgb_ms);
  std::printf("| wrist camera RGB + depth + segmentation (ms)  | %10.2f |\n", wrist_all_ms);
  std::printf("| 120-step episode, both cameras every step (s) | %10.3f |\n",
              Median(rendered_episode_s));
  return 0;
}

}  // namespace wiser::benchmark
