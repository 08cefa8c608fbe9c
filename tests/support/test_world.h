// Shared fixtures for tests that need a simulated world.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "scenes/world.h"

namespace wiser::testing {

// A per-user temporary folder for generated test assets.
inline std::string TestAssetDir() {
  return (std::filesystem::temp_directory_path() / "wiser-test-assets").string();
}

// The default scene (red, green, blue, yellow cubes; three test cards), built
// once per test binary and shared (a World is immutable).
inline std::shared_ptr<const scenes::World> DefaultTestWorld() {
  static const std::shared_ptr<const scenes::World> world =
      scenes::World::Build(scenes::DefaultSceneDescription(TestAssetDir()));
  return world;
}

}  // namespace wiser::testing
