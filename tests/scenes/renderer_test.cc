// Tests for the offscreen renderer (scenes/render): camera model, depth,
// segmentation, robot-only mode, texture orientation, lighting, shadows,
// determinism, every documented error, and the unit meshes it draws.
#include "scenes/render/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenes/render/meshes.h"
#include "scenes/render/render_bench.h"
#include "scenes/visual.h"

namespace wiser::scenes {
namespace {

using ::testing::HasSubstr;

Shape MakeShape(ShapeType type, const Eigen::Vector3d& dims,
                const Eigen::Vector3d& p_BS = Eigen::Vector3d::Zero()) {
  Shape shape;
  shape.type = type;
  shape.dims = dims;
  shape.X_BS.translation() = p_BS;
  return shape;
}

VisualBody MakeBody(const std::string& name, std::uint16_t segment_id, const Shape& shape,
                    const Eigen::Vector4f& rgba = {0.8f, 0.8f, 0.8f, 1.0f}, bool is_robot = false,
                    int texture = -1) {
  VisualBody body;
  body.name = name;
  body.segment_id = segment_id;
  body.is_robot = is_robot;
  body.geometries.push_back(VisualGeometry{shape, rgba, texture});
  return body;
}

CameraSpec MakeCamera(int width, int height, double fov_y_deg) {
  CameraSpec camera;
  camera.name = "test";
  camera.width = width;
  camera.height = height;
  camera.fov_y_deg = fov_y_deg;
  return camera;
}

Eigen::Isometry3d At(const Eigen::Vector3d& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p;
  return X;
}

std::vector<Eigen::Isometry3d> IdentityPoses(const SceneVisuals& visuals) {
  return std::vector<Eigen::Isometry3d>(visuals.bodies.size(), Eigen::Isometry3d::Identity());
}

// Camera at height `height_m` above the origin looking straight down, with
// image-up along world +y and image-right along world +x.
Eigen::Isometry3d TopDownCamera(double height_m) {
  return LookAt({0, 0, height_m}, {0, 0, 0}, {0, 1, 0});
}

std::array<int, 3> RgbAt(const ImageRgb8& image, int col, int row) {
  const std::size_t i = 3 * (static_cast<std::size_t>(row) * image.width + col);
  return {image.data[i], image.data[i + 1], image.data[i + 2]};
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

const RenderRequest kAll{RenderMode::kFull, true, true, true};
const RenderRequest kSegmentationOnly{RenderMode::kFull, false, false, true};

TEST(RendererTest, ReportsGlRendererAndVersion) {
  SceneVisuals visuals;
  visuals.bodies.push_back(MakeBody("ball", 1, MakeShape(ShapeType::kSphere, {0.1, 0, 0})));
  Renderer renderer(visuals);
  EXPECT_FALSE(renderer.GlRenderer().empty());
  EXPECT_FALSE(renderer.GlVersion().empty());
  RecordProperty("gl_renderer", renderer.GlRenderer());
  RecordProperty("gl_version", renderer.GlVersion());
}

// A small sphere's pixel centroid must land where the pinhole model puts its
// centre: u = fx x/z + cx, v = fy y/z + cy, with pixel (i, j) centred at
// (i + 0.5, j + 0.5) and v counted from the top row.
TEST(RendererTest, ProjectionMatchesPinholeModel) {
  const double radius = 0.012;
  const std::vector<Eigen::Vector3d> points_W = {{0.0, 0.0, 0.0},
                                                 {0.15, 0.05, 0.02},
                                                 {-0.2, -0.1, 0.05},
                                                 {0.05, -0.18, -0.03},
                                                 {-0.1, 0.2, 0.1}};
  SceneVisuals visuals;
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    visuals.bodies.push_back(MakeBody("ball" + std::to_string(i), static_cast<std::uint16_t>(i + 1),
                                      MakeShape(ShapeType::kSphere, {radius, 0, 0})));
  }
  std::vector<Eigen::Isometry3d> X_WB;
  for (const auto& p : points_W) X_WB.push_back(At(p));
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(320, 240, 55);
  // An oblique view, so all three camera axes differ from the world's.
  const Eigen::Isometry3d X_WC = LookAt({0.45, -0.3, 0.35}, {0, 0, 0}, {0, 0, 1});
  const ImageLabel labels = renderer.Render(camera, X_WC, X_WB, kSegmentationOnly).segmentation;
  ASSERT_EQ(labels.width, 320);
  ASSERT_EQ(labels.height, 240);
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    double sum_u = 0;
    double sum_v = 0;
    int n = 0;
    for (int row = 0; row < labels.height; ++row) {
      for (int col = 0; col < labels.width; ++col) {
        if (labels.data[static_cast<std::size_t>(row) * labels.width + col] == i + 1) {
          sum_u += col + 0.5;
          sum_v += row + 0.5;
          ++n;
        }
      }
    }
    ASSERT_GT(n, 20) << "sphere " << i << " is not visible";
    const Eigen::Vector3d p_C = X_WC.inverse() * points_W[i];
    const double u = camera.fx() * p_C.x() / p_C.z() + camera.cx();
    const double v = camera.fy() * p_C.y() / p_C.z() + camera.cy();
    EXPECT_NEAR(sum_u / n, u, 0.5) << "sphere " << i;
    EXPECT_NEAR(sum_v / n, v, 0.5) << "sphere " << i;
  }
}

TEST(RendererTest, DepthIsDistanceAlongOpticalAxis) {
  SceneVisuals visuals;
  visuals.bodies.push_back(MakeBody("floor", 1, MakeShape(ShapeType::kPlane, {0.3, 0.3, 0})));
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(160, 120, 60);
  const double distance = 0.7;
  const ImageDepth depth =
      renderer.Render(camera, TopDownCamera(distance), IdentityPoses(visuals), kAll).depth;
  ASSERT_EQ(depth.width, 160);
  ASSERT_EQ(depth.height, 120);
  auto at = [&](int col, int row) {
    return depth.data[static_cast<std::size_t>(row) * depth.width + col];
  };
  EXPECT_NEAR(at(80, 60), distance, 1e-3);
  // Along the axis, not along the ray: the same at an off-centre pixel.
  EXPECT_NEAR(at(100, 75), distance, 1e-3);
  // The plane (0.6 m wide at 0.7 m, 60 deg fov) leaves the corners empty.
  EXPECT_EQ(at(0, 0), 0.0f);
  EXPECT_EQ(at(159, 119), 0.0f);
}

TEST(RendererTest, SegmentationLabelsEachBody) {
  SceneVisuals visuals;
  visuals.bodies.push_back(MakeBody("left", 7, MakeShape(ShapeType::kBox, {0.03, 0.03, 0.03})));
  visuals.bodies.push_back(MakeBody("right", 9, MakeShape(ShapeType::kBox, {0.03, 0.03, 0.03})));
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(200, 100, 40);
  const Eigen::Isometry3d X_WC = TopDownCamera(0.6);
  const std::vector<Eigen::Isometry3d> X_WB = {At({-0.1, 0, 0}), At({0.1, 0, 0})};
  const RenderOutput out = renderer.Render(camera, X_WC, X_WB, kSegmentationOnly);
  EXPECT_TRUE(out.rgb.data.empty());
  EXPECT_TRUE(out.depth.data.empty());
  const ImageLabel& labels = out.segmentation;
  auto id_at = [&](const Eigen::Vector3d& p_W) {
    const Eigen::Vector3d p_C = X_WC.inverse() * p_W;
    const int col = static_cast<int>(std::floor(camera.fx() * p_C.x() / p_C.z() + camera.cx()));
    const int row = static_cast<int>(std::floor(camera.fy() * p_C.y() / p_C.z() + camera.cy()));
    return labels.data[static_cast<std::size_t>(row) * labels.width + col];
  };
  EXPECT_EQ(id_at({-0.1, 0, 0.03}), 7);
  EXPECT_EQ(id_at({0.1, 0, 0.03}), 9);
  EXPECT_EQ(id_at({0, 0, 0}), 0);
  EXPECT_EQ(labels.data.front(), 0);
  // A 6 cm box at 0.57 m covers about (0.06 * fy / 0.57)^2 pixels each.
  const double side_px = 0.06 * camera.fy() / 0.57;
  int count7 = 0;
  int count9 = 0;
  for (std::uint16_t id : labels.data) {
    count7 += id == 7;
    count9 += id == 9;
    EXPECT_TRUE(id == 0 || id == 7 || id == 9) << id;
  }
  EXPECT_NEAR(count7, side_px * side_px, 0.15 * side_px * side_px);
  EXPECT_EQ(count7, count9);  // mirror images of each other
}

TEST(RendererTest, RobotOnlyDrawsOnlyRobotOnBlack) {
  SceneVisuals visuals;
  visuals.bodies.push_back(
      MakeBody("table", 1, MakeShape(ShapeType::kBox, {0.5, 0.5, 0.02}, {0, 0, -0.02})));
  visuals.bodies.push_back(MakeBody(
      "cube", 2, MakeShape(ShapeType::kBox, {0.02, 0.02, 0.02}, {0.1, 0, 0.02}), {1, 0, 0, 1}));
  visuals.bodies.push_back(MakeBody("link", 3,
                                    MakeShape(ShapeType::kCapsule, {0.03, 0.05, 0}, {-0.1, 0, 0.1}),
                                    {0.9, 0.9, 0.9, 1}, /*is_robot=*/true));
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(128, 96, 60);
  const Eigen::Isometry3d X_WC = LookAt({0.5, 0, 0.4}, {0, 0, 0}, {0, 0, 1});
  const RenderOutput full = renderer.Render(camera, X_WC, IdentityPoses(visuals), kAll);
  const RenderOutput robot =
      renderer.Render(camera, X_WC, IdentityPoses(visuals),
                      RenderRequest{RenderMode::kRobotOnly, true, true, true});
  int robot_pixels = 0;
  for (std::size_t i = 0; i < robot.segmentation.data.size(); ++i) {
    const std::uint16_t id = robot.segmentation.data[i];
    ASSERT_TRUE(id == 0 || id == 3) << "non-robot id " << id << " in the robot-only render";
    const std::uint8_t* rgb = &robot.rgb.data[3 * i];
    if (id == 0) {
      ASSERT_EQ(rgb[0] + rgb[1] + rgb[2], 0) << "background pixel " << i << " is not black";
      ASSERT_EQ(robot.depth.data[i], 0.0f);
    } else {
      ++robot_pixels;
      EXPECT_GT(rgb[0] + rgb[1] + rgb[2], 0);
    }
  }
  EXPECT_GT(robot_pixels, 100);
  // The full render shows the table and cube, and a non-black background.
  int table_pixels = 0;
  for (std::uint16_t id : full.segmentation.data) table_pixels += id == 1;
  EXPECT_GT(table_pixels, 1000);
  EXPECT_GT(RgbAt(full.rgb, 64, 0)[2], 150);  // sky above the table's far edge
}

// Texture quadrants: top-left red, top-right green, bottom-left blue,
// bottom-right white. Seen with the camera's up along the plane's +y, the
// image must appear upright and unmirrored.
TEST(RendererTest, TextureAppearsUpright) {
  ImageRgb8 texture;
  texture.width = 8;
  texture.height = 8;
  texture.data.resize(8 * 8 * 3);
  for (int row = 0; row < 8; ++row) {
    for (int col = 0; col < 8; ++col) {
      std::array<std::uint8_t, 3> c;
      if (row < 4) {
        c = col < 4 ? std::array<std::uint8_t, 3>{255, 0, 0}
                    : std::array<std::uint8_t, 3>{0, 255, 0};
      } else {
        c = col < 4 ? std::array<std::uint8_t, 3>{0, 0, 255}
                    : std::array<std::uint8_t, 3>{255, 255, 255};
      }
      for (int k = 0; k < 3; ++k) texture.data[3 * (row * 8 + col) + k] = c[k];
    }
  }
  SceneVisuals visuals;
  visuals.textures.push_back(texture);
  visuals.bodies.push_back(MakeBody("card", 4, MakeShape(ShapeType::kPlane, {0.1, 0.1, 0}),
                                    {1, 1, 1, 1},
                                    /*is_robot=*/false, /*texture=*/0));
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(100, 100, 30);
  const ImageRgb8 image =
      renderer.Render(camera, TopDownCamera(0.5), IdentityPoses(visuals), kAll).rgb;
  // The 0.2 m card spans about 75 px; sample each quadrant's middle.
  auto dominant = [&](int col, int row) {
    const auto c = RgbAt(image, col, row);
    return std::string(c[0] > 128 ? "R" : "") + (c[1] > 128 ? "G" : "") + (c[2] > 128 ? "B" : "");
  };
  EXPECT_EQ(dominant(30, 30), "R");    // top-left
  EXPECT_EQ(dominant(70, 30), "G");    // top-right
  EXPECT_EQ(dominant(30, 70), "B");    // bottom-left
  EXPECT_EQ(dominant(70, 70), "RGB");  // bottom-right
}

// Seen like the main camera sees the table: a white floor comes out light but
// mostly unclipped, and a red cube stays saturated.
TEST(RendererTest, LightingKeepsWhiteBelowSaturationAndColoursSaturated) {
  SceneVisuals visuals;
  visuals.bodies.push_back(
      MakeBody("floor", 1, MakeShape(ShapeType::kPlane, {1, 1, 0}), {1, 1, 1, 1}));
  visuals.bodies.push_back(MakeBody(
      "cube", 2, MakeShape(ShapeType::kBox, {0.02, 0.02, 0.02}, {-0.1, 0, 0.02}), {1, 0, 0, 1}));
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(224, 112, 38);
  const Eigen::Isometry3d X_WC = LookAt({0.47, 0, 0.2}, {0.02, 0, 0.08}, {0, 0, 1});
  const RenderOutput out = renderer.Render(camera, X_WC, IdentityPoses(visuals), kAll);
  int floor_pixels = 0;
  int clipped = 0;
  int cube_pixels = 0;
  int max_red = 0;
  double floor_sum = 0;
  for (std::size_t i = 0; i < out.segmentation.data.size(); ++i) {
    const std::uint8_t* c = &out.rgb.data[3 * i];
    if (out.segmentation.data[i] == 1) {
      ++floor_pixels;
      floor_sum += (c[0] + c[1] + c[2]) / 3.0;
      clipped += c[0] == 255 || c[1] == 255 || c[2] == 255;
    } else if (out.segmentation.data[i] == 2) {
      ++cube_pixels;
      max_red = std::max<int>(max_red, c[0]);
      EXPECT_LE(c[1], c[0] / 4);
      EXPECT_LE(c[2], c[0] / 4);
    }
  }
  ASSERT_GT(floor_pixels, 1000);
  ASSERT_GT(cube_pixels, 50);
  EXPECT_GE(floor_sum / floor_pixels, 190);
  EXPECT_LE(floor_sum / floor_pixels, 245);
  EXPECT_LT(clipped, floor_pixels / 20);
  EXPECT_GE(max_red, 170);
}

TEST(RendererTest, KeyLightCastsShadow) {
  SceneVisuals visuals;
  visuals.bodies.push_back(
      MakeBody("floor", 1, MakeShape(ShapeType::kPlane, {0.4, 0.4, 0}), {1, 1, 1, 1}));
  visuals.bodies.push_back(
      MakeBody("block", 2, MakeShape(ShapeType::kBox, {0.03, 0.03, 0.03}, {0, 0, 0.1})));
  const CameraSpec camera = MakeCamera(120, 120, 60);
  const Eigen::Isometry3d X_WC = TopDownCamera(0.6);
  auto brightness_at = [&](const ImageRgb8& image, const Eigen::Vector3d& p_W) {
    const Eigen::Vector3d p_C = X_WC.inverse() * p_W;
    const auto c = RgbAt(image, static_cast<int>(camera.fx() * p_C.x() / p_C.z() + camera.cx()),
                         static_cast<int>(camera.fy() * p_C.y() / p_C.z() + camera.cy()));
    return c[0] + c[1] + c[2];
  };
  Renderer with(visuals);
  Renderer without(visuals, RendererOptions{.shadows = false});
  const ImageRgb8 lit = without.Render(camera, X_WC, IdentityPoses(visuals), kAll).rgb;
  const ImageRgb8 shaded = with.Render(camera, X_WC, IdentityPoses(visuals), kAll).rgb;
  // Light travels along (1, 1, -1): the block at z = 0.1 shadows (0.1, 0.1, 0).
  const Eigen::Vector3d in_shadow(0.1, 0.1, 0);
  const Eigen::Vector3d in_light(-0.15, 0.15, 0);
  EXPECT_LT(brightness_at(shaded, in_shadow), brightness_at(lit, in_shadow) - 100);
  EXPECT_EQ(brightness_at(shaded, in_light), brightness_at(lit, in_light));
}

SceneVisuals SmallScene() {
  SceneVisuals visuals;
  ImageRgb8 texture{4, 4, std::vector<std::uint8_t>(4 * 4 * 3)};
  for (std::size_t i = 0; i < texture.data.size(); ++i)
    texture.data[i] = static_cast<std::uint8_t>(i * 37);
  visuals.textures.push_back(texture);
  visuals.bodies.push_back(
      MakeBody("table", 1, MakeShape(ShapeType::kBox, {0.4, 0.4, 0.02}, {0, 0, -0.02})));
  visuals.bodies.push_back(MakeBody("card", 2,
                                    MakeShape(ShapeType::kPlane, {0.08, 0.08, 0}, {0.1, 0, 0.001}),
                                    {1, 1, 1, 1}, false, 0));
  visuals.bodies.push_back(MakeBody(
      "cube", 3, MakeShape(ShapeType::kBox, {0.02, 0.02, 0.02}, {-0.1, 0.1, 0.02}), {0, 1, 0, 1}));
  visuals.bodies.push_back(MakeBody("arm", 4,
                                    MakeShape(ShapeType::kCapsule, {0.04, 0.1, 0}, {-0.2, 0, 0.15}),
                                    {0.9, 0.9, 0.9, 1}, true));
  visuals.bodies.back().geometries.push_back(VisualGeometry{
      MakeShape(ShapeType::kCylinder, {0.03, 0.05, 0}, {-0.2, -0.1, 0.1}), {0.2, 0.2, 0.2, 1}, -1});
  visuals.bodies.push_back(MakeBody(
      "ball", 5, MakeShape(ShapeType::kSphere, {0.03, 0, 0}, {0, -0.12, 0.03}), {0, 0, 1, 1}));
  return visuals;
}

TEST(RendererTest, SameInputsGiveIdenticalBytes) {
  const SceneVisuals visuals = SmallScene();
  const CameraSpec camera = MakeCamera(96, 64, 50);
  const Eigen::Isometry3d X_WC = LookAt({0.6, 0.1, 0.4}, {0, 0, 0}, {0, 0, 1});
  const std::vector<Eigen::Isometry3d> poses_a = IdentityPoses(visuals);
  std::vector<Eigen::Isometry3d> poses_b = poses_a;
  poses_b[3] = At({0.05, 0.02, 0.0});  // the arm moves: the shadow map must follow

  Renderer renderer(visuals);
  const RenderOutput first = renderer.Render(camera, X_WC, poses_a, kAll);
  const RenderOutput moved = renderer.Render(camera, X_WC, poses_b, kAll);
  const RenderOutput again = renderer.Render(camera, X_WC, poses_a, kAll);
  Renderer other(visuals);
  const RenderOutput fresh = other.Render(camera, X_WC, poses_a, kAll);

  EXPECT_FALSE(first.rgb == moved.rgb);
  EXPECT_TRUE(first.rgb == again.rgb);
  EXPECT_TRUE(first.depth == again.depth);
  EXPECT_TRUE(first.segmentation == again.segmentation);
  EXPECT_TRUE(first.rgb == fresh.rgb);
  EXPECT_TRUE(first.depth == fresh.depth);
  EXPECT_TRUE(first.segmentation == fresh.segmentation);
  // A frame rendered alone equals the same frame rendered after others: the
  // shadow map's reuse of still bodies (here the arm moves on, then the cube
  // and the ball too, then all stop) must not leak history into the image.
  std::vector<std::vector<Eigen::Isometry3d>> sequence = {poses_a, poses_b, poses_b, poses_b,
                                                          poses_b};
  sequence[2][3] = At({0.06, 0.02, 0.01});
  sequence[3][3] = At({0.07, 0.03, 0.02});
  sequence[3][2] = At({0.0, -0.03, 0.0});
  sequence[3][4] = At({0.02, 0.0, 0.0});
  sequence[4] = sequence[3];
  for (std::size_t k = 0; k < sequence.size(); ++k) {
    const RenderOutput in_sequence = renderer.Render(camera, X_WC, sequence[k], kAll);
    Renderer alone(visuals);
    EXPECT_TRUE(alone.Render(camera, X_WC, sequence[k], kAll).rgb == in_sequence.rgb)
        << "frame " << k;
  }
}

TEST(RendererTest, AnySizeWithOneRendererAndOnlyRequestedOutputs) {
  const SceneVisuals visuals = SmallScene();
  Renderer renderer(visuals);
  const Eigen::Isometry3d X_WC = LookAt({0.6, 0.1, 0.4}, {0, 0, 0}, {0, 0, 1});
  const std::vector<Eigen::Isometry3d> X_WB = IdentityPoses(visuals);
  const RenderOutput small = renderer.Render(MakeCamera(37, 23, 50), X_WC, X_WB, kAll);
  const RenderOutput large = renderer.Render(MakeCamera(448, 224, 38), X_WC, X_WB, kAll);
  const RenderOutput small_again = renderer.Render(MakeCamera(37, 23, 50), X_WC, X_WB, kAll);
  EXPECT_EQ(small.rgb.width, 37);
  EXPECT_EQ(small.rgb.height, 23);
  EXPECT_EQ(small.rgb.data.size(), 37u * 23u * 3u);
  EXPECT_EQ(small.depth.data.size(), 37u * 23u);
  EXPECT_EQ(large.segmentation.data.size(), 448u * 224u);
  EXPECT_TRUE(small.rgb == small_again.rgb);

  const RenderOutput rgb_only =
      renderer.Render(MakeCamera(64, 48, 50), X_WC, X_WB, RenderRequest{});
  EXPECT_EQ(rgb_only.rgb.data.size(), 64u * 48u * 3u);
  EXPECT_TRUE(rgb_only.depth.data.empty());
  EXPECT_TRUE(rgb_only.segmentation.data.empty());
  // Colour is the same whether or not labels and depth come with it.
  const RenderOutput all = renderer.Render(MakeCamera(64, 48, 50), X_WC, X_WB, kAll);
  EXPECT_TRUE(rgb_only.rgb == all.rgb);
  const RenderOutput depth_only = renderer.Render(
      MakeCamera(64, 48, 50), X_WC, X_WB, RenderRequest{RenderMode::kFull, false, true, false});
  EXPECT_TRUE(depth_only.rgb.data.empty());
  EXPECT_TRUE(depth_only.depth == all.depth);
}

TEST(RendererTest, RenderIntoWritesTheSameImagesIntoCallerBuffers) {
  const SceneVisuals visuals = SmallScene();
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(40, 30, 50);
  const Eigen::Isometry3d X_WC = LookAt({0.6, 0.1, 0.4}, {0, 0, 0}, {0, 0, 1});
  const std::vector<Eigen::Isometry3d> X_WB = IdentityPoses(visuals);
  const RenderOutput expected = renderer.Render(camera, X_WC, X_WB, kAll);
  // Frames side by side in one buffer, as the demonstration recorder keeps them.
  const std::size_t pixels = 40 * 30;
  std::vector<std::uint8_t> rgb(2 * pixels * 3, 7);
  std::vector<float> depth(pixels, -1);
  std::vector<std::uint16_t> labels(pixels, 9);
  renderer.RenderInto(camera, X_WC, X_WB, kAll,
                      RenderTargets{rgb.data() + pixels * 3, depth.data(), labels.data()});
  EXPECT_TRUE(
      std::equal(expected.rgb.data.begin(), expected.rgb.data.end(), rgb.begin() + pixels * 3));
  EXPECT_TRUE(std::all_of(rgb.begin(), rgb.begin() + pixels * 3, [](auto v) { return v == 7; }));
  EXPECT_EQ(depth, expected.depth.data);
  EXPECT_EQ(labels, expected.segmentation.data);
  EXPECT_THAT(MessageOf<std::invalid_argument>([&] {
                renderer.RenderInto(camera, X_WC, X_WB, kAll, RenderTargets{rgb.data()});
              }),
              HasSubstr("depth was requested for camera"));
}

TEST(RendererTest, RejectsBadFrameArguments) {
  const SceneVisuals visuals = SmallScene();
  Renderer renderer(visuals);
  const Eigen::Isometry3d X_WC = LookAt({0.6, 0.1, 0.4}, {0, 0, 0}, {0, 0, 1});
  const std::vector<Eigen::Isometry3d> X_WB = IdentityPoses(visuals);
  auto render = [&](const CameraSpec& camera, const std::vector<Eigen::Isometry3d>& poses) {
    return
        [&renderer, camera, poses, X_WC] { renderer.Render(camera, X_WC, poses, RenderRequest{}); };
  };
  const CameraSpec good = MakeCamera(32, 32, 60);
  EXPECT_THAT(MessageOf<std::invalid_argument>(render(good, {Eigen::Isometry3d::Identity()})),
              HasSubstr("renderer: got 1 body poses, scene has 5 bodies"));
  CameraSpec camera = good;
  camera.width = 0;
  EXPECT_THAT(MessageOf<std::invalid_argument>(render(camera, X_WB)),
              HasSubstr("size 0x32 is not positive"));
  camera = good;
  camera.height = -4;
  EXPECT_THAT(MessageOf<std::invalid_argument>(render(camera, X_WB)),
              HasSubstr("size 32x-4 is not positive"));
  for (const double fov : {0.0, 180.0, -10.0, std::nan("")}) {
    camera = good;
    camera.fov_y_deg = fov;
    EXPECT_THAT(MessageOf<std::invalid_argument>(render(camera, X_WB)),
                HasSubstr("is outside (0, 180)"))
        << fov;
  }
  camera = good;
  camera.near_m = 0;
  EXPECT_THAT(MessageOf<std::invalid_argument>(render(camera, X_WB)),
              HasSubstr("near_m 0.000000 / far_m 100"));
  camera = good;
  camera.width = 1 << 20;
  EXPECT_THAT(MessageOf<std::invalid_argument>(render(camera, X_WB)),
              HasSubstr("exceeds the renderer's maximum"));
}

TEST(RendererTest, RejectsBadScenes) {
  auto construct = [](const SceneVisuals& visuals, RendererOptions options = {}) {
    return [visuals, options] { Renderer renderer(visuals, options); };
  };
  SceneVisuals visuals = SmallScene();
  visuals.bodies[2].segment_id = 0;
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)),
              HasSubstr("renderer: body 2 'cube' has segment_id 0; valid: 1..65535"));

  visuals = SmallScene();
  visuals.bodies[1].geometries[0].texture = 3;
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)),
              HasSubstr("body 1 'card' geometry 0 has texture index 3; valid: -1 (none) or 0..0"));
  visuals.bodies[1].geometries[0].texture = -2;
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)),
              HasSubstr("has texture index -2"));

  visuals = SmallScene();
  visuals.bodies[2].geometries[0].texture = 0;
  EXPECT_THAT(
      MessageOf<std::invalid_argument>(construct(visuals)),
      HasSubstr("body 2 'cube' geometry 0 is a box with texture 0; only planes can be textured"));

  visuals = SmallScene();
  visuals.textures[0] = ImageRgb8{};
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)),
              HasSubstr("renderer: texture 0 is empty or malformed (0x0, 0 bytes)"));
  visuals.textures[0] = ImageRgb8{2, 2, std::vector<std::uint8_t>(11)};
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)), HasSubstr("(2x2, 11 bytes)"));

  visuals = SmallScene();
  visuals.bodies[4].geometries[0].shape.dims = {0, 0, 0};
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)),
              HasSubstr("body 4 'ball' geometry 0 (sphere) has dims (0, 0, 0); valid: radius > 0"));
  visuals = SmallScene();
  visuals.bodies[3].geometries[1].shape.dims = {0.03, -0.1, 0};
  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(visuals)),
              HasSubstr("body 3 'arm' geometry 1 (cylinder) has dims (0.03, -0.1, 0)"));

  EXPECT_THAT(MessageOf<std::invalid_argument>(construct(SmallScene(), RendererOptions{true, 0})),
              HasSubstr("renderer: shadow_map_size 0 is out of range; valid: 16..8192"));
}

