// `wiser bench sim`: physics and camera speed. Physics version 1 and the
// physics the flags give (by default the latest version, unchanged) run the
// same episode side by side, interleaved repeat by repeat, so that their
// ratio is measured in one run on one machine; `--peer mujoco` adds MuJoCo.

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/mujoco_peer.h"
#include "benchmark/cli/scene_flags.h"
#include "common/numeric.h"
#include "common/stopwatch.h"
#include "scenes/render/render_bench.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/grasp_check.h"

namespace wiser::benchmark {
namespace {

using common::Median;
using common::Stopwatch;

// One column of the physics table: what ran, and each repeat's figures.
struct PhysicsColumn {
  std::string label;
  std::vector<double> wall_s, cpu_s;
  double steps = 0;        // integrator steps per episode
  double evaluations = 0;  // force realizations per episode
  double asleep = -1;      // share of cube-steps asleep (-1: not applicable)
  double lift_m = 0;       // rise of the grasped cube at the end
};

// The bench episode: the first 120 steps of the grasp check (reach, descend,
// close, lift, carry: the arm and four cubes, one of them grasped).
void RunEpisode(scenes::Simulation& sim, const std::vector<tasks::GraspCheckStep>& plan,
                int cube_slot, PhysicsColumn* column) {
  sim.Reset();
  const double z0 = sim.CubePoses()[cube_slot].translation().z();
  int asleep = 0;
  const Stopwatch start;
  const double cpu0 = common::ThreadCpuSeconds();
  for (const auto& step : plan) {
    sim.Step(step.action);
    for (const bool a : sim.SleepingCubes()) asleep += a;
  }
  column->cpu_s.push_back(common::ThreadCpuSeconds() - cpu0);
  column->wall_s.push_back(start.seconds());
  column->steps = static_cast<double>(sim.integrator_steps());
  column->evaluations = static_cast<double>(sim.integrator_realizations());
  column->asleep = sim.world().description().physics.sleeping
                       ? static_cast<double>(asleep) / (plan.size() * scenes::kNumCubes)
                       : -1;
  column->lift_m = sim.CubePoses()[cube_slot].translation().z() - z0;
}

std::string Cell(double value, const char* format) {
  char text[64];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

void PrintRow(const std::string& name, const std::vector<std::string>& cells) {
  std::printf("| %-44s |", name.c_str());
  for (const std::string& c : cells) std::printf(" %19s |", c.c_str());
  std::printf("\n");
}

// The camera table: per-frame time of each camera at a pose mid-reach, and
// the bench episode with both cameras rendered every step, in `sim` (of
// `world`, the physics labelled `label`).
void BenchCameras(const scenes::World& world, scenes::Simulation& sim,
                  const std::vector<tasks::GraspCheckStep>& plan, int frames, int repeats,
                  const std::string& label) {
  scenes::Renderer renderer(world.visuals());
  sim.Reset();
  for (int i = 0; i < 40; ++i) sim.Step(plan[i].action);  // a pose mid-reach
  const auto poses = sim.VisualPoses();
  scenes::RenderRequest rgb, all, robot_only;
  all.depth = all.segmentation = true;
  robot_only.mode = scenes::RenderMode::kRobotOnly;
  const auto frame_ms = [&](const scenes::CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                            const scenes::RenderRequest& request) {
    return scenes::TimeRenderer(renderer, camera, X_WC, poses, request, frames).median_ms;
  };
  const double main_rgb_ms = frame_ms(world.main_camera(), world.X_WMainCamera(), rgb);
  const double main_all_ms = frame_ms(world.main_camera(), world.X_WMainCamera(), all);
  const double main_robot_ms = frame_ms(world.main_camera(), world.X_WMainCamera(), robot_only);
  const double wrist_rgb_ms = frame_ms(world.wrist_camera(), sim.WristCameraPose(), rgb);
  const double wrist_all_ms = frame_ms(world.wrist_camera(), sim.WristCameraPose(), all);

  std::vector<double> rendered_episode_s;
  for (int r = 0; r < repeats; ++r) {
    sim.Reset();
    const Stopwatch start;
    for (const auto& step : plan) {
      sim.Step(step.action);
      const auto p = sim.VisualPoses();
      renderer.Render(world.main_camera(), world.X_WMainCamera(), p, rgb);
      renderer.Render(world.wrist_camera(), sim.WristCameraPose(), p, rgb);
    }
    rendered_episode_s.push_back(start.seconds());
  }
  std::printf("\ncameras  (%d frames each; renderer %s)\n", frames, renderer.GlRenderer().c_str());
  std::printf("| measurement                                   | median     |\n");
  std::printf("|-----------------------------------------------|------------|\n");
  std::printf("| main camera 448x224 RGB (ms/frame)            | %10.2f |\n", main_rgb_ms);
  std::printf("| main camera RGB + depth + segmentation (ms)   | %10.2f |\n", main_all_ms);
  std::printf("| main camera robot-only (ms/frame)             | %10.2f |\n", main_robot_ms);
  std::printf("| wrist camera %dx%d RGB (ms/frame)           | %10.2f |\n",
              world.wrist_camera().width, world.wrist_camera().height, wrist_rgb_ms);
  std::printf("| wrist camera RGB + depth + segmentation (ms)  | %10.2f |\n", wrist_all_ms);
  std::printf("| 120-step episode, both cameras every step (s) | %10.3f |\n",
              Median(rendered_episode_s));
  std::printf("(the rendered episode runs %s)\n", label.c_str());
}

}  // namespace

int BenchSim(const std::vector<std::string>& args) {
  int repeats = 5;
  int frames = 50;
  bool physics_only = false;
  std::string peer = "none";
  double peer_step_s = 0.002;
  SceneFlags scene;
  FlagParser flags("bench sim",
                   "Physics and rendering speed on this machine (medians of repeated runs).\n"
                   "Physics: the first 120 steps of the grasp check (arm + 4 cubes, grasping)\n"
                   "without rendering, in physics version 1 and in the physics the flags give\n"
                   "(default: the latest version), interleaved repeat by repeat, with their\n"
                   "ratio; --peer mujoco adds the same scene in MuJoCo. Cameras: per-frame\n"
                   "time of each camera, and the episode with both cameras every step.");
  flags.AddInt("repeats", &repeats, "episodes per measurement", 1, 100);
  flags.AddInt("frames", &frames, "frames per camera measurement", 5, 10000);
  flags.AddBool("physics-only", &physics_only, "measure physics only (no cameras)");
  flags.AddChoice("peer", &peer, "another simulator to run the same scene beside wiser's",
                  {"none", "mujoco"});
  flags.AddDouble("peer-step", &peer_step_s, "the peer's time step, s (must divide 0.05)", 1e-4,
                  0.05);
  scene.Register(flags, args);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const int cube_slot = 1;

  // Version 1, exactly, and the physics under test.
  scenes::SceneDescription base = scenes::DefaultSceneDescription(scene.cards_dir);
  base.wrist_width = base.wrist_height = scene.wrist_size;
  base.robot = scene.robot;
  base.physics = scenes::PhysicsOptions::ForVersion(1);
  const auto world_v1 = scenes::World::Build(base);
  const auto world = scene.Build();
  std::vector<tasks::GraspCheckStep> plan = tasks::PlanGraspCheck(world);
  plan.resize(scenes::kEpisodeSteps);

  scenes::Simulation sim_v1(world_v1), sim(world);
  std::vector<PhysicsColumn> columns(2);
  columns[0].label = "v1";
  columns[1].label =
      "v" + std::to_string(scene.physics_version) + (scene.IsPlainVersion() ? "" : " (flags)");
  if (scene.physics_version == 1 && scene.IsPlainVersion()) columns[1].label = "v1 (again)";
  std::unique_ptr<MujocoPeer> mujoco;
  PhysicsColumn mujoco_column;
  if (peer == "mujoco") {
    if (scene.robot != "panda") {
      throw UsageError("--peer mujoco: the MuJoCo peer models the Panda only; got --robot " +
                       scene.robot);
    }
    mujoco = std::make_unique<MujocoPeer>(*world, peer_step_s);
    mujoco_column.label = mujoco->Version();
  }
  std::vector<std::vector<double>> actions;
  for (const auto& step : plan) actions.push_back(step.action);
  // Interleaved, alternating which goes first, so that a slow minute on
  // this shared machine hits both columns alike.
  for (int r = 0; r < repeats; ++r) {
    const bool v1_first = r % 2 == 0;
    RunEpisode(v1_first ? sim_v1 : sim, plan, cube_slot, &columns[v1_first ? 0 : 1]);
    RunEpisode(v1_first ? sim : sim_v1, plan, cube_slot, &columns[v1_first ? 1 : 0]);
    if (mujoco) {
      const PeerEpisode e = mujoco->Run(actions, cube_slot);
      mujoco_column.wall_s.push_back(e.wall_s);
      mujoco_column.cpu_s.push_back(e.cpu_s);
      mujoco_column.steps = static_cast<double>(e.steps);
      mujoco_column.evaluations = static_cast<double>(e.steps);
      mujoco_column.lift_m = e.cube_lift_m;
    }
    std::fprintf(stderr, "  repeat %d/%d: v1 %.3f s, %s %.3f s\n", r + 1, repeats,
                 columns[0].wall_s.back(), columns[1].label.c_str(), columns[1].wall_s.back());
  }
  if (mujoco) columns.push_back(mujoco_column);

  // Paired speed-up: the ratio within each repeat, then the median.
  std::vector<double> paired;
  for (int r = 0; r < repeats; ++r) paired.push_back(columns[0].wall_s[r] / columns[1].wall_s[r]);
  const double physics_hz_steps = scenes::kEpisodeSteps * (scenes::kPhysicsHz / scenes::kControlHz);

  std::printf(
      "wiser bench sim  (%d repeats, interleaved; physics: first %d steps of the grasp "
      "check, no rendering)\n",
      repeats, scenes::kEpisodeSteps);
  std::vector<std::string> header;
  for (const auto& c : columns) header.push_back(c.label);
  PrintRow("physics", header);
  std::printf("|----------------------------------------------|");
  for (size_t i = 0; i < columns.size(); ++i) std::printf("---------------------|");
  std::printf("\n");
  const auto row = [&](const std::string& name, auto value) {
    std::vector<std::string> cells;
    for (const auto& c : columns) cells.push_back(value(c));
    PrintRow(name, cells);
  };
  row("physics steps/s (100 Hz steps)",
      [&](const PhysicsColumn& c) { return Cell(physics_hz_steps / Median(c.wall_s), "%.0f"); });
  row("120-step episode, wall (s)",
      [&](const PhysicsColumn& c) { return Cell(Median(c.wall_s), "%.3f"); });
  row("120-step episode, CPU (s)",
      [&](const PhysicsColumn& c) { return Cell(Median(c.cpu_s), "%.3f"); });
  row("integrator steps per episode",
      [&](const PhysicsColumn& c) { return Cell(c.steps, "%.0f"); });
  row("force evaluations per episode",
      [&](const PhysicsColumn& c) { return Cell(c.evaluations, "%.0f"); });
  row("cube-steps asleep", [&](const PhysicsColumn& c) {
    return c.asleep < 0 ? std::string("-") : Cell(100 * c.asleep, "%.0f %%");
  });
  row("grasped cube's rise at step 120 (mm)",
      [&](const PhysicsColumn& c) { return Cell(1000 * c.lift_m, "%.1f"); });
  row("speed-up over v1, wall (median of pairs)", [&](const PhysicsColumn& c) {
    if (&c == &columns[0]) return std::string("1.00");
    if (&c == &columns[1]) return Cell(Median(paired), "%.2f");
    return Cell(Median(columns[0].wall_s) / Median(c.wall_s), "%.2f");
  });
  row("speed-up over v1, CPU (ratio of medians)", [&](const PhysicsColumn& c) {
    return Cell(Median(columns[0].cpu_s) / Median(c.cpu_s), "%.2f");
  });
  if (physics_only) return 0;

  BenchCameras(*world, sim, plan, frames, repeats, columns[1].label);
  return 0;
}

}  // namespace wiser::benchmark
