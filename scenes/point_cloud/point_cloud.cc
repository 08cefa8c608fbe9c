#include "scenes/point_cloud/point_cloud.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <pcl/filters/crop_box.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/pcl_config.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace wiser::scenes {
namespace {

const std::string kWho = "BuildPointCloud: ";

// The shortest text that reads back as the same value (std::to_string would
// print 1e-9 as 0.000000).
std::string Num(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}
std::string Num(float value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

std::string Size(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void ValidateInputs(const ImageDepth& depth, const ImageRgb8* rgb, const CameraSpec& camera,
                    const Eigen::Isometry3d& X_WC, const PointCloudOptions& options) {
  const std::size_t pixels = static_cast<std::size_t>(std::max(depth.width, 0)) *
                             static_cast<std::size_t>(std::max(depth.height, 0));
  if (depth.width <= 0 || depth.height <= 0 || depth.data.size() != pixels) {
    throw std::invalid_argument(kWho + "depth image is " + Size(depth.width, depth.height) +
                                " with " + std::to_string(depth.data.size()) +
                                " values; valid: positive width and height and width x height "
                                "values");
  }
  if (camera.width != depth.width || camera.height != depth.height) {
    throw std::invalid_argument(kWho + "camera '" + camera.name + "' is " +
                                Size(camera.width, camera.height) + " but the depth image is " +
                                Size(depth.width, depth.height) + "; valid: the same size");
  }
  if (!(camera.fov_y_deg > 0 && camera.fov_y_deg < 180)) {
    throw std::invalid_argument(kWho + "camera '" + camera.name + "' has fov_y_deg " +
                                Num(camera.fov_y_deg) + "; valid: (0, 180)");
  }
  if (!X_WC.matrix().allFinite()) {
    throw std::invalid_argument(kWho +
                                "camera pose X_WC has a non-finite entry; valid: a finite "
                                "rigid transform");
  }
  if (rgb != nullptr && (rgb->width != depth.width || rgb->height != depth.height ||
                         rgb->data.size() != 3 * pixels)) {
    throw std::invalid_argument(kWho + "rgb image is " + Size(rgb->width, rgb->height) + " with " +
                                std::to_string(rgb->data.size()) +
                                " bytes but the depth image is " + Size(depth.width, depth.height) +
                                "; valid: the same size with " + std::to_string(3 * pixels) +
                                " bytes");
  }
  if (!(options.voxel_m >= 0) || !std::isfinite(options.voxel_m)) {
    throw std::invalid_argument(kWho + "voxel_m " + Num(options.voxel_m) +
                                " is invalid; valid: 0 (no down-sampling) or a finite size > 0 "
                                "in metres");
  }
  const char* const axes = "xyz";
  for (int a = 0; a < 3; ++a) {
    const double lo = options.workspace_min_W[a];
    const double hi = options.workspace_max_W[a];
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo <= hi)) {
      throw std::invalid_argument(kWho + "workspace " + axes[a] + " range [" + Num(lo) + ", " +
                                  Num(hi) + "] is invalid; valid: finite bounds with min <= max");
    }
  }
}

// VoxelGrid indexes voxels with 32-bit ints over the points' bounding box; past
// that it only warns and returns its input unchanged. Repeat its count (same
// single-precision arithmetic) and throw instead.
template <typename PointT>
void CheckVoxelCount(const pcl::PointCloud<PointT>& cloud, double voxel_m) {
  const float leaf = static_cast<float>(voxel_m);
  Eigen::Array3f lo = Eigen::Array3f::Constant(std::numeric_limits<float>::max());
  Eigen::Array3f hi = Eigen::Array3f::Constant(std::numeric_limits<float>::lowest());
  for (const PointT& point : cloud.points) {
    const Eigen::Array3f p(point.x, point.y, point.z);
    lo = lo.min(p);
    hi = hi.max(p);
  }
  const float inverse_leaf = 1.0f / leaf;
  double voxels = 1;
  for (int a = 0; a < 3; ++a) {
    voxels *= std::floor(static_cast<double>((hi[a] - lo[a]) * inverse_leaf)) + 1;
  }
  const double limit = std::numeric_limits<std::int32_t>::max();
  if (voxels > limit) {
    const Eigen::Array3f extent = hi - lo;
    throw std::invalid_argument(
        kWho + "voxel_m " + Num(voxel_m) + " is too small for the cropped " +
        "points, which span " + Num(extent[0]) + " x " + Num(extent[1]) + " x " + Num(extent[2]) +
        " m: " + Num(voxels) + " voxels; valid: at most " + Num(limit) + " voxels");
  }
}

// Back-projects every hit pixel into W, in pixel order.
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr BackProject(const ImageDepth& depth, const ImageRgb8* rgb,
                                                  const CameraSpec& camera,
                                                  const Eigen::Isometry3d& X_WC) {
  const int width = depth.width;
  const int height = depth.height;
  // Ray through the centre of pixel (col, row), scaled to z_C = 1.
  std::vector<double> x_per_z(width);
  std::vector<double> y_per_z(height);
  for (int col = 0; col < width; ++col) x_per_z[col] = (col + 0.5 - camera.cx()) / camera.fx();
  for (int row = 0; row < height; ++row) y_per_z[row] = (row + 0.5 - camera.cy()) / camera.fy();
  const Eigen::Matrix3d R_WC = X_WC.linear();
  const Eigen::Vector3d p_WC = X_WC.translation();

  auto cloud = std::make_shared<pcl::PointCloud<PointT>>();
  cloud->reserve(depth.data.size());
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * width + col;
      const float d = depth.data[i];
      if (d == 0.0f) continue;  // no hit
      if (!(d > 0.0f) || !std::isfinite(d)) {
        throw std::invalid_argument(kWho + "depth at pixel (col " + std::to_string(col) + ", row " +
                                    std::to_string(row) + ") is " + Num(d) +
                                    "; valid: 0 (no hit) or a finite distance > 0 in metres");
      }
      const Eigen::Vector3d p_CP(x_per_z[col] * d, y_per_z[row] * d, d);
      const Eigen::Vector3d p_WP = R_WC * p_CP + p_WC;
      PointT point;
      point.x = static_cast<float>(p_WP.x());
      point.y = static_cast<float>(p_WP.y());
      point.z = static_cast<float>(p_WP.z());
      if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) {
        point.r = rgb->data[3 * i];
        point.g = rgb->data[3 * i + 1];
        point.b = rgb->data[3 * i + 2];
      }
      cloud->push_back(point);
    }
  }
  cloud->is_dense = true;  // every point is finite
  return cloud;
}

