#include "scenes/world.h"

#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tests/scenes/panda_dh.h"
#include "tests/support/test_world.h"

namespace wiser::scenes {
namespace {

using ::testing::HasSubstr;

std::string AssetDir() { return wiser::testing::TestAssetDir(); }
std::shared_ptr<const World> DefaultWorld() { return wiser::testing::DefaultTestWorld(); }

JointVector ToJoints(const std::array<double, 7>& arm, double finger = 0.04) {
  JointVector q{};
  for (int i = 0; i < 7; ++i) q[i] = arm[i];
  q[7] = q[8] = finger;
  return q;
}

// Forward kinematics of the built Simbody system against an independent
// computation from the Panda's published (modified) DH parameters.
TEST(World, ForwardKinematicsMatchesPublishedDhParameters) {
  const auto world = DefaultWorld();
  RobotKinematics kinematics(world);
  const std::vector<std::array<double, 7>> configurations = {
      {0, 0, 0, -0.0698, 0, 0, 0},
      {0, M_PI / 8, 0, -5 * M_PI / 8, 0, 3 * M_PI / 4, M_PI / 4},
      {0.5, -0.3, 0.8, -2.0, 1.1, 1.5, -0.7},
      {-2.1, 1.2, -1.9, -1.2, -2.4, 3.2, 2.5},
      {2.8, -1.7, 2.8, -3.0, 2.8, 0.1, -2.8},
  };
  Eigen::Isometry3d X_WBase = Eigen::Isometry3d::Identity();
  X_WBase.translation() = kRobotBase;
  for (const auto& arm : configurations) {
    kinematics.SetJoints(ToJoints(arm));
    const auto dh_links = testing::PandaDhLinkFrames(arm);
    for (int i = 0; i < 7; ++i) {
      const Eigen::Isometry3d expected = X_WBase * dh_links[i];
      const Eigen::Isometry3d actual = kinematics.LinkPose("panda_link" + std::to_string(i + 1));
      EXPECT_LT((expected.translation() - actual.translation()).norm(), 1e-9) << "link " << i + 1;
      EXPECT_LT((expected.linear() - actual.linear()).norm(), 1e-9) << "link " << i + 1;
    }
    const Eigen::Isometry3d tcp = X_WBase * testing::PandaDhTcp(arm);
    EXPECT_LT((tcp.translation() - kinematics.TcpPose().translation()).norm(), 1e-9);
    EXPECT_LT((tcp.linear() - kinematics.TcpPose().linear()).norm(), 1e-9);
    const Eigen::Isometry3d hand = X_WBase * testing::PandaDhHand(arm);
    EXPECT_LT((hand.translation() - kinematics.LinkPose("panda_hand").translation()).norm(), 1e-9);
  }
}

TEST(World, JacobianMatchesFiniteDifferences) {
  const auto world = DefaultWorld();
  RobotKinematics kinematics(world);
  JointVector q = ToJoints({0.3, 0.2, -0.4, -1.8, 0.5, 1.9, 0.6});
  kinematics.SetJoints(q);
  const auto J = kinematics.TcpJacobian();
  const Eigen::Vector3d p0 = kinematics.TcpPose().translation();
  for (int i = 0; i < 7; ++i) {
    JointVector dq = q;
    dq[i] += 1e-7;
    kinematics.SetJoints(dq);
    const Eigen::Vector3d v = (kinematics.TcpPose().translation() - p0) / 1e-7;
    EXPECT_LT((v - J.block<3, 1>(3, i)).norm(), 1e-5) << "joint " << i;
    kinematics.SetJoints(q);
  }
}

TEST(World, BadDescriptionsAreRejectedWithTheValue) {
  SceneDescription d = DefaultSceneDescription(AssetDir());
  d.cubes.pop_back();
  EXPECT_THAT([&] { World::Build(d); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                            HasSubstr("got 3 cubes; valid: exactly 4")));
  d = DefaultSceneDescription(AssetDir());
  d.cubes[2].rgb = Eigen::Vector3f(0.5f, 1.5f, 0.0f);
  EXPECT_THAT([&] { World::Build(d); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                            HasSubstr("cube 2 ('blue') has colour")));
  d = DefaultSceneDescription(AssetDir());
  d.pictures[1].texture_path = "/nonexistent/giraffe.png";
  EXPECT_THAT([&] { World::Build(d); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("picture 1 ('card-triangle'): image: file '/nonexistent/giraffe.png' "
                            "does not exist")));
  const std::string not_image = AssetDir() + "/not-an-image.png";
  { std::ofstream(not_image) << "this is text"; }
  d.pictures[1].texture_path = not_image;
  EXPECT_THAT([&] { World::Build(d); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("is not a readable image")));
  d = DefaultSceneDescription(AssetDir());
  d.robot_urdf = "/nonexistent/xarm6.urdf";
  EXPECT_THAT([&] { World::Build(d); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("/nonexistent/xarm6.urdf")));
}

TEST(PhysicsOptions, EachVersionIsItsIntegratorAndTheDefaultIsTheLatest) {
  const PhysicsOptions v1 = PhysicsOptions::ForVersion(1), v2 = PhysicsOptions::ForVersion(2);
  EXPECT_EQ(v1.version, 1);
  EXPECT_EQ(v1.integrator, "rk-merson");
  EXPECT_FALSE(v1.sleeping);
  EXPECT_EQ(v2.version, 2);
  EXPECT_EQ(v2.integrator, "implicit-euler");
  EXPECT_EQ(v2.fixed_step_s, 0.005);
  EXPECT_TRUE(v2.sleeping);
  EXPECT_EQ(kLatestPhysicsVersion, 2);
  EXPECT_EQ(PhysicsOptions().Canonical(), v2.Canonical());
  EXPECT_EQ(SceneDescription().physics.Canonical(), v2.Canonical());
  // Apart from the integration and sleeping, the versions share every model
  // parameter.
  PhysicsOptions same = v2;
  same.version = 1;
  same.integrator = "rk-merson";
  same.sleeping = false;
  EXPECT_EQ(same.Canonical(), v1.Canonical());
  EXPECT_THAT([] { PhysicsOptions::ForVersion(3); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("physics version 3 is not supported; valid: 1..2")));
}

TEST(World, BadPhysicsOptionsAreRejectedWithTheValue) {
  const auto rejects = [](const std::function<void(PhysicsOptions&)>& change,
                          const std::string& message) {
    SceneDescription d = DefaultSceneDescription(AssetDir());
    change(d.physics);
    EXPECT_THAT([&] { World::Build(d); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(message)));
  };
  rejects([](PhysicsOptions& p) { p.version = 0; },
          "physics version 0 is not supported; valid: 1..2");
  rejects([](PhysicsOptions& p) { p.integrator = "euler"; },
          "unknown integrator 'euler'; valid: implicit-euler, rk-merson");
  rejects([](PhysicsOptions& p) { p.fixed_step_s = 0.003; },
          "fixed step 0.003 s does not divide the control period");
  rejects([](PhysicsOptions& p) { p.integrator = "rk3"; },
          "sleeping cubes need the implicit-euler integrator (got 'rk3')");
  rejects([](PhysicsOptions& p) { p.mimic_constraint = true; },
          "the implicit-euler integrator does not handle constraints");
}

// A URDF without the frames the world needs (the TCP) is rejected with the
// missing name and the valid ones.
TEST(World, UrdfWithoutTheTcpFrameIsRejected) {
  std::ifstream in(BundledPandaUrdf());
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto cut = [&xml](const std::string& from, const std::string& to) {
    const size_t a = xml.find(from);
    const size_t b = xml.find(to, a);
    ASSERT_NE(a, std::string::npos);
    ASSERT_NE(b, std::string::npos);
    xml.erase(a, b + to.size() - a);
  };
  cut("<link name=\"panda_hand_tcp\"/>", "<link name=\"panda_hand_tcp\"/>");
  cut("<joint name=\"panda_hand_tcp_joint\"", "</joint>");
  const std::string path = AssetDir() + "/no-tcp.urdf";
  std::ofstream(path) << xml;
  SceneDescription d = DefaultSceneDescription(AssetDir());
  d.robot_urdf = path;
  EXPECT_THAT([&] { World::Build(d); },
              ::testing::ThrowsMessage<std::out_of_range>(
                  HasSubstr("no-tcp.urdf: the world needs link 'panda_hand_tcp' (the TCP "
                            "frame); robot: no link 'panda_hand_tcp'; valid: ")));
}

TEST(Simulation, ActionsOfWrongLengthOrNonFiniteAreRejected) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  const std::vector<double> short_action(7, 0.0);
  EXPECT_THAT([&] { sim.Step(short_action); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                                   HasSubstr("got 7 numbers; valid: 8")));
  std::vector<double> action(kResetJoints.begin(), kResetJoints.begin() + 7);
  action.push_back(1.0);
  action[3] = std::nan("");
  EXPECT_THAT([&] { sim.Step(action); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("index 3 is nan")));
  action[3] = -1.0;
  action[7] = INFINITY;
  EXPECT_THAT([&] { sim.Step(action); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("index 7 is inf")));
  EXPECT_EQ(sim.step_count(), 0);
}

TEST(Simulation, TargetsAreClampedToLimitsAndGripperMapsLinearly) {
  const auto world = DefaultWorld();
  std::vector<double> action = {5.0, 0, 0, 0.5, 0, -1, 0, 0.0};
  const JointVector t = ActionToJointTargets(*world, action);
  EXPECT_DOUBLE_EQ(t[0], 2.8973);   // joint 1 upper limit
  EXPECT_DOUBLE_EQ(t[3], -0.0698);  // joint 4 upper limit
  EXPECT_DOUBLE_EQ(t[5], -0.0175);  // joint 6 lower limit
  EXPECT_DOUBLE_EQ(t[7], 0.015);    // gripper 0 -> midpoint of [-0.01, 0.04]
  EXPECT_DOUBLE_EQ(t[8], 0.015);
  action[7] = 1.0;
  EXPECT_DOUBLE_EQ(ActionToJointTargets(*world, action)[7], 0.04);
  action[7] = -1.0;  // -0.01 m is below the URDF's 0 m finger limit: clamped
  EXPECT_DOUBLE_EQ(ActionToJointTargets(*world, action)[7], 0.0);
  action[7] = -0.6;  // -0.01 + 0.2 * 0.05 = 0.0
  EXPECT_NEAR(ActionToJointTargets(*world, action)[7], 0.0, 1e-15);
}

TEST(Simulation, ClampedActionEntriesNameWhatActionToJointTargetsClamps) {
  const auto world = DefaultWorld();
  std::vector<double> action = {0, 0, 0, -1.0, 0, 1.0, 0, -1.0};  // in range; -1 closes
  EXPECT_TRUE(ClampedActionEntries(*world, action).empty());
  action[0] = 10.0;   // beyond joint 1's 2.8973 rad
  action[5] = -0.1;   // below joint 6's -0.0175 rad
  action[7] = 5.0;    // gripper beyond [-1, 1]
  EXPECT_EQ(ClampedActionEntries(*world, action), (std::vector<int>{0, 5, 7}));
  EXPECT_EQ(ActionEntryRange(*world, 0), (std::array<double, 2>{-2.8973, 2.8973}));
  EXPECT_EQ(ActionEntryRange(*world, 7), (std::array<double, 2>{-1.0, 1.0}));
  EXPECT_THROW(ActionEntryRange(*world, 8), std::out_of_range);
}

TEST(Simulation, HoldingTheResetPoseKeepsEverythingStill) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  const auto cubes0 = sim.CubePoses();
  std::vector<double> action(kResetJoints.begin(), kResetJoints.begin() + 7);
  action.push_back(1.0);
  for (int i = 0; i < 40; ++i) sim.Step(action);
  EXPECT_NEAR(sim.time(), 2.0, 1e-12);
  const auto robot = sim.Robot();
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(robot.q[i], kResetJoints[i], 2e-3) << "joint " << i;
  EXPECT_NEAR(robot.q[7], 0.04, 1e-3);
  const auto cubes = sim.CubePoses();
  for (int c = 0; c < kNumCubes; ++c) {
    EXPECT_LT((cubes[c].translation() - cubes0[c].translation()).norm(), 1e-3) << "cube " << c;
    EXPECT_NEAR(cubes[c].translation().z(), 0.02, 5e-4) << "cube " << c;
  }
  const auto contacts = sim.Contacts();
  const double weight = kCubeDensity * kCubeEdge * kCubeEdge * kCubeEdge * 9.81;
  for (int c = 0; c < kNumCubes; ++c) {
    EXPECT_NEAR(contacts.cube_table_normal_N[c], weight, 0.05 * weight) << "cube " << c;
  }
}

