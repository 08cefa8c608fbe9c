// Tests for BuildPointCloud (scenes/point_cloud): exact back-projection of
// synthetic depth images, the crop, the voxel grid and its order, the main
// camera's rendered view of the default world (table top, cube tops, colours),
// determinism, and every documented error.
#include "scenes/point_cloud/point_cloud.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenes/layout.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "scenes/visual.h"
#include "scenes/world.h"
#include "tests/support/test_world.h"

namespace wiser::scenes {
namespace {

using ::testing::HasSubstr;

CameraSpec MakeCamera(int width, int height, double fov_y_deg) {
  CameraSpec camera;
  camera.name = "test";
  camera.width = width;
  camera.height = height;
  camera.fov_y_deg = fov_y_deg;
  return camera;
}

ImageDepth ConstantDepth(int width, int height, float depth_m) {
  return ImageDepth{width, height,
                    std::vector<float>(static_cast<std::size_t>(width) * height, depth_m)};
}

// A box that crops nothing in these tests.
PointCloudOptions NoCropNoVoxels() {
  PointCloudOptions options;
  options.workspace_min_W = Eigen::Vector3d::Constant(-100);
  options.workspace_max_W = Eigen::Vector3d::Constant(100);
  options.voxel_m = 0;
  return options;
}

Eigen::Vector3d PointAt(const PointCloud& cloud, std::size_t i) {
  return {cloud.xyz_W[3 * i], cloud.xyz_W[3 * i + 1], cloud.xyz_W[3 * i + 2]};
}

template <typename Exception>
std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Exception& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<other exception> ") + e.what();
  }
  return "<no exception>";
}

// The voxel holding `p`, computed as PCL's VoxelGrid does (single precision,
// grid aligned with multiples of the leaf size).
std::array<int, 3> VoxelOf(const PointCloud& cloud, std::size_t i, double voxel_m) {
  const float inverse_leaf = 1.0f / static_cast<float>(voxel_m);
  std::array<int, 3> key{};
  for (int a = 0; a < 3; ++a) {
    key[a] = static_cast<int>(std::floor(cloud.xyz_W[3 * i + a] * inverse_leaf));
  }
  return key;
}

// --- Synthetic images -------------------------------------------------------

// A camera 1 m above the table looking straight down (image-right = world +x,
// image-down = world -y) sees the plane z = 0 at depth 1 everywhere. With a
// 90 degree field of view on 4 x 4 pixels, fx = fy = 2 px, so pixel centres
// lie at x_C, y_C in {-0.75, -0.25, 0.25, 0.75} m: every world point is known.
TEST(PointCloud, BackProjectionOfAPlaneReproducesKnownWorldPoints) {
  const CameraSpec camera = MakeCamera(4, 4, 90.0);
  const Eigen::Vector3d eye(0.1, -0.2, 1.0);
  const Eigen::Isometry3d X_WC = LookAt(eye, {0.1, -0.2, 0.0}, {0, 1, 0});
  ImageDepth depth = ConstantDepth(4, 4, 1.0f);
  depth.data[2 * 4 + 1] = 0.0f;  // (col 1, row 2): no hit, skipped
  ImageRgb8 rgb{4, 4, std::vector<std::uint8_t>(48)};
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) {
      const std::size_t i = 3 * (static_cast<std::size_t>(row) * 4 + col);
      rgb.data[i] = static_cast<std::uint8_t>(col);
      rgb.data[i + 1] = static_cast<std::uint8_t>(row);
      rgb.data[i + 2] = 200;
    }
  }

  const PointCloud cloud = BuildPointCloud(depth, &rgb, camera, X_WC, NoCropNoVoxels());
  ASSERT_EQ(cloud.size(), 15u);
  ASSERT_EQ(cloud.rgb.size(), 45u);
  const std::array<double, 4> offsets = {-0.75, -0.25, 0.25, 0.75};
  std::size_t i = 0;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) {
      if (row == 2 && col == 1) continue;
      const Eigen::Vector3d expected(0.1 + offsets[col], -0.2 - offsets[row], 0.0);
      // 1e-6 m: float rounding of coordinates below 1 m (2^-24 relative).
      EXPECT_LT((PointAt(cloud, i) - expected).cwiseAbs().maxCoeff(), 1e-6)
          << "pixel (" << col << ", " << row << "): " << PointAt(cloud, i).transpose();
      EXPECT_EQ(cloud.rgb[3 * i], col);
      EXPECT_EQ(cloud.rgb[3 * i + 1], row);
      EXPECT_EQ(cloud.rgb[3 * i + 2], 200);
      ++i;
    }
  }

  // Without an rgb image the points are the same and rgb stays empty.
  const PointCloud plain = BuildPointCloud(depth, nullptr, camera, X_WC, NoCropNoVoxels());
  EXPECT_EQ(plain.xyz_W, cloud.xyz_W);
  EXPECT_TRUE(plain.rgb.empty());
}

