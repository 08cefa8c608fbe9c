// The second robot: the xArm6 world builds from its URDF, its kinematics are
// UFACTORY's, its joint vectors keep the shared layout (scenes/robot.h), the
// expert solves its tasks, and the robot names are checked.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenes/robot.h"
#include "scenes/simulation.h"
#include "tasks/expert.h"
#include "tasks/grasp_check.h"
#include "tasks/scene_setup.h"
#include "tests/support/test_world.h"

namespace wiser::scenes {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const World> Xarm6World() {
  static const std::shared_ptr<const World> world = [] {
    SceneDescription d = DefaultSceneDescription(wiser::testing::TestAssetDir());
    d.robot = "xarm6";
    return World::Build(d);
  }();
  return world;
}

TEST(Robot, NamesAreCheckedAndListed) {
  EXPECT_EQ(RobotNameList(), "panda, xarm6");
  EXPECT_EQ(RobotByName("panda").arm_joints, 7);
  EXPECT_EQ(RobotByName("xarm6").arm_joints, 6);
  EXPECT_EQ(RobotByName("panda").action_size(), 8);
  EXPECT_EQ(RobotByName("xarm6").action_size(), 7);
  EXPECT_EQ(RobotByName("xarm6").state_size(), 8);
  try {
    RobotByName("bogus");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "robot: unknown robot 'bogus'; valid: panda, xarm6");
  }
  SceneDescription d = DefaultSceneDescription(wiser::testing::TestAssetDir());
  d.robot = "ur5";
  EXPECT_THAT([&] { World::Build(d); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("unknown robot 'ur5'")));
}

TEST(Robot, StateEntriesSkipTheUnusedSlot) {
  const RobotSpec xarm = Xarm6Robot();
  const JointVector q = {1, 2, 3, 4, 5, 6, 0, 0.01, 0.02};
  EXPECT_EQ(StateFromJoints(xarm, q), (std::vector<double>{1, 2, 3, 4, 5, 6, 0.01, 0.02}));
  EXPECT_EQ(JointsFromState(xarm, StateFromJoints(xarm, q)), q);
  const RobotSpec panda = PandaRobot();
  EXPECT_EQ(StateFromJoints(panda, panda.reset).size(), 9u);
  EXPECT_EQ(JointsFromState(panda, StateFromJoints(panda, panda.reset)), panda.reset);
}

TEST(Xarm6, UrdfLoadsWithSixArmJointsAndTwoFingers) {
  const auto world = Xarm6World();
  EXPECT_EQ(world->robot().name, "xarm6");
  const auto& joints = world->joints();
  for (int i = 0; i < 6; ++i) EXPECT_EQ(joints[i].name, "joint" + std::to_string(i + 1));
  EXPECT_EQ(joints[6].name, "");  // the unused slot
  EXPECT_EQ(joints[6].lower, 0.0);
  EXPECT_EQ(joints[6].upper, 0.0);
  EXPECT_EQ(joints[kFingerSlot].name, "left_finger_joint");
  EXPECT_EQ(joints[kFingerSlot + 1].name, "right_finger_joint");
  EXPECT_DOUBLE_EQ(joints[kFingerSlot].upper, 0.0425);
  EXPECT_DOUBLE_EQ(joints[2].lower, -3.927);
  EXPECT_DOUBLE_EQ(joints[2].upper, 0.19198);
}

