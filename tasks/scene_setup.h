// From catalog data to a simulator scene, and the seeded start states.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "scenes/world.h"
#include "tasks/catalog.h"

namespace wiser::tasks {

// The simulator description of a catalog scene: its cube colours and its
// pictures (generated into `picture_cache` on first use, see pictures.h).
scenes::SceneDescription DescribeScene(const Scene& scene, const std::string& picture_cache);

// What a command chooses about the world of a catalog scene; the defaults are
// those of scenes::SceneDescription.
struct WorldOptions {
  std::string picture_cache;       // folder for generated pictures (pictures.h)
  scenes::PhysicsOptions physics;  // a run's: PhysicsOptions::ForVersion(version)
  int wrist_size = scenes::SceneDescription{}.wrist_width;  // wrist camera width = height (px)
  std::string robot = scenes::SceneDescription{}.robot;     // a scenes::RobotByName name
};

// The one way to build the world of a catalog scene: DescribeScene, then the
// options, then scenes::World::Build. Throws what those throw.
std::shared_ptr<const scenes::World> BuildWorld(const Scene& scene, const WorldOptions& options);

// Standard deviation of the arm-joint noise of demonstration starts (rad).
inline constexpr double kDemoStartNoiseRad = 0.05;

// Start configuration of demonstration `episode` of `task`: episode 0 is the
// exact reset pose; others add N(0, 0.05 rad) to each arm joint (fingers
// open), from a generator seeded by (seed, task id, episode) alone, so a start
// depends on neither order nor sharding.
// `robot`'s arm joints and reset pose (the Panda's noise draws are what they
// always were: the pairs of draws run over its 7 joints).
scenes::JointVector DemoStart(const TaskId& task, int episode, std::uint64_t seed,
                              const scenes::RobotSpec& robot);

// A 64-bit seed from (seed, text, index): FNV-1a of the text mixed with
// SplitMix64. Same inputs, same seed, on every platform.
std::uint64_t MixSeed(std::uint64_t seed, const std::string& text, std::uint64_t index);

}  // namespace wiser::tasks
