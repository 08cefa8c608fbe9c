// `wiser render`: the reset scene from every camera, into PNG files.
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/scene_flags.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/scene_facts.h"
#include "common/file_io.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {

int RenderCommand(const std::vector<std::string>& args) {
  std::string out_dir = "wiser-render";
  std::string category;
  SceneFlags scene;
  TaskFlags task_flags;
  FlagParser flags("render",
                   "Render the reset state: main.png, wrist.png, depth, segmentation\n"
                   "and robot-only images, plus segments.json (id -> object) and\n"
                   "scene_facts.json (cameras, layout: `wiser facts`). With\n"
                   "--category, the catalog's scene of that category and --split.");
  flags.AddString("out", &out_dir, "output folder (created if missing)");
  flags.AddString("category", &category,
                  "render this catalog category's scene (empty: the test-card scene)");
  scene.Register(flags, args);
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
    tasks::WorldOptions options;
    options.picture_cache = task_flags.picture_cache;
    options.physics = scene.Physics();
    options.wrist_size = scene.wrist_size;
    options.robot = scene.robot;
    world = tasks::BuildWorld(s, options);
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
  common::WriteFileAtomically(path("segments.json"), segments.dump(2) + "\n");
  WriteSceneFacts(world, path("scene_facts.json"));
  std::cout << "wrote main.png, main_depth.png, main_segmentation.png, main_robot_only.png, "
               "wrist.png, wrist_depth.png, wrist_segmentation.png, segments.json, "
               "scene_facts.json to "
            << out_dir << "\n"
            << "renderer: " << renderer.GlRenderer() << " (" << renderer.GlVersion() << ")\n";
  return 0;
}

}  // namespace wiser::benchmark
