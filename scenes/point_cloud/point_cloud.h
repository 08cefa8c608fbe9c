// A coloured point cloud of the workspace, back-projected from one depth image.
//
// BuildPointCloud turns a rendered (or sensed) depth image and, optionally, its
// RGB image into world-frame points: pinhole back-projection, a crop to the
// workspace box and a voxel-grid down-sampling (PCL CropBox and VoxelGrid; PCL
// types stay inside point_cloud.cc). The result is a plain value type that owns
// its vectors. BuildPointCloud keeps no state: call it from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scenes/image.h"
#include "scenes/visual.h"

namespace wiser::scenes {

struct PointCloudOptions {
  // Workspace crop in the world frame (metres); points outside are dropped.
  // The bounds are inclusive and compared in single precision (float).
  Eigen::Vector3d workspace_min_W{-0.75, -0.5, -0.005};
  Eigen::Vector3d workspace_max_W{0.35, 0.5, 0.6};
  // Voxel-grid leaf size (metres, cubic voxels aligned with the world axes at
  // multiples of voxel_m); 0 disables down-sampling.
  double voxel_m = 0.005;
};

struct PointCloud {
  std::vector<float> xyz_W;       // N x 3, world frame, metres, row-major
  std::vector<std::uint8_t> rgb;  // N x 3 (empty if no rgb image was given)

  std::size_t size() const { return xyz_W.size() / 3; }
};

// Back-projects `depth` (metres along the optical axis, 0 = no hit; see
// ImageDepth) through the pinhole `camera` at pose X_WC (camera frame in the
// OpenCV convention, see CameraSpec; pixel (col, row) is the ray through its
// centre (col + 0.5, row + 0.5)), keeps the points inside the workspace box and,
// if options.voxel_m > 0, replaces the points of each occupied voxel by their
// centroid (and mean colour). Pixels with depth 0 are skipped. `rgb` may be
// nullptr; if given, it must have depth's size and each point takes its pixel's
// colour.
//
// Order (deterministic: same inputs give bitwise-identical output):
//  - voxel_m == 0: pixel order, top row first, left to right in each row;
//  - voxel_m > 0: one point per occupied voxel in ascending voxel index, x
//    fastest, then y, then z (PCL VoxelGrid's order; it runs on one thread and
//    its sort is a deterministic function of the input).
//
// Throws std::invalid_argument naming the bad value if:
//  - depth is empty or its data does not hold width x height values;
//  - the camera's size differs from depth's or its fov_y_deg is not in (0, 180);
//  - X_WC has a non-finite entry;
//  - rgb is given and its size or data length differs from depth's;
//  - a depth value is negative, NaN or infinite;
//  - voxel_m is negative or not finite;
//  - a workspace bound is not finite, or min > max on an axis;
//  - voxel_m is so small that the bounding box of the cropped points holds more
//    voxels than PCL's VoxelGrid can index (2^31 - 1; at 5 mm, a box of more
//    than 6 m on each side).
PointCloud BuildPointCloud(const ImageDepth& depth, const ImageRgb8* rgb, const CameraSpec& camera,
                           const Eigen::Isometry3d& X_WC, const PointCloudOptions& options = {});

// The PCL version this library was built with ("1.13.0"), for run provenance.
std::string PclVersion();

}  // namespace wiser::scenes