// An oblique camera looking at the plane z = 0, with each pixel's depth set to
// where its ray meets the plane: every point must land on the plane and
// project back into the centre of its own pixel.
TEST(PointCloud, ObliqueViewOfAPlaneLandsOnThePlane) {
  const CameraSpec camera = MakeCamera(16, 12, 60.0);
  const Eigen::Vector3d eye(0.5, 0.1, 0.4);
  const Eigen::Isometry3d X_WC = LookAt(eye, {0, 0, 0}, Eigen::Vector3d::UnitZ());
  ImageDepth depth = ConstantDepth(16, 12, 0.0f);
  for (int row = 0; row < 12; ++row) {
    for (int col = 0; col < 16; ++col) {
      const Eigen::Vector3d ray_C((col + 0.5 - camera.cx()) / camera.fx(),
                                  (row + 0.5 - camera.cy()) / camera.fy(), 1.0);
      const Eigen::Vector3d ray_W = X_WC.linear() * ray_C;
      ASSERT_LT(ray_W.z(), 0) << "every ray must hit the plane";
      depth.data[static_cast<std::size_t>(row) * 16 + col] =
          static_cast<float>(-eye.z() / ray_W.z());
    }
  }
  const PointCloud cloud = BuildPointCloud(depth, nullptr, camera, X_WC, NoCropNoVoxels());
  ASSERT_EQ(cloud.size(), 16u * 12u);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p_W = PointAt(cloud, i);
    // Depths up to ~1.5 m rounded to float (~1e-7 m) and coordinates too.
    EXPECT_NEAR(p_W.z(), 0.0, 1e-6) << "point " << i;
    const Eigen::Vector3d p_C = X_WC.inverse() * p_W;
    const double u = camera.fx() * p_C.x() / p_C.z() + camera.cx();
    const double v = camera.fy() * p_C.y() / p_C.z() + camera.cy();
    EXPECT_NEAR(u, static_cast<double>(i % 16) + 0.5, 1e-4) << "point " << i;
    EXPECT_NEAR(v, static_cast<double>(i / 16) + 0.5, 1e-4) << "point " << i;
  }
}

TEST(PointCloud, CropKeepsInclusiveBoundsAndDropsTheRest) {
  // Top-down camera as above: points at x in 0.1 + {-0.75, ..., 0.75}.
  const CameraSpec camera = MakeCamera(4, 4, 90.0);
  const Eigen::Isometry3d X_WC = LookAt({0.1, -0.2, 1.0}, {0.1, -0.2, 0.0}, {0, 1, 0});
  const ImageDepth depth = ConstantDepth(4, 4, 1.0f);
  PointCloudOptions options = NoCropNoVoxels();
  options.workspace_min_W.x() = 0.0;  // keeps columns 2 and 3 (x = 0.35, 0.85)
  options.workspace_max_W.z() = 0.0;  // the plane itself is on the bound: kept
  const PointCloud cloud = BuildPointCloud(depth, nullptr, camera, X_WC, options);
  ASSERT_EQ(cloud.size(), 8u);
  for (std::size_t i = 0; i < cloud.size(); ++i) EXPECT_GT(PointAt(cloud, i).x(), 0.3);

  options.workspace_min_W.z() = 0.5;  // the plane is below: nothing is left
  options.workspace_max_W.z() = 1.0;
  EXPECT_EQ(BuildPointCloud(depth, nullptr, camera, X_WC, options).size(), 0u);
  options.voxel_m = 0.01;
  EXPECT_EQ(BuildPointCloud(depth, nullptr, camera, X_WC, options).size(), 0u);
}

