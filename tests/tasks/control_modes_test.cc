#include "tasks/control_modes.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tasks/expert.h"
#include "tasks/rollout.h"
#include "tests/support/test_world.h"

namespace wiser::tasks {
namespace {

using ::testing::HasSubstr;

// IK tolerances (scenes::IkOptions defaults) the end-effector modes reach.
constexpr double kIkPositionTolerance = 1e-4;
constexpr double kIkRotationTolerance = 1e-3;

Eigen::Isometry3d TcpAt(const std::shared_ptr<const scenes::World>& world,
                        const std::vector<double>& joint_action, const scenes::JointVector& q) {
  scenes::RobotKinematics kinematics(world);
  scenes::JointVector target = q;
  for (int i = 0; i < scenes::kNumArmJoints; ++i) target[i] = joint_action[i];
  kinematics.SetJoints(target);
  return kinematics.TcpPose();
}

double RotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

TEST(ControlModes, NamesRoundTripAndOscPoseHasRobosuitesSpelling) {
  for (const ControlMode m : AllControlModes()) {
    EXPECT_EQ(ParseControlMode(ControlModeName(m)), m);
  }
  EXPECT_EQ(ParseControlMode("OSC_POSE"), ControlMode::kOscPose);
  EXPECT_STREQ(ControlModeName(ControlMode::kPdEeDeltaPose), "pd_ee_delta_pose");
}

TEST(ControlModes, AnUnknownNameIsRefusedWithTheValidOnes) {
  try {
    ParseControlMode("pd_ee_delta_pos");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "control mode 'pd_ee_delta_pos' is not valid; valid: pd_joint_pos, "
              "pd_joint_delta_pos, pd_ee_delta_pose, pd_ee_pose, osc_pose (or OSC_POSE)");
  }
}

TEST(ControlModes, SizesAndBounds) {
  const auto world = testing::DefaultTestWorld();
  EXPECT_EQ(ActionSize(ControlMode::kPdJointPos), 8);
  EXPECT_EQ(ActionSize(ControlMode::kPdJointDeltaPos), 8);
  EXPECT_EQ(ActionSize(ControlMode::kPdEeDeltaPose), 7);
  EXPECT_EQ(ActionSize(ControlMode::kPdEePose), 7);
  EXPECT_EQ(ActionSize(ControlMode::kOscPose), 7);
  const auto joint = ActionBounds(ControlMode::kPdJointPos, *world);
  ASSERT_EQ(joint.size(), 8u);
  EXPECT_EQ(joint[0][0], world->joints()[0].lower);
  EXPECT_EQ(joint[3][1], world->joints()[3].upper);
  EXPECT_EQ(joint[7], (std::array<double, 2>{-1, 1}));
  for (const ControlMode m :
       {ControlMode::kPdJointDeltaPos, ControlMode::kPdEeDeltaPose, ControlMode::kOscPose}) {
    for (const auto& b : ActionBounds(m, *world)) EXPECT_EQ(b, (std::array<double, 2>{-1, 1}));
  }
  const auto pose = ActionBounds(ControlMode::kPdEePose, *world);
  EXPECT_EQ(pose[0], (std::array<double, 2>{-1, 1}));
  EXPECT_EQ(pose[4], (std::array<double, 2>{-scenes::kPi, scenes::kPi}));
  EXPECT_EQ(ActionEntryName(ControlMode::kPdEeDeltaPose, *world, 3), "rot_x");
  EXPECT_EQ(ActionEntryName(ControlMode::kPdJointDeltaPos, *world, 0), "joint 1 (panda_joint1)");
  EXPECT_THROW(ActionEntryName(ControlMode::kOscPose, *world, 7), std::out_of_range);
}

TEST(ControlModes, EulerXyzIsRxRyRzAndInverts) {
  const Eigen::Vector3d a(0.3, -0.2, 0.7);
  const Eigen::Matrix3d R = EulerXyzToMatrix(a);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  EXPECT_LT((R - expected).norm(), 1e-15);
  EXPECT_LT((MatrixToEulerXyz(R) - a).norm(), 1e-12);
  // Small negative angles stay small (no wrap to pi, as Eigen's eulerAngles does).
  EXPECT_LT((MatrixToEulerXyz(EulerXyzToMatrix({-0.01, 0.02, -0.03})) -
             Eigen::Vector3d(-0.01, 0.02, -0.03))
                .norm(),
            1e-12);
}

class Converting : public ::testing::Test {
 protected:
  void SetUp() override { sim.Reset(); }
  std::shared_ptr<const scenes::World> world = testing::DefaultTestWorld();
  scenes::Simulation sim{world};
  Eigen::Isometry3d Tcp() { return TcpAt(world, JointAction(), sim.Robot().q); }
  std::vector<double> JointAction() {
    const scenes::JointVector q = sim.Robot().q;
    return std::vector<double>(q.begin(), q.begin() + 8);
  }
};

TEST_F(Converting, ZeroDeltasHoldThePose) {
  const scenes::JointVector q = sim.Robot().q;
  for (const ControlMode m :
       {ControlMode::kPdJointDeltaPos, ControlMode::kPdEeDeltaPose, ControlMode::kOscPose}) {
    ActionController controller(world, m);
    std::vector<double> zero(static_cast<size_t>(ActionSize(m)), 0.0);
    const ConvertedAction out = controller.Convert(zero, sim);
    ASSERT_EQ(out.joint_action.size(), 8u);
    EXPECT_FALSE(out.ik_failed);
    EXPECT_TRUE(out.clipped.empty());
    for (int i = 0; i < scenes::kNumArmJoints; ++i) {
      EXPECT_NEAR(out.joint_action[i], q[i], 1e-9) << ControlModeName(m) << " joint " << i;
    }
  }
}

TEST_F(Converting, AFullScaleXInputMovesTheTcpByTheFullScaleDelta) {
  const Eigen::Isometry3d X_WTcp = Tcp();
  struct Case {
    ControlMode mode;
    double full_scale_m;
  };
  for (const Case c : {Case{ControlMode::kPdEeDeltaPose, 0.1}, Case{ControlMode::kOscPose, 0.05}}) {
    ActionController controller(world, c.mode);
    const ConvertedAction out = controller.Convert({1, 0, 0, 0, 0, 0, 1}, sim);
    ASSERT_FALSE(out.ik_failed) << ControlModeName(c.mode);
    const Eigen::Isometry3d X_WNew = TcpAt(world, out.joint_action, sim.Robot().q);
    const Eigen::Vector3d moved = X_WNew.translation() - X_WTcp.translation();
    EXPECT_NEAR(moved.x(), c.full_scale_m, kIkPositionTolerance) << ControlModeName(c.mode);
    EXPECT_NEAR(moved.y(), 0, kIkPositionTolerance);
    EXPECT_NEAR(moved.z(), 0, kIkPositionTolerance);
    EXPECT_LT(RotationAngle(X_WNew.linear() * X_WTcp.linear().transpose()), kIkRotationTolerance);
  }
}

TEST_F(Converting, RotationDeltasTurnAboutTheBaseAxesOnTheLeft) {
  const Eigen::Isometry3d X_WTcp = Tcp();
  struct Case {
    ControlMode mode;
    double full_scale_rad;
  };
  for (const Case c : {Case{ControlMode::kPdEeDeltaPose, 0.1}, Case{ControlMode::kOscPose, 0.5}}) {
    ActionController controller(world, c.mode);
    const ConvertedAction out = controller.Convert({0, 0, 0, 0, 0, 1, 0}, sim);
    ASSERT_FALSE(out.ik_failed) << ControlModeName(c.mode);
    const Eigen::Isometry3d X_WNew = TcpAt(world, out.joint_action, sim.Robot().q);
    const Eigen::Matrix3d expected =
        Eigen::AngleAxisd(c.full_scale_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        X_WTcp.linear();
    EXPECT_LT(RotationAngle(X_WNew.linear() * expected.transpose()), kIkRotationTolerance)
        << ControlModeName(c.mode);
    EXPECT_LT((X_WNew.translation() - X_WTcp.translation()).norm(), kIkPositionTolerance);
  }
}

TEST_F(Converting, AbsolutePoseReachesItsTargetInTheBaseFrame) {
  const Eigen::Isometry3d X_WTcp = Tcp();
  const Eigen::Vector3d p_B =
      X_WTcp.translation() - scenes::kRobotBase + Eigen::Vector3d(0, 0.05, -0.05);
  const Eigen::Vector3d angles = MatrixToEulerXyz(X_WTcp.linear());
  ActionController controller(world, ControlMode::kPdEePose);
  const ConvertedAction out =
      controller.Convert({p_B.x(), p_B.y(), p_B.z(), angles.x(), angles.y(), angles.z(), -1}, sim);
  ASSERT_FALSE(out.ik_failed);
  const Eigen::Isometry3d X_WNew = TcpAt(world, out.joint_action, sim.Robot().q);
  EXPECT_LT((X_WNew.translation() - (p_B + scenes::kRobotBase)).norm(), kIkPositionTolerance);
  EXPECT_LT(RotationAngle(X_WNew.linear() * X_WTcp.linear().transpose()), kIkRotationTolerance);
  EXPECT_EQ(out.joint_action[7], -1);
}

TEST_F(Converting, JointDeltasAddToTheCurrentJoints) {
  const scenes::JointVector q = sim.Robot().q;
  ActionController controller(world, ControlMode::kPdJointDeltaPos);
  const ConvertedAction out = controller.Convert({1, -0.5, 0, 0, 0, 0, 0, -1}, sim);
  EXPECT_DOUBLE_EQ(out.joint_action[0], q[0] + 0.1);
  EXPECT_DOUBLE_EQ(out.joint_action[1], q[1] - 0.05);
  EXPECT_EQ(out.joint_action[2], q[2]);
  EXPECT_EQ(out.joint_action[7], -1);
}

TEST_F(Converting, GripperSignsAndClippedEntries) {
  ActionController maniskill(world, ControlMode::kPdEeDeltaPose);
  const ConvertedAction m = maniskill.Convert({2, 0, 0, 0.8, 0.8, 0, 1.5}, sim);
  EXPECT_EQ(m.clipped, (std::vector<int>{0, 3, 4, 5, 6}));  // rotation clipped by its norm
  EXPECT_EQ(m.joint_action[7], 1);                          // ManiSkill: +1 open, as wiser
  ActionController libero(world, ControlMode::kOscPose);
  const ConvertedAction o = libero.Convert({0, -3, 0, 0, 0, 0, -1}, sim);
  EXPECT_EQ(o.clipped, (std::vector<int>{1}));
  // wiser's sign in every mode (LIBERO's sign is the libero adapter's).
  EXPECT_EQ(o.joint_action[7], -1);
  EXPECT_EQ(libero.Convert({0, 0, 0, 0, 0, 0, 1}, sim).joint_action[7], 1);
}

TEST_F(Converting, IkFailureKeepsThePreviousTargets) {
  ActionController controller(world, ControlMode::kPdEePose);
  // 1 m above and beside the base: out of the Panda's reach.
  const ConvertedAction out = controller.Convert({1, 1, 1, 0, 0, 0, -1}, sim);
  EXPECT_TRUE(out.ik_failed);
  const scenes::JointVector targets = sim.Targets();
  for (int i = 0; i < scenes::kNumArmJoints; ++i) EXPECT_EQ(out.joint_action[i], targets[i]);
  EXPECT_EQ(out.joint_action[7], -1);  // the gripper still moves
}

TEST_F(Converting, BadActionsAreRefusedNamingTheEntry) {
  ActionController controller(world, ControlMode::kPdEeDeltaPose);
  EXPECT_THAT([&] { controller.Convert(std::vector<double>(8, 0.0), sim); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  "control mode pd_ee_delta_pose: action has 8 numbers; valid: 7 (dx, dy, dz, "
                  "rot_x, rot_y, rot_z, gripper)"));
  EXPECT_THAT(
      [&] {
        controller.Convert({0, 0, 0, NAN, 0, 0, 0}, sim);
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("action entry 3 (rot_x) is nan; valid: finite numbers")));
}

TEST_F(Converting, IsDeterministic) {
  for (const ControlMode m : AllControlModes()) {
    ActionController a(world, m), b(world, m);
    std::vector<double> action(static_cast<size_t>(ActionSize(m)), 0.3);
    if (m == ControlMode::kPdEePose) action = {0.5, 0.1, 0.3, 3.1, 0.1, 0.2, 1};
    const ConvertedAction first = a.Convert(action, sim);
    a.Convert(std::vector<double>(action.size(), -0.2), sim);  // scratch state in between
    const ConvertedAction again = a.Convert(action, sim);
    const ConvertedAction other = b.Convert(action, sim);
    EXPECT_EQ(first.joint_action, again.joint_action) << ControlModeName(m);
    EXPECT_EQ(first.joint_action, other.joint_action) << ControlModeName(m);
  }
}

// An observer that keeps what the rollout says it executed.
class Executed : public RolloutObserver {
 public:
  void AfterControlStep(int, const std::vector<double>& mode_action,
                        const ConvertedAction& executed, const scenes::Simulation&,
                        const StepMetrics&) override {
    mode_actions.push_back(mode_action);
    joint_actions.push_back(executed.joint_action);
  }
  std::vector<std::vector<double>> mode_actions, joint_actions;
};

// The expert's plan as pd_ee_delta_pose actions (and the other modes) solves
// tasks through the rollout; the joint actions the rollout reports replay
// bitwise in pd_joint_pos.
TEST(ExpertInControlModes, SolvesTasksAndItsJointActionsReplayBitwise) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  const scenes::JointVector start(scenes::kResetJoints);
  struct Case {
    ControlMode mode;
    int cube, picture;
  };
  for (const Case c :
       {Case{ControlMode::kPdEeDeltaPose, 0, 2}, Case{ControlMode::kPdEeDeltaPose, 3, 0},
        Case{ControlMode::kPdEeDeltaPose, 1, 1}, Case{ControlMode::kOscPose, 2, 1},
        Case{ControlMode::kPdEePose, 1, 0}, Case{ControlMode::kPdJointDeltaPos, 2, 2}}) {
    const char* name = ControlModeName(c.mode);
    ExpertInMode expert(world, c.cube, c.picture, c.mode);
    Rollout rollout(sim, c.cube, c.picture, c.mode);
    Executed executed;
    rollout.Run(start, scenes::kEpisodeSteps, expert, {&executed});
    const EpisodeMetrics& m = rollout.metrics();
    EXPECT_TRUE(m.success) << name << " cube " << c.cube << " picture " << c.picture << ": cube "
                           << m.cube_to_goal_m << " m from goal";
    EXPECT_EQ(m.held_cube_end, c.cube) << name;
    ASSERT_EQ(executed.mode_actions.size(), static_cast<size_t>(scenes::kEpisodeSteps));
    EXPECT_EQ(executed.mode_actions, expert.handed_out());
    EXPECT_EQ(executed.mode_actions[0].size(), static_cast<size_t>(ActionSize(c.mode)));
    const std::string state = sim.StateBytes();

    FixedActions joint(executed.joint_actions);
    Rollout replay(sim, c.cube, c.picture);
    replay.Run(start, scenes::kEpisodeSteps, joint);
    EXPECT_EQ(sim.StateBytes(), state) << name;

    FixedActions again(executed.mode_actions);
    Rollout mode_replay(sim, c.cube, c.picture, c.mode);
    mode_replay.Run(start, scenes::kEpisodeSteps, again);
    EXPECT_EQ(sim.StateBytes(), state) << name;
  }
}

TEST(ExpertInControlModes, RunExpertEpisodeTakesTheMode) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  const ExpertEpisode e = RunExpertEpisode(
      sim, world, 2, 0, scenes::JointVector(scenes::kResetJoints), {}, ControlMode::kPdEeDeltaPose);
  EXPECT_TRUE(e.metrics.success);
  ASSERT_EQ(e.actions.size(), static_cast<size_t>(scenes::kEpisodeSteps));
  EXPECT_EQ(e.actions[0].size(), 7u);
  EXPECT_EQ(e.ik_failures, 0);
}

}  // namespace
}  // namespace wiser::tasks
