// A width x height RGB image of one colour, for tests that hand images to scorers.
#pragma once

#include <cstdint>

#include "scenes/image.h"

namespace wiser::test_support {

inline scenes::ImageRgb8 Solid(int width, int height, int r, int g, int b) {
  scenes::ImageRgb8 image;
  image.width = width;
  image.height = height;
  image.data.reserve(static_cast<size_t>(width) * height * 3);
  for (int i = 0; i < width * height; ++i) {
    image.data.push_back(static_cast<std::uint8_t>(r));
    image.data.push_back(static_cast<std::uint8_t>(g));
    image.data.push_back(static_cast<std::uint8_t>(b));
  }
  return image;
}

}  // namespace wiser::test_support