TEST(PointCloud, NoHitsGiveAnEmptyCloud) {
  const CameraSpec camera = MakeCamera(8, 4, 60.0);
  const ImageDepth depth = ConstantDepth(8, 4, 0.0f);
  const ImageRgb8 rgb{8, 4, std::vector<std::uint8_t>(96, 255)};
  const PointCloud cloud = BuildPointCloud(depth, &rgb, camera, Eigen::Isometry3d::Identity());
  EXPECT_EQ(cloud.size(), 0u);
  EXPECT_TRUE(cloud.xyz_W.empty());
  EXPECT_TRUE(cloud.rgb.empty());
}

// --- The rendered main camera view of the default world ---------------------

struct MainView {
  CameraSpec camera;
  Eigen::Isometry3d X_WC;
  RenderOutput images;         // rgb, depth and segmentation
  std::vector<double> cube_z;  // the cubes' centre heights in that state
};

// The default test world at its reset pose, seen by the main camera; rendered
// once per test binary.
const MainView& RenderedMainView() {
  static const MainView view = [] {
    const auto world = wiser::testing::DefaultTestWorld();
    Simulation sim(world);
    sim.Reset();
    Renderer renderer(world->visuals());
    RenderRequest request;
    request.depth = true;
    request.segmentation = true;
    MainView v{world->main_camera(), world->X_WMainCamera(), {}, {}};
    v.images = renderer.Render(v.camera, v.X_WC, sim.VisualPoses(), request);
    for (const Eigen::Isometry3d& X_WB : sim.CubePoses())
      v.cube_z.push_back(X_WB.translation().z());
    return v;
  }();
  return view;
}

std::uint16_t SegmentId(const World& world, SegmentKind kind, int slot) {
  for (const auto& s : world.segments()) {
    if (s.kind == kind && s.slot == slot) return s.id;
  }
  return 0;
}

TEST(PointCloud, RenderedCloudLiesInTheWorkspace) {
  const MainView& view = RenderedMainView();
  const PointCloudOptions options;
  for (const double voxel_m : {0.0, options.voxel_m}) {
    PointCloudOptions o = options;
    o.voxel_m = voxel_m;
    const PointCloud cloud =
        BuildPointCloud(view.images.depth, &view.images.rgb, view.camera, view.X_WC, o);
    EXPECT_GT(cloud.size(), 1000u) << "voxel_m " << voxel_m;
    ASSERT_EQ(cloud.rgb.size(), cloud.xyz_W.size());
    // Kept points pass the float comparison exactly; centroids of kept points
    // lie in the box up to float rounding of a mean (1e-6 m).
    const double slack = voxel_m > 0 ? 1e-6 : 0.0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        const float value = cloud.xyz_W[3 * i + a];
        ASSERT_GE(value, static_cast<float>(options.workspace_min_W[a]) - slack)
            << "point " << i << " axis " << a << " voxel_m " << voxel_m;
        ASSERT_LE(value, static_cast<float>(options.workspace_max_W[a]) + slack)
            << "point " << i << " axis " << a << " voxel_m " << voxel_m;
      }
    }
  }
  // The crop matters: the camera sees table beyond the workspace.
  const PointCloud everything =
      BuildPointCloud(view.images.depth, nullptr, view.camera, view.X_WC, NoCropNoVoxels());
  const PointCloud cropped =
      BuildPointCloud(view.images.depth, nullptr, view.camera, view.X_WC,
                      PointCloudOptions{options.workspace_min_W, options.workspace_max_W, 0.0});
  EXPECT_LT(cropped.size(), everything.size());
}

// Table pixels (by segmentation) back-project onto z = 0. The tolerance,
// 2e-5 m, covers the renderer's float depth buffer: window depth d (steps of
// 2^-24 just below 1) maps to z_C with dz/dd ~ z^2 / near, so one step is
// z^2 * 6e-8 / 0.01 m, 9e-6 m at 1.23 m, the deepest point of the table in the
// workspace (corner x = -0.75, y = +-0.5); float rounding of depth and
// coordinates adds ~1e-7 m. Seen at reset: about 1.2e-6 m.
TEST(PointCloud, TableTopPointsAreAtZeroHeight) {
  const MainView& view = RenderedMainView();
  const auto world = wiser::testing::DefaultTestWorld();
  const std::uint16_t table = SegmentId(*world, SegmentKind::kTable, -1);
  ASSERT_NE(table, 0);
  ImageDepth table_only = view.images.depth;
  for (std::size_t i = 0; i < table_only.data.size(); ++i) {
    if (view.images.segmentation.data[i] != table) table_only.data[i] = 0.0f;
  }
  const PointCloud cloud =
      BuildPointCloud(table_only, nullptr, view.camera, view.X_WC,
                      PointCloudOptions{{-0.75, -0.5, -0.1}, {0.35, 0.5, 0.1}, 0.0});
  ASSERT_GT(cloud.size(), 10000u);
  double max_abs_z = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    max_abs_z = std::max(max_abs_z, std::abs(PointAt(cloud, i).z()));
  }
  std::ostringstream text;
  text << max_abs_z;
  RecordProperty("table_max_abs_z_m", text.str());
  EXPECT_LT(max_abs_z, 2e-5);
}

