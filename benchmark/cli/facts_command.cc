// `wiser facts`: the scene facts Python reads (benchmark/scene_facts.h).
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/scene_flags.h"
#include "benchmark/scene_facts.h"

namespace wiser::benchmark {

int FactsCommand(const std::vector<std::string>& args) {
  // The test-card scene of `wiser render`, whose defaults these are.
  SceneFlags scene;
  std::string out;
  FlagParser flags("facts",
                   "Write the scene facts that Python reads instead of copying them: each\n"
                   "camera's intrinsics and pose, the table layout and the picture shapes\n"
                   "(JSON; the format is in benchmark/scene_facts.h). `wiser render`, `wiser\n"
                   "demos` and `wiser corpus` write the same as OUT/scene_facts.json.");
  flags.AddString("out", &out, "JSON file to write (required)");
  flags.AddString("cards-dir", &scene.cards_dir,
                  "folder for the test-card scene's generated pictures");
  flags.AddInt("wrist-size", &scene.wrist_size, "wrist camera width and height", 16, 2048);
  AddRobotFlag(flags, &scene.robot);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (out.empty()) throw UsageError("--out: give the JSON file to write");
  WriteSceneFacts(scene.cards_dir, scene.wrist_size, out, scene.robot);
  std::cout << "wrote " << out << "\n";
  return 0;
}

}  // namespace wiser::benchmark
