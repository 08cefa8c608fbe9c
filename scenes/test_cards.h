// Three simple picture cards (circle, triangle, square) for the default scene
// used by `wiser render` and the grasp check, before the task catalog's
// pictures exist. Drawn with OpenCV, deterministic.
#pragma once

#include <string>
#include <vector>

namespace wiser::scenes {

// Writes card-circle.png, card-triangle.png, card-square.png (256 x 256, white
// background) into `dir` (created if missing) and returns their paths in slot
// order. Throws std::runtime_error naming the path if a file cannot be written.
std::vector<std::string> WriteTestCards(const std::string& dir);

}  // namespace wiser::scenes
