// Frame-time measurement for the Renderer (see render_bench.h).
#include "scenes/render/render_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace wiser::scenes {

RenderTiming TimeRenderer(Renderer& renderer, const CameraSpec& camera,
                          const Eigen::Isometry3d& X_WC, const std::vector<Eigen::Isometry3d>& X_WB,
                          const RenderRequest& request, int frames) {
  if (frames < 1) {
    throw std::invalid_argument("TimeRenderer: frames " + std::to_string(frames) +
                                " is not positive; valid: >= 1");
  }
  // Warm-up: the first frames compile shader variants and allocate the
  // framebuffer for this size.
  constexpr int kWarmUpFrames = 3;
  for (int i = 0; i < kWarmUpFrames; ++i) renderer.Render(camera, X_WC, X_WB, request);

  std::vector<double> ms(static_cast<std::size_t>(frames));
  for (double& t : ms) {
    const auto start = std::chrono::steady_clock::now();
    const RenderOutput output = renderer.Render(camera, X_WC, X_WB, request);
    const auto stop = std::chrono::steady_clock::now();
    t = std::chrono::duration<double, std::milli>(stop - start).count();
  }
  std::sort(ms.begin(), ms.end());
  const std::size_t n = ms.size();
  RenderTiming timing;
  timing.frames = frames;
  timing.median_ms = n % 2 == 1 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
  const auto rank =
      static_cast<std::size_t>(std::ceil(0.9 * static_cast<double>(n)));  // nearest rank, 1-based
  timing.p90_ms = ms[std::max<std::size_t>(rank, 1) - 1];
  return timing;
}

}  // namespace wiser::scenes
