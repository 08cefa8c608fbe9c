#include "scenes/robot.h"

#include <stdexcept>

#include "common/text.h"

namespace wiser::scenes {

RobotSpec PandaRobot() {
  RobotSpec r;
  r.name = "panda";
  r.urdf_path = std::string(WISER_SOURCE_DIR) + "/scenes/robots/panda/panda.urdf";
  r.arm_joints = 7;
  r.tcp_link = "panda_hand_tcp";
  r.wrist_camera_link = "panda_wrist_camera";
  r.p_WBase = kRobotBase;
  r.reset = kResetJoints;
  r.finger_closed = kFingerTargetClosed;
  r.finger_open = kFingerTargetOpen;
  return r;
}

RobotSpec Xarm6Robot() {
  RobotSpec r;
  r.name = "xarm6";
  r.urdf_path = std::string(WISER_SOURCE_DIR) + "/scenes/robots/xarm6/xarm6.urdf";
  r.arm_joints = 6;
  r.tcp_link = "link_tcp";
  r.wrist_camera_link = "wrist_camera";
  // 0.1 m in front of the Panda's base: from there the arm reaches every
  // goal point with the gripper pointing down (from the Panda's base the far
  // pictures lie beyond its reach; scenes/robots/xarm6/README.md).
  r.p_WBase = kRobotBase + Eigen::Vector3d(0.1, 0.0, 0.0);
  // Gripper pointing straight down 0.17 above the table at the table's
  // centre line (q2 + q3 + q5 = 0 keeps the flange level), fingers open and
  // closing along world x, as the Panda's retract pose.
  r.reset = {0.0, 0.175, -1.24, 0.0, 1.065, -kPi / 2, 0.0, 0.0425, 0.0425};
  // The xArm Gripper's stroke: 0-85 mm between the pads, 0.0425 per finger.
  r.finger_closed = -0.01;
  r.finger_open = 0.0425;
  return r;
}

std::vector<std::string> RobotNames() { return {"panda", "xarm6"}; }

std::string RobotNameList() { return common::Join(RobotNames()); }

RobotSpec RobotByName(const std::string& name) {
  if (name == "panda") return PandaRobot();
  if (name == "xarm6") return Xarm6Robot();
  throw std::invalid_argument("robot: unknown robot '" + name + "'; valid: " + RobotNameList());
}

JointVector JointsFromState(const RobotSpec& robot, const std::vector<double>& state) {
  if (static_cast<int>(state.size()) != robot.state_size()) {
    throw std::invalid_argument("robot: " + robot.name + " state has " +
                                std::to_string(robot.state_size()) + " entries; got " +
                                std::to_string(state.size()));
  }
  JointVector q{};
  for (int e = 0; e < robot.state_size(); ++e) q[robot.SlotOfStateEntry(e)] = state[e];
  return q;
}

std::vector<double> StateFromJoints(const RobotSpec& robot, const JointVector& q) {
  std::vector<double> state(static_cast<size_t>(robot.state_size()));
  for (int e = 0; e < robot.state_size(); ++e) state[e] = q[robot.SlotOfStateEntry(e)];
  return state;
}

}  // namespace wiser::scenes
