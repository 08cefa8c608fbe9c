// The scene and physics flags of `wiser render`, `wiser grasp-check` and
// `wiser bench sim`: the test-card scene, the wrist camera size and the
// physics options (integrator, armatures, contact stiffness).
#pragma once

#include <memory>
#include <string>

#include "benchmark/cli/cli_flags.h"
#include "scenes/world.h"

namespace wiser::benchmark {

struct SceneFlags {
  std::string cards_dir = "wiser-cache/cards";
  int wrist_size = 128;
  scenes::PhysicsOptions physics;
  double armature_scale = 1.0;

  void Register(FlagParser& flags);
  // The test-card scene with these options.
  std::shared_ptr<const scenes::World> Build() const;
};

}  // namespace wiser::benchmark
