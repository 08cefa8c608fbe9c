// The flags of the commands that build the test-card scene (`wiser render`,
// `wiser grasp-check`, `wiser bench sim`): its pictures' folder, the wrist
// camera size, the robot and the physics. --physics-version picks a version; the other
// physics flags change single parameters of it, for experiments (evaluations
// always use a version unchanged).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "scenes/world.h"
#include "tasks/pictures.h"

namespace wiser::benchmark {

// The value of --physics-version N in `args`, read ahead of the other flags
// so that their defaults can be that version's; the latest version when the
// flag is absent or unusable (FlagParser then reports the bad value).
int PhysicsVersionFlag(const std::vector<std::string>& args);

// Registers --robot (panda | xarm6, scenes/robot.h) on `flags`, into `robot`.
void AddRobotFlag(FlagParser& flags, std::string* robot);

struct SceneFlags {
  std::string robot = "panda";
  std::string cards_dir = tasks::UserCacheDir() + "/cards";
  int wrist_size = 128;
  int physics_version = scenes::kLatestPhysicsVersion;
  scenes::PhysicsOptions physics;
  double armature_scale = 1.0;

  // Registers the flags; `args` are the command's arguments (for
  // --physics-version, see PhysicsVersionFlag).
  void Register(FlagParser& flags, const std::vector<std::string>& args);
  // The physics the flags give (the version's, with the changes asked for).
  scenes::PhysicsOptions Physics() const;
  // Whether Physics() is exactly physics version `physics_version`.
  bool IsPlainVersion() const;
  // The test-card scene with Physics().
  std::shared_ptr<const scenes::World> Build() const;
};

}  // namespace wiser::benchmark