// Each cube's top face (its simulated centre height at reset + kCubeEdge / 2)
// appears in the default cloud at its layout position, in the cube's colour.
TEST(PointCloud, CubeTopFacesAppearAtTheirLayoutPositions) {
  const MainView& view = RenderedMainView();
  const auto world = wiser::testing::DefaultTestWorld();
  const PointCloud cloud =
      BuildPointCloud(view.images.depth, &view.images.rgb, view.camera, view.X_WC);
  ASSERT_EQ(view.cube_z.size(), static_cast<std::size_t>(kNumCubes));
  // Inside the face by a millimetre so that no side-face point counts.
  const double half = 0.5 * kCubeEdge - 0.001;
  for (int c = 0; c < kNumCubes; ++c) {
    // Cubes rest a few hundredths of a millimetre into the table (the contact
    // springs carry their weight), so the face is a little below kCubeZ's.
    const double top_z = view.cube_z[static_cast<std::size_t>(c)] + 0.5 * kCubeEdge;
    int count = 0;
    Eigen::Vector3d rgb_sum = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d p = PointAt(cloud, i);
      if (std::abs(p.x() - kCubeX) > half || std::abs(p.y() - kCubeY[c]) > half) continue;
      if (p.z() < 0.5 * kCubeEdge) continue;  // the lower part of the front face
      // 1.5 mm: top-face voxels average top-face points only (all at top_z);
      // the face lies just below z = 0.04, a voxel boundary, so the voxels
      // along its edges also average in points of the side faces below it.
      EXPECT_NEAR(p.z(), top_z, 1.5e-3) << "cube " << c << " point " << p.transpose();
      ++count;
      for (int k = 0; k < 3; ++k) rgb_sum[k] += cloud.rgb[3 * i + k];
    }
    // The face spans up to 8 x 8 voxels of 5 mm; 48 are seen inside the 1 mm
    // margin at reset. Most of them must be there.
    RecordProperty("cube_" + std::to_string(c) + "_top_points", std::to_string(count));
    EXPECT_GE(count, 30) << "cube " << c;
    if (count == 0) continue;
    const Eigen::Vector3d mean = rgb_sum / count;
    const Eigen::Vector3f spec = world->description().cubes[c].rgb;
    for (int on = 0; on < 3; ++on) {
      for (int off = 0; off < 3; ++off) {
        if (spec[on] == 1.0f && spec[off] == 0.0f) {
          EXPECT_GT(mean[on], mean[off] + 50) << "cube " << c << " mean rgb " << mean.transpose();
        }
      }
    }
  }
}

TEST(PointCloud, DownSamplingKeepsOnePointPerOccupiedVoxelInVoxelOrder) {
  const MainView& view = RenderedMainView();
  const PointCloudOptions options;
  PointCloudOptions full_options = options;
  full_options.voxel_m = 0;
  const PointCloud full =
      BuildPointCloud(view.images.depth, &view.images.rgb, view.camera, view.X_WC, full_options);
  const PointCloud down =
      BuildPointCloud(view.images.depth, &view.images.rgb, view.camera, view.X_WC, options);
  EXPECT_LT(down.size(), full.size());
  EXPECT_EQ(down.rgb.size(), 3 * down.size());

  std::set<std::array<int, 3>> occupied;
  for (std::size_t i = 0; i < full.size(); ++i) occupied.insert(VoxelOf(full, i, options.voxel_m));
  // Strictly increasing (z, y, x) voxel keys: the documented order, and at
  // most one point per voxel.
  std::set<std::array<int, 3>> kept;
  for (std::size_t i = 0; i < down.size(); ++i) {
    const std::array<int, 3> key = VoxelOf(down, i, options.voxel_m);
    kept.insert(key);
    if (i == 0) continue;
    const std::array<int, 3> previous = VoxelOf(down, i - 1, options.voxel_m);
    ASSERT_LT(std::make_tuple(previous[2], previous[1], previous[0]),
              std::make_tuple(key[2], key[1], key[0]))
        << "point " << i;
  }
  // Each kept point is the centroid of its voxel's points: the kept voxels are
  // exactly the occupied ones.
  EXPECT_EQ(kept.size(), down.size());
  EXPECT_TRUE(kept == occupied) << kept.size() << " kept voxels, " << occupied.size()
                                << " occupied";

  // A coarser grid keeps fewer points.
  PointCloudOptions coarse = options;
  coarse.voxel_m = 0.02;
  EXPECT_LT(BuildPointCloud(view.images.depth, nullptr, view.camera, view.X_WC, coarse).size(),
            down.size());
}

