// `wiser grasp-check`: the scripted pick, carry, hold and release (a physics check).
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/scene_flags.h"
#include "scenes/simulation.h"
#include "tasks/grasp_check.h"

namespace wiser::benchmark {

int GraspCheckCommand(const std::vector<std::string>& args) {
  tasks::GraspCheckOptions options;
  SceneFlags scene;
  FlagParser flags("grasp-check",
                   "Close on a cube, lift it 8 cm, carry it 20 cm sideways, hold 3 s, lower,\n"
                   "open. Passes when the cube follows the hand within 5 mm, the other cubes\n"
                   "move < 1 mm and the released cube rests on the table. Exit 1 on failure.");
  flags.AddInt("cube-slot", &options.cube_slot, "cube to pick (0 = image-left)", 0, 3);
  flags.AddDouble("hold-s", &options.hold_s, "seconds to hold the cube still", 0, 30);
  scene.Register(flags, args);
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

}  // namespace wiser::benchmark