TEST(Simulation, SameActionsGiveBitwiseIdenticalStatesAndImages) {
  const auto world = DefaultWorld();
  Renderer renderer(world->visuals());
  const auto run = [&] {
    Simulation sim(world);
    for (int i = 0; i < 30; ++i) {
      std::vector<double> action(kResetJoints.begin(), kResetJoints.begin() + 7);
      action[0] += 0.01 * i;
      action[3] += 0.005 * i;
      action.push_back(i < 20 ? 1.0 : -1.0);
      sim.Step(action);
    }
    RenderRequest all;
    all.depth = all.segmentation = true;
    auto main =
        renderer.Render(world->main_camera(), world->X_WMainCamera(), sim.VisualPoses(), all);
    auto wrist =
        renderer.Render(world->wrist_camera(), sim.WristCameraPose(), sim.VisualPoses(), all);
    return std::make_tuple(sim.StateBytes(), main.rgb, main.depth, main.segmentation, wrist.rgb);
  };
  const auto a = run();
  const auto b = run();
  EXPECT_EQ(std::get<0>(a), std::get<0>(b));
  EXPECT_GT(std::get<0>(a).size(), 100u);
  EXPECT_TRUE(std::get<1>(a) == std::get<1>(b));
  EXPECT_TRUE(std::get<2>(a) == std::get<2>(b));
  EXPECT_TRUE(std::get<3>(a) == std::get<3>(b));
  EXPECT_TRUE(std::get<4>(a) == std::get<4>(b));
}

}  // namespace
}  // namespace wiser::scenes

