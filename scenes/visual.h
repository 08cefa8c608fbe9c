// Visual description of a scene for the renderer, independent of Simbody.
//
// A SceneVisuals lists rigid bodies, each with primitive shapes fixed in the
// body frame; a frame to render is one pose X_WB per body, in the same order.
// Built once per scene and immutable afterwards; the renderer copies what it
// needs at construction.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scenes/image.h"

namespace wiser::scenes {

enum class ShapeType {
  kBox,       // dims = half extents (x, y, z)
  kCylinder,  // dims = (radius, half length along z, unused)
  kSphere,    // dims = (radius, unused, unused)
  kCapsule,   // dims = (radius, half length of the straight part along z, unused)
  kPlane,     // dims = (half extent x, half extent y, unused); lies in z = 0, faces +z
};

struct Shape {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();  // shape S in body B
};

struct VisualGeometry {
  Shape shape;
  Eigen::Vector4f rgba{0.8f, 0.8f, 0.8f, 1.0f};
  // Index into SceneVisuals::textures, or -1. Only planes are textured: the
  // image spans the whole plane, image-right along the plane's +x axis and
  // image-up along its +y axis (texture coordinates u = x, v = y).
  int texture = -1;
};

struct VisualBody {
  std::string name;
  std::uint16_t segment_id = 0;  // > 0; unique per object
  bool is_robot = false;         // drawn in robot-only renders
  std::vector<VisualGeometry> geometries;
};

struct SceneVisuals {
  std::vector<VisualBody> bodies;
  std::vector<ImageRgb8> textures;
};

// A pinhole camera. The camera frame C follows the OpenCV convention: +z along
// the optical axis, +x to image-right, +y to image-down.
struct CameraSpec {
  std::string name;
  int width = 0;
  int height = 0;
  double fov_y_deg = 0;  // vertical field of view
  double near_m = 0.01;
  double far_m = 100.0;

  double fy() const;  // focal length in pixels
  double fx() const { return fy(); }
  double cx() const { return 0.5 * width; }
  double cy() const { return 0.5 * height; }
};

// Pose of a camera at `eye` looking at `target` with `up` as the world's up
// direction, in the OpenCV convention above. Throws if eye == target or the
// view direction is parallel to `up`.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up);

}  // namespace wiser::scenes