template <typename PointT>
PointCloud Build(const ImageDepth& depth, const ImageRgb8* rgb, const CameraSpec& camera,
                 const Eigen::Isometry3d& X_WC, const PointCloudOptions& options) {
  auto cloud = BackProject<PointT>(depth, rgb, camera, X_WC);

  if (!cloud->empty()) {
    // CropBox keeps the input order; its bounds are inclusive.
    auto cropped = std::make_shared<pcl::PointCloud<PointT>>();
    pcl::CropBox<PointT> crop;
    crop.setInputCloud(cloud);
    crop.setMin(Eigen::Vector4f(static_cast<float>(options.workspace_min_W.x()),
                                static_cast<float>(options.workspace_min_W.y()),
                                static_cast<float>(options.workspace_min_W.z()), 1.0f));
    crop.setMax(Eigen::Vector4f(static_cast<float>(options.workspace_max_W.x()),
                                static_cast<float>(options.workspace_max_W.y()),
                                static_cast<float>(options.workspace_max_W.z()), 1.0f));
    crop.filter(*cropped);
    cloud = cropped;
  }

  if (options.voxel_m > 0 && !cloud->empty()) {
    // VoxelGrid (single-threaded) sorts the points by voxel index and replaces
    // each voxel's points by their centroid, colours averaged per channel.
    auto down = std::make_shared<pcl::PointCloud<PointT>>();
    pcl::VoxelGrid<PointT> grid;
    const float leaf = static_cast<float>(options.voxel_m);
    CheckVoxelCount(*cloud, options.voxel_m);
    grid.setInputCloud(cloud);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(*down);
    cloud = down;
  }

  PointCloud result;
  result.xyz_W.reserve(3 * cloud->size());
  if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) result.rgb.reserve(3 * cloud->size());
  for (const PointT& point : cloud->points) {
    result.xyz_W.push_back(point.x);
    result.xyz_W.push_back(point.y);
    result.xyz_W.push_back(point.z);
    if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) {
      result.rgb.push_back(point.r);
      result.rgb.push_back(point.g);
      result.rgb.push_back(point.b);
    }
  }
  return result;
}

}  // namespace

PointCloud BuildPointCloud(const ImageDepth& depth, const ImageRgb8* rgb, const CameraSpec& camera,
                           const Eigen::Isometry3d& X_WC, const PointCloudOptions& options) {
  ValidateInputs(depth, rgb, camera, X_WC, options);
  if (rgb != nullptr) return Build<pcl::PointXYZRGB>(depth, rgb, camera, X_WC, options);
  return Build<pcl::PointXYZ>(depth, nullptr, camera, X_WC, options);
}

std::string PclVersion() { return PCL_VERSION_PRETTY; }

}  // namespace wiser::scenes