TEST(PointCloud, SameInputsGiveIdenticalBytes) {
  const MainView& view = RenderedMainView();
  for (const double voxel_m : {0.0, 0.005}) {
    PointCloudOptions options;
    options.voxel_m = voxel_m;
    const PointCloud a =
        BuildPointCloud(view.images.depth, &view.images.rgb, view.camera, view.X_WC, options);
    const ImageDepth depth_copy = view.images.depth;
    const ImageRgb8 rgb_copy = view.images.rgb;
    const PointCloud b = BuildPointCloud(depth_copy, &rgb_copy, view.camera, view.X_WC, options);
    ASSERT_EQ(a.xyz_W.size(), b.xyz_W.size()) << "voxel_m " << voxel_m;
    ASSERT_GT(a.size(), 0u);
    EXPECT_EQ(std::memcmp(a.xyz_W.data(), b.xyz_W.data(), sizeof(float) * a.xyz_W.size()), 0)
        << "voxel_m " << voxel_m;
    EXPECT_EQ(a.rgb, b.rgb) << "voxel_m " << voxel_m;
  }
}

// Not a check: prints the size and build time of the default cloud (speed is
// measured by benches, never asserted).
TEST(PointCloud, PrintsDefaultCloudSizeAndBuildTime) {
  const MainView& view = RenderedMainView();
  constexpr int kRepeats = 20;
  std::size_t points = 0;
  double best_ms = std::numeric_limits<double>::infinity();
  for (int r = 0; r < kRepeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const PointCloud cloud =
        BuildPointCloud(view.images.depth, &view.images.rgb, view.camera, view.X_WC);
    const auto stop = std::chrono::steady_clock::now();
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(stop - start).count());
    points = cloud.size();
  }
  std::size_t hits = 0;
  for (const float d : view.images.depth.data) hits += d > 0 ? 1 : 0;
  std::cout << "default point cloud: " << points << " points from " << hits << " hit pixels ("
            << view.camera.width << "x" << view.camera.height << "), best of " << kRepeats
            << " builds " << best_ms << " ms\n";
  RecordProperty("points", std::to_string(points));
  RecordProperty("hit_pixels", std::to_string(hits));
  RecordProperty("build_ms_best_of_20", std::to_string(best_ms));
  EXPECT_GT(points, 0u);
}

// --- Errors -----------------------------------------------------------------

