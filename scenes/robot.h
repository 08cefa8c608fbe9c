// The robots a wiser world can be built with, as plain descriptions.
//
// A RobotSpec names everything the world builder, the controller, the expert
// and the wire need to know about one robot beyond its URDF: how many arm
// joints it has, its TCP and wrist camera links, where its base stands, its
// reset configuration and the finger targets its gripper command maps to.
// Specs are values, looked up by name (RobotByName); there is no registry
// state. A second robot is a URDF and a spec, not an edit in every command.
//
// Joint vectors (JointVector) have one layout for every robot: entries
// 0..arm_joints-1 are the arm joints in URDF order (rad), entries
// kFingerSlot and kFingerSlot + 1 the two finger joints (m), and the entries
// between (for a robot with fewer than kMaxArmJoints arm joints) are unused:
// zero, and ignored everywhere. The Panda fills every entry, so its vectors
// are what they always were.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scenes/layout.h"

namespace wiser::scenes {

inline constexpr int kMaxArmJoints = kNumArmJoints;  // the most arm joints a robot may have (7)
inline constexpr int kFingerSlot = kMaxArmJoints;    // JointVector index of the first finger (7)

using JointVector = std::array<double, kNumJoints>;  // arm (rad), unused zeros, 2 fingers (m)

struct RobotSpec {
  std::string name;       // "panda", "xarm6"
  std::string urdf_path;  // the bundled URDF (absolute)
  int arm_joints = kMaxArmJoints;
  std::string tcp_link;                  // the TCP frame (between the finger pads)
  std::string wrist_camera_link;         // the wrist camera's optical frame (OpenCV convention)
  Eigen::Vector3d p_WBase = kRobotBase;  // where the root link stands, identity rotation
  JointVector reset{};                   // reset ("retract") configuration
  // Finger targets (m) that the gripper command -1 (closed) and +1 (open)
  // map to, linearly; the URDF limits then clamp them (the closed target
  // below 0 becomes 0: the drive squeezes whatever it holds).
  double finger_closed = kFingerTargetClosed;
  double finger_open = kFingerTargetOpen;

  // The action of pd_joint_pos: the arm joint targets, then the gripper.
  int action_size() const { return arm_joints + 1; }
  // The proprioceptive state on the wire: the arm joints, then both fingers.
  int state_size() const { return arm_joints + 2; }
  // Whether JointVector entry `slot` is one of this robot's joints.
  bool UsesSlot(int slot) const { return slot < arm_joints || slot >= kFingerSlot; }
  // The JointVector slot of state entry `entry` (0..state_size()-1).
  int SlotOfStateEntry(int entry) const {
    return entry < arm_joints ? entry : kFingerSlot + (entry - arm_joints);
  }
};

// The Franka Emika Panda with the Franka Hand (scenes/robots/panda): the
// benchmark's robot.
RobotSpec PandaRobot();
// The UFACTORY xArm6 with a parallel gripper of the xArm Gripper's stroke
// (scenes/robots/xarm6, README.md there).
RobotSpec Xarm6Robot();

// The names RobotByName knows, in a fixed order: "panda", "xarm6".
std::vector<std::string> RobotNames();
// "panda, xarm6", for messages.
std::string RobotNameList();
// The spec of robot `name`. Throws std::invalid_argument naming the value and
// the valid names.
RobotSpec RobotByName(const std::string& name);

// A JointVector from a robot's state entries (arm joints, then fingers).
JointVector JointsFromState(const RobotSpec& robot, const std::vector<double>& state);
// A robot's state entries (arm joints, then fingers) of a JointVector.
std::vector<double> StateFromJoints(const RobotSpec& robot, const JointVector& q);

}  // namespace wiser::scenes
