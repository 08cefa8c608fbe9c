// `wiser render`, `wiser grasp-check` and `wiser bench sim`.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "benchmark/cli_flags.h"
#include "benchmark/commands.h"
#include "benchmark/task_flags.h"
#include "common/file_io.h"
#include "common/numeric.h"
#include "common/stopwatch.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/grasp_check.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

using common::Median;
using common::Stopwatch;

void WriteTextAtomically(const std::string& path, const std::string& text) {
  common::WriteFileAtomically(path, text);
}

struct SceneFlags {
  std::string cards_dir = "wiser-cache/cards";
  int wrist_size = 128;
  scenes::PhysicsOptions physics;
  double armature_scale = 1.0;

  void Register(FlagParser& flags) {
    flags.AddString("cards-dir", &cards_dir, "folder for the test-card scene's generated pictures");
    flags.AddInt("wrist-size", &wrist_size,
                 "wrist camera width and height in pixels (224 reproduces the original code)", 16,
                 2048);
    flags.AddChoice("integrator", &physics.integrator, "physics integrator",
                    {"rk-merson", "rk3", "rk2", "rk-feldberg", "verlet"});
    flags.AddDouble("accuracy", &physics.integrator_accuracy, "integrator relative accuracy", 1e-6,
                    0.1);
    flags.AddDouble("finger-armature", &physics.finger_armature,
                    "reflected mass of the gripper drive, kg", 0, 10);
    flags.AddBool("mimic-constraint", &physics.mimic_constraint,
                  "enforce the second finger's mimic with a constraint");
    flags.AddDouble("armature-scale", &armature_scale,
                    "scale on the arm joints' reflected rotor inertias", 0, 100);
    flags.AddDouble("contact-stiffness", &physics.contact_stiffness,
                    "normal contact stiffness per point (cube-table, cube-cube), N/m", 10, 1e6);
    flags.AddDouble("finger-stiffness", &physics.finger_stiffness,
                    "normal contact stiffness per point (robot-cube), N/m", 10, 1e6);
    flags.AddDouble("friction-stiffness", &physics.friction_stiffness,
                    "tangential (stiction) spring per point, N/m", 10, 1e6);
    flags.AddDouble("friction-damping", &physics.friction_damping,
                    "tangential damping per point, N s/m", 0, 1e3);
  }
  std::shared_ptr<const scenes::World> Build() const {
    scenes::SceneDescription d = scenes::DefaultSceneDescription(cards_dir);
    d.wrist_width = d.wrist_height = wrist_size;
    d.physics = physics;
    for (double& a : d.physics.armature) a *= armature_scale;
    return scenes::World::Build(d);
  }
};

}  // namespace