TEST(RendererTest, TimeRendererCountsFrames) {
  const SceneVisuals visuals = SmallScene();
  Renderer renderer(visuals);
  const CameraSpec camera = MakeCamera(64, 32, 50);
  const Eigen::Isometry3d X_WC = LookAt({0.6, 0.1, 0.4}, {0, 0, 0}, {0, 0, 1});
  const RenderTiming timing =
      TimeRenderer(renderer, camera, X_WC, IdentityPoses(visuals), RenderRequest{}, 5);
  EXPECT_EQ(timing.frames, 5);
  EXPECT_GT(timing.median_ms, 0);
  EXPECT_GE(timing.p90_ms, timing.median_ms);
  EXPECT_THAT(MessageOf<std::invalid_argument>([&] {
                TimeRenderer(renderer, camera, X_WC, IdentityPoses(visuals), RenderRequest{}, 0);
              }),
              HasSubstr("TimeRenderer: frames 0 is not positive"));
}

// Closed unit meshes: outward normals, enclosed volume near the exact one
// (the coarse tessellation of the round shapes loses up to 8 %).
double SignedVolume(const render::Mesh& mesh) {
  double six_volume = 0;
  for (std::size_t i = 0; i < mesh.indices.size(); i += 3) {
    auto p = [&](int k) {
      const float* v = mesh.vertices[mesh.indices[i + k]].position;
      return Eigen::Vector3d(v[0], v[1], v[2]);
    };
    six_volume += p(0).dot(p(1).cross(p(2)));
  }
  return six_volume / 6.0;
}

