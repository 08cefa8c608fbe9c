// Frame-time measurement for the Renderer, the entry point of `wiser bench`.
//
// Times whole Render() calls (drawing and readback) with a steady clock; the
// caller owns the renderer and picks what to render. Single-threaded: it uses
// the renderer exclusively for the duration of the call.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "scenes/render/renderer.h"
#include "scenes/visual.h"

namespace wiser::scenes {

struct RenderTiming {
  double median_ms = 0;  // median frame time
  double p90_ms = 0;     // 90th percentile (nearest rank)
  int frames = 0;        // timed frames (warm-up excluded)
};

// Renders 3 warm-up frames, then `frames` timed frames of the same camera,
// poses and request, and returns their statistics in milliseconds.
// Throws std::invalid_argument if frames < 1, and whatever Render() throws.
RenderTiming TimeRenderer(Renderer& renderer, const CameraSpec& camera,
                          const Eigen::Isometry3d& X_WC, const std::vector<Eigen::Isometry3d>& X_WB,
                          const RenderRequest& request, int frames);

}  // namespace wiser::scenes
