// Image containers shared by the simulator, the renderer and the policy layer.
//
// Plain value types: row-major, top row first (image convention, not OpenGL's),
// no ownership beyond the vector each holds. Safe to copy between threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wiser::scenes {

// 8-bit RGB, 3 bytes per pixel, row-major from the top-left pixel.
struct ImageRgb8 {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // size width * height * 3

  bool operator==(const ImageRgb8& o) const {
    return width == o.width && height == o.height && data == o.data;
  }
  bool operator!=(const ImageRgb8& o) const { return !(*this == o); }
};

// Depth along the camera's optical axis in metres; 0 where no surface was hit.
struct ImageDepth {
  int width = 0;
  int height = 0;
  std::vector<float> data;  // size width * height

  bool operator==(const ImageDepth& o) const {
    return width == o.width && height == o.height && data == o.data;
  }
  bool operator!=(const ImageDepth& o) const { return !(*this == o); }
};

// One segment id per pixel; 0 is background (no object). Ids are assigned by
// the scene (see SceneVisuals), one per robot link, cube, picture and the table.
struct ImageLabel {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> data;  // size width * height

  bool operator==(const ImageLabel& o) const {
    return width == o.width && height == o.height && data == o.data;
  }
  bool operator!=(const ImageLabel& o) const { return !(*this == o); }
};

// Reads a PNG/JPEG file into RGB (alpha composited onto white).
// Throws std::runtime_error naming the path if it is missing or not an image.
ImageRgb8 ReadImageRgb(const std::string& path);

// Writes `image` as PNG atomically (temporary file + rename).
// Throws std::runtime_error naming the path on failure.
void WritePng(const std::string& path, const ImageRgb8& image);

// Visualisations for humans: depth mapped to grey (near = white, far = black,
// no hit = black) over [min_m, max_m]; labels mapped to distinct colours
// (0 = black), the same id always to the same colour.
ImageRgb8 DepthToRgb(const ImageDepth& depth, float min_m, float max_m);
ImageRgb8 LabelsToRgb(const ImageLabel& labels);

}  // namespace wiser::scenes