// UFACTORY's documented zero pose: the flange at (0.207, 0, 0.112) from the
// base, pointing straight down.
TEST(Xarm6, ForwardKinematicsOfTheZeroAndResetPoses) {
  const auto world = Xarm6World();
  RobotKinematics kinematics(world);
  JointVector zero{};
  kinematics.SetJoints(zero);
  const Eigen::Isometry3d X_WFlange = kinematics.LinkPose("link6");
  const Eigen::Vector3d p_BFlange = X_WFlange.translation() - world->robot().p_WBase;
  EXPECT_NEAR(p_BFlange.x(), 0.207, 1e-9);
  EXPECT_NEAR(p_BFlange.y(), 0.0, 1e-9);
  EXPECT_NEAR(p_BFlange.z(), 0.112, 1e-9);
  EXPECT_NEAR(X_WFlange.linear().col(2).z(), -1.0, 1e-9);

  kinematics.SetJoints(world->robot().reset);
  const Eigen::Isometry3d X_WTcp = kinematics.TcpPose();
  EXPECT_NEAR(X_WTcp.translation().x(), 0.0004, 1e-4);
  EXPECT_NEAR(X_WTcp.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(X_WTcp.translation().z(), 0.1707, 1e-4);
  // Pointing straight down, fingers closing along world x (TCP x = world +y).
  EXPECT_NEAR(X_WTcp.linear().col(2).z(), -1.0, 1e-9);
  EXPECT_NEAR(X_WTcp.linear().col(0).y(), 1.0, 1e-9);
  // The wrist camera looks down too, from above the TCP.
  const Eigen::Isometry3d X_WCamera = kinematics.WristCameraPose();
  EXPECT_LT(X_WCamera.linear().col(2).z(), -0.9);
  EXPECT_GT(X_WCamera.translation().z(), X_WTcp.translation().z());
  // The Jacobian has no column for the unused slot.
  EXPECT_TRUE(kinematics.TcpJacobian().col(6).isZero());
  EXPECT_FALSE(kinematics.TcpJacobian().col(5).isZero());
}

TEST(Xarm6, ActionsHaveSevenNumbers) {
  const auto world = Xarm6World();
  Simulation sim(world);
  EXPECT_EQ(sim.Robot().q, world->robot().reset);
  std::vector<double> hold(world->robot().reset.begin(), world->robot().reset.begin() + 6);
  hold.push_back(1.0);
  const JointVector targets = ActionToJointTargets(*world, hold);
  EXPECT_EQ(targets[6], 0.0);
  EXPECT_DOUBLE_EQ(targets[kFingerSlot], 0.0425);
  hold.back() = -1.0;
  EXPECT_EQ(ActionToJointTargets(*world, hold)[kFingerSlot], 0.0);  // -0.01 clamped
  std::vector<double> eight(8, 0.0);
  EXPECT_THAT([&] { sim.Step(eight); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("got 8 numbers; valid: 7 (6 arm joint targets in rad, then the "
                            "gripper in [-1, 1]) for robot xarm6")));
  sim.Step(hold);
  EXPECT_EQ(sim.Robot().q[6], 0.0);
}

}  // namespace
}  // namespace wiser::scenes

namespace wiser::tasks {
namespace {

// The expert solves xArm6 tasks from the reset pose and from a noisy
// demonstration start; the same plan twice gives the same state bitwise.
TEST(Xarm6Expert, SolvesTasksAndIsDeterministic) {
  const auto world = scenes::Xarm6World();
  scenes::Simulation sim(world);
  const std::vector<std::array<int, 2>> slots = {{0, 2}, {3, 0}};
  for (const auto& [cube, picture] : slots) {
    const ExpertEpisode e = RunExpertEpisode(sim, world, cube, picture, world->robot().reset);
    EXPECT_TRUE(e.metrics.success) << "cube " << cube << " picture " << picture << ": "
                                   << e.metrics.cube_to_goal_m << " m from the goal";
    EXPECT_EQ(e.actions.front().size(), 7u);
  }
  const TaskId id{Split::kTrain, "animal", 7};
  const scenes::JointVector start = DemoStart(id, 2, 5, world->robot());
  EXPECT_EQ(start[6], 0.0);
  EXPECT_NE(start[0], world->robot().reset[0]);
  const ExpertEpisode a = RunExpertEpisode(sim, world, id.cube_slot(), id.picture_slot(), start);
  const std::string bytes = sim.StateBytes();
  EXPECT_TRUE(a.metrics.success) << a.metrics.cube_to_goal_m;
  RunExpertEpisode(sim, world, id.cube_slot(), id.picture_slot(), start);
  EXPECT_EQ(sim.StateBytes(), bytes);
}

TEST(Xarm6GraspCheck, PassesWithThePandasTolerances) {
  const auto world = scenes::Xarm6World();
  scenes::Simulation sim(world);
  const GraspCheckResult r = RunGraspCheck(sim, world);
  EXPECT_TRUE(r.passed) << r.failure;
  EXPECT_LE(r.max_slip_m, GraspCheckOptions{}.max_slip_m);
}

}  // namespace
}  // namespace wiser::tasks