void ExpectOutwardUnitNormals(const render::Mesh& mesh, const char* what) {
  for (std::size_t i = 0; i < mesh.indices.size(); i += 3) {
    const auto& a = mesh.vertices[mesh.indices[i]];
    const auto& b = mesh.vertices[mesh.indices[i + 1]];
    const auto& c = mesh.vertices[mesh.indices[i + 2]];
    const Eigen::Vector3d pa(a.position[0], a.position[1], a.position[2]);
    const Eigen::Vector3d pb(b.position[0], b.position[1], b.position[2]);
    const Eigen::Vector3d pc(c.position[0], c.position[1], c.position[2]);
    const Eigen::Vector3d face = (pb - pa).cross(pc - pa);
    ASSERT_GT(face.norm(), 1e-9) << what << ": degenerate triangle " << i / 3;
    const Eigen::Vector3d n(a.normal[0], a.normal[1], a.normal[2]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-5) << what;
    // The winding agrees with the (smooth) vertex normal.
    EXPECT_GT(face.dot(n), 0) << what << ": triangle " << i / 3 << " winds inward";
  }
}

TEST(MeshesTest, ClosedMeshesWindOutwardWithExpectedVolume) {
  const double pi = std::numbers::pi;
  ExpectOutwardUnitNormals(render::UnitBox(), "box");
  EXPECT_NEAR(SignedVolume(render::UnitBox()), 8.0, 1e-6);
  ExpectOutwardUnitNormals(render::UnitCylinder(), "cylinder");
  EXPECT_NEAR(SignedVolume(render::UnitCylinder()), 2 * pi, 0.08 * 2 * pi);
  ExpectOutwardUnitNormals(render::UnitSphere(), "sphere");
  EXPECT_NEAR(SignedVolume(render::UnitSphere()), 4.0 / 3.0 * pi, 0.08 * 4.0 / 3.0 * pi);
  for (const double h : {0.0, 0.5, 3.0}) {
    ExpectOutwardUnitNormals(render::UnitCapsule(h), "capsule");
    const double exact = 4.0 / 3.0 * pi + 2 * h * pi;
    EXPECT_NEAR(SignedVolume(render::UnitCapsule(h)), exact, 0.08 * exact) << h;
  }
  EXPECT_THAT(MessageOf<std::invalid_argument>([] { render::UnitCapsule(-1); }),
              HasSubstr("capsule half length"));
}

TEST(MeshesTest, PlaneMapsImageTopToPlusY) {
  const render::Mesh plane = render::UnitPlane();
  ExpectOutwardUnitNormals(plane, "plane");
  for (const render::MeshVertex& v : plane.vertices) {
    EXPECT_EQ(v.uv[0], (v.position[0] + 1) / 2);
    EXPECT_EQ(v.uv[1], (1 - v.position[1]) / 2);  // t = 0 (image row 0) at y = +1
    EXPECT_EQ(v.normal[2], 1.0f);
  }
}

}  // namespace
}  // namespace wiser::scenes
