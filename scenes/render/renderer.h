// Offscreen OpenGL renderer (OSMesa, llvmpipe) for the WISER scene.
//
// Renders RGB, depth and segmentation for any pinhole camera and any set of
// body poses, without touching physics; the robot-only mode draws only the
// bodies marked is_robot on black. One Renderer owns one OSMesa context and
// its GL objects: use it from one thread at a time (it makes its context
// current on every call). Create one per thread/process for parallel work.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scenes/image.h"
#include "scenes/visual.h"

namespace wiser::scenes {

enum class RenderMode {
  kFull,       // everything, with lighting and shadows
  kRobotOnly,  // only bodies with is_robot, background black
};

struct RenderRequest {
  RenderMode mode = RenderMode::kFull;
  bool rgb = true;
  bool depth = false;
  bool segmentation = false;
};

struct RenderOutput {
  ImageRgb8 rgb;            // empty unless requested
  ImageDepth depth;         // empty unless requested
  ImageLabel segmentation;  // empty unless requested
};

// Caller-owned buffers for Renderer::RenderInto, each of the camera's
// width * height pixels, rows top-down: rgb 3 bytes per pixel, depth one float
// (metres), segmentation one id. Each requested image needs its buffer.
struct RenderTargets {
  std::uint8_t* rgb = nullptr;
  float* depth = nullptr;
  std::uint16_t* segmentation = nullptr;
};

struct RendererOptions {
  bool shadows = true;
  int shadow_map_size = 1024;
};

class Renderer {
 public:
  // Creates the OSMesa context and uploads geometry and textures.
  // Throws std::runtime_error with the reason if no usable context can be
  // created (OSMesa missing, GALLIUM_DRIVER naming an unknown driver, OpenGL
  // older than 4.3), and std::invalid_argument naming the bad value if the
  // scene is invalid (bad texture index, empty texture, zero segment id, bad
  // shape dimensions).
  explicit Renderer(const SceneVisuals& visuals, RendererOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders one frame. `X_WB` holds one pose per SceneVisuals body, in order;
  // `X_WC` is the camera pose (OpenCV convention, see CameraSpec).
  // Throws std::invalid_argument if X_WB has the wrong size or the camera is
  // invalid (non-positive size, fov outside (0, 180)).
  RenderOutput Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                      const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request);
  // The same images written straight into `targets` (no allocation or copy
  // per frame; recorders append frames into one buffer this way). Throws as
  // Render does, and std::invalid_argument if a requested image has no buffer.
  void RenderInto(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                  const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request,
                  const RenderTargets& targets);

  // GL_RENDERER / GL_VERSION strings, for run provenance.
  std::string GlRenderer() const;
  std::string GlVersion() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wiser::scenes