namespace wiser::scenes {
namespace {

// Centroid (column, row) of the pixels carrying `id`, and their count.
std::tuple<double, double, int> Centroid(const ImageLabel& labels, std::uint16_t id) {
  double u = 0, v = 0;
  int n = 0;
  for (int r = 0; r < labels.height; ++r) {
    for (int c = 0; c < labels.width; ++c) {
      if (labels.data[r * labels.width + c] == id) {
        u += c;
        v += r;
        ++n;
      }
    }
  }
  return {n ? u / n : -1, n ? v / n : -1, n};
}

std::uint16_t SegmentId(const World& world, SegmentKind kind, int slot) {
  for (const auto& s : world.segments()) {
    if (s.kind == kind && s.slot == slot) return s.id;
  }
  return 0;
}

// The main camera sees four cubes in a row nearer the robot and three
// pictures nearer the camera, with image-left = world -y; each projects where
// the pinhole model puts it.
TEST(World, MainCameraSeesTheLayoutWhereThePinholeModelPutsIt) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  Renderer renderer(world->visuals());
  RenderRequest request;
  request.segmentation = true;
  const auto out =
      renderer.Render(world->main_camera(), world->X_WMainCamera(), sim.VisualPoses(), request);
  const CameraSpec camera = world->main_camera();
  EXPECT_NEAR(camera.fy(), 325.27, 0.01);
  const Eigen::Isometry3d X_CW = world->X_WMainCamera().inverse();
  double previous_u = -1;
  for (int c = 0; c < kNumCubes; ++c) {
    const auto [u, v, n] = Centroid(out.segmentation, SegmentId(*world, SegmentKind::kCube, c));
    ASSERT_GT(n, 50) << "cube " << c;
    EXPECT_GT(u, previous_u) << "cube slots run left to right";
    previous_u = u;
    const Eigen::Vector3d p_C = X_CW * CubeRestPosition(c);
    EXPECT_NEAR(u, camera.fx() * p_C.x() / p_C.z() + camera.cx(), 3.0) << "cube " << c;
    EXPECT_NEAR(v, camera.fy() * p_C.y() / p_C.z() + camera.cy(), 4.0) << "cube " << c;
  }
  previous_u = -1;
  double cube_row =
      std::get<1>(Centroid(out.segmentation, SegmentId(*world, SegmentKind::kCube, 0)));
  for (int p = 0; p < kNumPictures; ++p) {
    const auto [u, v, n] = Centroid(out.segmentation, SegmentId(*world, SegmentKind::kPicture, p));
    ASSERT_GT(n, 500) << "picture " << p;
    EXPECT_GT(u, previous_u);
    previous_u = u;
    EXPECT_GT(v, cube_row) << "pictures are nearer the camera (lower in the image)";
  }
  EXPECT_GT(std::get<2>(Centroid(out.segmentation, SegmentId(*world, SegmentKind::kTable, -1))),
            10000);
}

// Robot-only renders at any configuration come from kinematics alone and
// agree with the simulator's own poses at the same configuration.
TEST(World, RobotOnlyRenderNeedsNoPhysics) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  RobotKinematics kinematics(world);
  Renderer renderer(world->visuals());
  RenderRequest request;
  request.mode = RenderMode::kRobotOnly;
  request.segmentation = true;
  kinematics.SetJoints(JointVector(kResetJoints));
  const auto from_kinematics = renderer.Render(world->main_camera(), world->X_WMainCamera(),
                                               kinematics.VisualPoses(), request);
  const auto from_sim =
      renderer.Render(world->main_camera(), world->X_WMainCamera(), sim.VisualPoses(), request);
  EXPECT_TRUE(from_kinematics.rgb == from_sim.rgb);
  // Only robot links appear.
  std::set<std::uint16_t> ids(from_sim.segmentation.data.begin(), from_sim.segmentation.data.end());
  for (const auto id : ids) {
    if (id == 0) continue;
    EXPECT_EQ(world->segments()[id - 1].kind, SegmentKind::kRobotLink) << "id " << id;
  }
  EXPECT_GT(ids.size(), 2u);
  // Another configuration (hand lowered towards the table) renders differently.
  JointVector q(kResetJoints);
  q[1] += 0.3;
  q[3] += 0.3;
  kinematics.SetJoints(q);
  const auto moved = renderer.Render(world->main_camera(), world->X_WMainCamera(),
                                     kinematics.VisualPoses(), request);
  EXPECT_FALSE(moved.rgb == from_sim.rgb);
}