int RenderCommand(const std::vector<std::string>& args) {
  std::string out_dir = "wiser-render";
  std::string category;
  SceneFlags scene;
  TaskFlags task_flags;
  FlagParser flags("render",
                   "Render the reset state: main.png, wrist.png, depth, segmentation\n"
                   "and robot-only images, plus segments.json (id -> object). With\n"
                   "--category, the catalog's scene of that category and --split.");
  flags.AddString("out", &out_dir, "output folder (created if missing)");
  flags.AddString("category", &category,
                  "render this catalog category's scene (empty: the test-card scene)");
  scene.Register(flags);
  task_flags.Register(flags, "train");
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  std::filesystem::create_directories(out_dir);
  std::shared_ptr<const scenes::World> world;
  if (category.empty()) {
    world = scene.Build();
  } else {
    if (task_flags.split == "both") throw UsageError("--split: give train or test with --category");
    const tasks::Catalog catalog = task_flags.Load();
    const tasks::Scene& s = catalog.Find(tasks::ParseSplit(task_flags.split), category);
    scenes::SceneDescription d = tasks::DescribeScene(s, task_flags.picture_cache);
    d.wrist_width = d.wrist_height = scene.wrist_size;
    d.physics = scene.physics;
    world = scenes::World::Build(d);
    std::cout << "scene " << task_flags.split << "/" << category << ":";
    for (const auto& p : s.pictures) std::cout << " " << p.id;
    std::cout << "\n";
  }
  scenes::Simulation sim(world);
  scenes::Renderer renderer(world->visuals());
  const auto poses = sim.VisualPoses();
  scenes::RenderRequest all;
  all.depth = all.segmentation = true;
  const auto main = renderer.Render(world->main_camera(), world->X_WMainCamera(), poses, all);
  const auto wrist = renderer.Render(world->wrist_camera(), sim.WristCameraPose(), poses, all);
  scenes::RenderRequest robot_only;
  robot_only.mode = scenes::RenderMode::kRobotOnly;
  const auto robot =
      renderer.Render(world->main_camera(), world->X_WMainCamera(), poses, robot_only);
  const auto path = [&](const char* name) {
    return (std::filesystem::path(out_dir) / name).string();
  };
  scenes::WritePng(path("main.png"), main.rgb);
  scenes::WritePng(path("main_depth.png"), scenes::DepthToRgb(main.depth, 0.2f, 1.6f));
  scenes::WritePng(path("main_segmentation.png"), scenes::LabelsToRgb(main.segmentation));
  scenes::WritePng(path("main_robot_only.png"), robot.rgb);
  scenes::WritePng(path("wrist.png"), wrist.rgb);
  scenes::WritePng(path("wrist_depth.png"), scenes::DepthToRgb(wrist.depth, 0.0f, 0.6f));
  scenes::WritePng(path("wrist_segmentation.png"), scenes::LabelsToRgb(wrist.segmentation));
  nlohmann::ordered_json segments = nlohmann::ordered_json::array();
  for (const auto& s : world->segments()) segments.push_back({{"id", s.id}, {"name", s.name}});
  WriteTextAtomically(path("segments.json"), segments.dump(2) + "\n");
  std::cout << "wrote main.png, main_depth.png, main_segmentation.png, main_robot_only.png, "
               "wrist.png, wrist_depth.png, wrist_segmentation.png, segments.json to "
            << out_dir << "\n"
            << "renderer: " << renderer.GlRenderer() << " (" << renderer.GlVersion() << ")\n";
  return 0;
}

int GraspCheckCommand(const std::vector<std::string>& args) {
  tasks::GraspCheckOptions options;
  SceneFlags scene;
  FlagParser flags("grasp-check",
                   "Close on a cube, lift it 8 cm, carry it 20 cm sideways, hold 3 s, lower,\n"
                   "open. Passes when the cube follows the hand within 5 mm, the other cubes\n"
                   "move < 1 mm and the released cube rests on the table. Exit 1 on failure.");
  flags.AddInt("cube-slot", &options.cube_slot, "cube to pick (0 = image-left)", 0, 3);
  flags.AddDouble("hold-s", &options.hold_s, "seconds to hold the cube still", 0, 30);
  scene.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const auto world = scene.Build();
  scenes::Simulation sim(world);
  const tasks::GraspCheckResult result = tasks::RunGraspCheck(sim, world, options);
  std::cout << tasks::FormatGraspCheck(result, options);
  return result.passed ? 0 : 1;
}

int BenchCommand(const std::vector<std::string>& args) {
  if (!args.empty() && args[0] == "demos") {
    return BenchDemos(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (!args.empty() && args[0] == "gwm") {
    return BenchGwm(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (!args.empty() && args[0] == "socket") {
    return BenchSocket(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (args.empty() || args[0] != "sim") {
    if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
      std::cout << "usage: wiser bench sim|demos|socket|gwm [flags]   (wiser bench sim --help)\n";
      return 0;
    }
    throw UsageError("unknown benchmark '" + (args.empty() ? std::string() : args[0]) +
                     "'; valid: sim, demos, socket, gwm");
  }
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
  if (!flags.Parse(std::vector<std::string>(args.begin() + 1, args.end()))) {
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