TEST(PointCloud, BadInputsAreRejectedWithTheirValues) {
  const CameraSpec camera = MakeCamera(4, 4, 90.0);
  const Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  const ImageDepth depth = ConstantDepth(4, 4, 1.0f);
  const auto message = [&](const ImageDepth& d, const ImageRgb8* rgb, const CameraSpec& cam,
                           const PointCloudOptions& options) {
    return MessageOf<std::invalid_argument>([&] { BuildPointCloud(d, rgb, cam, X_WC, options); });
  };
  const PointCloudOptions defaults;

  ImageDepth short_depth = depth;
  short_depth.data.pop_back();
  EXPECT_THAT(message(short_depth, nullptr, camera, defaults),
              HasSubstr("BuildPointCloud: depth image is 4x4 with 15 values; valid: positive "
                        "width and height and width x height values"));
  EXPECT_THAT(message(ImageDepth{}, nullptr, camera, defaults),
              HasSubstr("depth image is 0x0 with 0 values"));

  EXPECT_THAT(message(depth, nullptr, MakeCamera(8, 4, 90.0), defaults),
              HasSubstr("BuildPointCloud: camera 'test' is 8x4 but the depth image is 4x4; "
                        "valid: the same size"));
  EXPECT_THAT(message(depth, nullptr, MakeCamera(4, 4, 180.0), defaults),
              HasSubstr("BuildPointCloud: camera 'test' has fov_y_deg 180; valid: (0, 180)"));
  EXPECT_THAT(message(depth, nullptr, MakeCamera(4, 4, 0.0), defaults),
              HasSubstr("has fov_y_deg 0; valid: (0, 180)"));

  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(MessageOf<std::invalid_argument>(
                  [&] { BuildPointCloud(depth, nullptr, camera, nan_pose, defaults); }),
              HasSubstr("BuildPointCloud: camera pose X_WC has a non-finite entry; valid: a finite "
                        "rigid transform"));

  const ImageRgb8 narrow_rgb{3, 4, std::vector<std::uint8_t>(36)};
  EXPECT_THAT(message(depth, &narrow_rgb, camera, defaults),
              HasSubstr("BuildPointCloud: rgb image is 3x4 with 36 bytes but the depth image is "
                        "4x4; valid: the same size with 48 bytes"));
  const ImageRgb8 short_rgb{4, 4, std::vector<std::uint8_t>(47)};
  EXPECT_THAT(message(depth, &short_rgb, camera, defaults),
              HasSubstr("rgb image is 4x4 with 47 bytes but the depth image is 4x4"));

  PointCloudOptions negative_voxel;
  negative_voxel.voxel_m = -0.01;
  EXPECT_THAT(message(depth, nullptr, camera, negative_voxel),
              HasSubstr("BuildPointCloud: voxel_m -0.01 is invalid; valid: 0 (no down-sampling) "
                        "or a finite size > 0 in metres"));
  PointCloudOptions nan_voxel;
  nan_voxel.voxel_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message(depth, nullptr, camera, nan_voxel), HasSubstr("voxel_m nan is invalid"));
  PointCloudOptions infinite_voxel;
  infinite_voxel.voxel_m = std::numeric_limits<double>::infinity();
  EXPECT_THAT(message(depth, nullptr, camera, infinite_voxel), HasSubstr("voxel_m inf is invalid"));

  // The 4 x 4 plane at 1 m spans 1.5 x 1.5 x 0 m: 75000^2 voxels of 20 um.
  PointCloudOptions tiny_voxel = NoCropNoVoxels();
  tiny_voxel.voxel_m = 2e-5;
  EXPECT_THAT(message(depth, nullptr, camera, tiny_voxel),
              HasSubstr("BuildPointCloud: voxel_m 2e-05 is too small for the cropped points, "
                        "which span 1.5 x 1.5 x 0 m: "));
  EXPECT_THAT(message(depth, nullptr, camera, tiny_voxel),
              HasSubstr(" voxels; valid: at most 2147483647 voxels"));
  // The same size passes where the points span less (0.5 x 0.5 x 0 m).
  PointCloudOptions tiny_voxel_small_box = tiny_voxel;
  tiny_voxel_small_box.workspace_min_W = Eigen::Vector3d(-0.3, -0.3, 0.9);
  tiny_voxel_small_box.workspace_max_W = Eigen::Vector3d(0.3, 0.3, 1.1);
  EXPECT_EQ(BuildPointCloud(depth, nullptr, camera, X_WC, tiny_voxel_small_box).size(), 4u);

  PointCloudOptions swapped;
  swapped.workspace_min_W.y() = 0.5;
  swapped.workspace_max_W.y() = -0.5;
  EXPECT_THAT(message(depth, nullptr, camera, swapped),
              HasSubstr("BuildPointCloud: workspace y range [0.5, -0.5] is invalid; valid: finite "
                        "bounds with min <= max"));
  PointCloudOptions nan_bound;
  nan_bound.workspace_max_W.z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message(depth, nullptr, camera, nan_bound),
              HasSubstr("workspace z range [-0.005, nan] is invalid"));

  ImageDepth negative_depth = depth;
  negative_depth.data[1 * 4 + 2] = -0.5f;
  EXPECT_THAT(message(negative_depth, nullptr, camera, defaults),
              HasSubstr("BuildPointCloud: depth at pixel (col 2, row 1) is -0.5; valid: 0 (no "
                        "hit) or a finite distance > 0 in metres"));
  ImageDepth nan_depth = depth;
  nan_depth.data[3 * 4 + 0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT(message(nan_depth, nullptr, camera, defaults),
              HasSubstr("depth at pixel (col 0, row 3) is nan"));
}

}  // namespace
}  // namespace wiser::scenes
