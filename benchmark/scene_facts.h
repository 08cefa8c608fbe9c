// The scene facts that Python reads instead of copying them: each camera's
// intrinsics and pose, the table layout (scenes/layout.h) and the shapes the
// picture renderer draws (tasks/picture_shapes.h). `wiser facts` writes them
// to a file, and `wiser render`, `wiser demos` and `wiser corpus` write them
// as scene_facts.json beside their images, all through WriteSceneFacts, so a
// folder of images names the camera that took them.
//
// Format (schema_version 1), sorted keys; metres, degrees where named, pixels:
//   cameras.<main|wrist>: width, height, fov_y_deg, fx, fy, cx, cy, near_m,
//     far_m, and X_WC = {rotation: R_WC row-major 3 x 3, translation: p_WC}
//     (camera frame C: +z optical axis, +x image-right, +y image-down); the
//     main camera's is fixed, the wrist camera's is the one at the reset
//     configuration (it moves with the arm: link `mounted_on`).
//   layout: cube_edge, cube_x, cube_y[4], cube_z, picture_size, picture_x,
//     picture_y[3], picture_z, goal_z.
//   picture_shapes: the shape names, sorted.
// Pure functions of the world; safe from any thread.
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "scenes/world.h"

namespace wiser::benchmark {

// The facts of `world` (its cameras; the layout and shapes are the same for
// every world).
nlohmann::json SceneFacts(const std::shared_ptr<const scenes::World>& world);

// Writes SceneFacts(world) to `path` atomically (temp file + rename). Throws
// std::runtime_error naming the file if it cannot be written.
void WriteSceneFacts(const std::shared_ptr<const scenes::World>& world, const std::string& path);

// The same for the test-card scene with a `wrist_size` square wrist camera,
// its pictures generated in `cards_dir`: for commands that build no world of
// their own before they write (`wiser facts`, `wiser corpus`).
void WriteSceneFacts(const std::string& cards_dir, int wrist_size, const std::string& path,
                     const std::string& robot = "panda");

}  // namespace wiser::benchmark
