#include "tasks/scene_setup.h"

#include <cmath>
#include <random>

#include "tasks/pictures.h"

namespace wiser::tasks {

scenes::SceneDescription DescribeScene(const Scene& scene, const std::string& picture_cache) {
  scenes::SceneDescription d;
  for (const CubeColor& cube : scene.cubes) d.cubes.push_back({cube.name, cube.rgb});
  for (const Picture& picture : scene.pictures) {
    d.pictures.push_back({picture.id, CachedPicture(picture.source, picture_cache)});
  }
  return d;
}

std::shared_ptr<const scenes::World> BuildWorld(const Scene& scene, const WorldOptions& options) {
  scenes::SceneDescription description = DescribeScene(scene, options.picture_cache);
  description.robot = options.robot;
  description.wrist_width = description.wrist_height = options.wrist_size;
  description.physics = options.physics;
  return scenes::World::Build(description);
}

std::uint64_t MixSeed(std::uint64_t seed, const std::string& text, std::uint64_t index) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  const auto splitmix = [](std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  };
  return splitmix(splitmix(splitmix(seed) ^ h) ^ index);
}

scenes::JointVector DemoStart(const TaskId& task, int episode, std::uint64_t seed,
                              const scenes::RobotSpec& robot) {
  scenes::JointVector q = robot.reset;
  if (episode == 0) return q;
  std::mt19937_64 rng(MixSeed(seed, task.ToString(), static_cast<std::uint64_t>(episode)));
  // Box-Muller on the raw generator: std::normal_distribution's algorithm is
  // left to the standard library, this is the same everywhere.
  const int arm = robot.arm_joints;
  for (int i = 0; i < arm; i += 2) {
    const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;          // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1));
    q[i] += kDemoStartNoiseRad * r * std::cos(2.0 * scenes::kPi * u2);
    if (i + 1 < arm) {
      q[i + 1] += kDemoStartNoiseRad * r * std::sin(2.0 * scenes::kPi * u2);
    }
  }
  return q;
}

}  // namespace wiser::tasks