TEST(Simulation, MimicConstraintKeepsTheFingersEqual) {
  SceneDescription d = DefaultSceneDescription(AssetDir());
  d.physics = PhysicsOptions::ForVersion(1);  // constraints need an rk-* integrator
  d.physics.mimic_constraint = true;
  const auto world = World::Build(d);
  Simulation sim(world);
  std::vector<double> action(kResetJoints.begin(), kResetJoints.begin() + 7);
  action.push_back(-0.2);
  for (int i = 0; i < 10; ++i) sim.Step(action);
  const auto robot = sim.Robot();
  EXPECT_LT(robot.q[7], 0.035);  // closing
  EXPECT_NEAR(robot.q[7], robot.q[8], 1e-6);
}

TEST(Simulation, FingersFollowTheirTargetsWithoutTheConstraint) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  std::vector<double> action(kResetJoints.begin(), kResetJoints.begin() + 7);
  action.push_back(0.0);  // 0.015 m
  for (int i = 0; i < 40; ++i) sim.Step(action);
  const auto robot = sim.Robot();
  EXPECT_NEAR(robot.q[7], 0.015, 1e-3);
  EXPECT_NEAR(robot.q[7], robot.q[8], 1e-6);  // same target, same gains, symmetric
}

TEST(Simulation, ResetRejectsNonFiniteJoints) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  JointVector q(kResetJoints);
  q[2] = NAN;
  EXPECT_THAT([&] { sim.Reset(q); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("reset joint 2")));
}

}  // namespace
}  // namespace wiser::scenes

namespace wiser::scenes {
namespace {

// Pressing the open gripper down onto the table shows up as finger-table
// contact, and the table stops the fingers (they do not pass through it).
TEST(Simulation, FingersPressingTheTableAreReported) {
  const auto world = DefaultWorld();
  Simulation sim(world);
  RobotKinematics kinematics(world);
  JointVector q(kResetJoints);
  // Lower the hand by bending the shoulder and elbow until the TCP is 1 cm
  // below the table top (a target the table must resist).
  for (int i = 0; i < 200; ++i) {
    kinematics.SetJoints(q);
    if (kinematics.TcpPose().translation().z() < -0.01) break;
    q[1] += 0.005;
    q[3] += 0.004;
  }
  std::vector<double> action(q.begin(), q.begin() + 7);
  action.push_back(1.0);
  for (int i = 0; i < 40; ++i) sim.Step(action);
  const ContactReport contacts = sim.Contacts();
  EXPECT_GT(contacts.finger_table_normal_N[0] + contacts.finger_table_normal_N[1], 1.0);
  EXPECT_GT(sim.Robot().X_WTcp.translation().z(), -0.005);
}

}  // namespace
}  // namespace wiser::scenes
