// Control modes: the action spaces users bring (ManiSkill 3's controllers,
// LIBERO / robosuite's OSC_POSE delta convention), each converted to wiser's
// one native action, the 8-number pd_joint_pos action (7 absolute arm joint
// targets in rad + gripper, +1 open, -1 closed), at every control step.
//
//   pd_joint_pos        8: joint targets (rad, URDF limits) + gripper [-1, 1];
//                       passed through unchanged (the simulator clamps)
//   pd_joint_delta_pos  8: normalised [-1, 1] -> +-0.1 rad added to the
//                       current joint positions (ManiSkill use_target=False)
//                       + gripper [-1, 1]
//   pd_ee_delta_pose    7: normalised [-1, 1] -> +-0.1 m TCP translation in
//                       the robot base frame, rotation vector clipped to norm
//                       1 -> 0.1 rad Euler XYZ angles, applied on the left of
//                       the current TCP rotation (ManiSkill's frame
//                       root_translation:root_aligned_body_rotation) + gripper
//   pd_ee_pose          7: absolute TCP position in the base frame (m, within
//                       +-1 m) and Euler XYZ angles (rad, within +-pi) +
//                       gripper [-1, 1]
//   osc_pose            7: LIBERO's OSC_POSE deltas: each entry clipped to
//                       [-1, 1] -> +-0.05 m translation and a +-0.5 rad
//                       axis-angle (rotation vector) applied on the left, in
//                       the base frame + gripper [-1, 1]
//
// The gripper is wiser's sign (+1 open, -1 closed) in every mode: a policy
// with another convention (LIBERO's -1 open / +1 close) names it with its
// adapter (policies/adapters.h), which converts before the mode sees it.
//
// The Euler XYZ convention is ManiSkill's (pytorch3d's "XYZ"): R = Rx(a)
// Ry(b) Rz(c). Deltas are relative to the current state the action is
// applied to (the measured joints and TCP pose), never to the last target.
// The end-effector modes solve the target TCP pose with the expert's damped
// least squares IK (scenes::SolveTcpPose), warm-started from the current
// joints, with a bounded iteration count; when it does not converge the arm
// keeps its previous joint targets (ManiSkill: "IK failure keeps the previous
// target") and the gripper still moves. docs/policies.md#control-modes has
// the numbers and their sources.
//
// An ActionController owns a kinematics scratch object: one per thread. Its
// conversions are pure functions of the simulator state and the input: same
// state and input, bitwise the same output.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "scenes/inverse_kinematics.h"
#include "scenes/simulation.h"

namespace wiser::tasks {

enum class ControlMode { kPdJointPos, kPdJointDeltaPos, kPdEeDeltaPose, kPdEePose, kOscPose };

// "pd_joint_pos", "pd_joint_delta_pos", "pd_ee_delta_pose", "pd_ee_pose",
// "osc_pose".
const char* ControlModeName(ControlMode mode);
// Every mode, in enum order.
const std::vector<ControlMode>& AllControlModes();
// The names of ControlModeName, and "OSC_POSE" (robosuite's spelling) for
// osc_pose. Throws std::invalid_argument "control mode 'x' is not valid;
// valid: pd_joint_pos, ...".
ControlMode ParseControlMode(const std::string& name);
// "pd_joint_pos, pd_joint_delta_pos, pd_ee_delta_pose, pd_ee_pose, osc_pose".
std::string ControlModeNames();

// Numbers per action row: the robot's action_size() for the joint modes (8 on
// the Panda, 7 on the xArm6), 7 for the end-effector ones.
int ActionSize(ControlMode mode, const scenes::RobotSpec& robot);
// The Panda's (8 numbers in the joint modes).
int ActionSize(ControlMode mode);
// The valid range [low, high] of each input entry (what a gymnasium Box's
// low / high would be): joint limits (rad) and [-1, 1] for pd_joint_pos,
// [-1, 1] for the normalised modes, the workspace box and +-pi for
// pd_ee_pose.
std::vector<std::array<double, 2>> ActionBounds(ControlMode mode, const scenes::World& world);
// A short name of input entry `entry` for messages: "joint 1 (panda_joint1)",
// "dx", "rot_z", "gripper". Throws std::out_of_range for another index.
std::string ActionEntryName(ControlMode mode, const scenes::World& world, int entry);

struct ControllerOptions {
  // IK of the end-effector modes: bounded so that a step stays cheap (a
  // full-scale delta converges in a few iterations).
  scenes::IkOptions ik = [] {
    scenes::IkOptions o;
    o.max_iterations = 100;
    return o;
  }();
};

// One converted action.
struct ConvertedAction {
  std::vector<double> joint_action;  // 8 numbers, pd_joint_pos
  std::vector<int> clipped;          // input entries clipped into their range, ascending
  bool ik_failed = false;            // IK did not converge: the arm kept its previous targets
};

class ActionController {
 public:
  ActionController(std::shared_ptr<const scenes::World> world, ControlMode mode,
                   ControllerOptions options = {});
  ~ActionController();
  ActionController(const ActionController&) = delete;
  ActionController& operator=(const ActionController&) = delete;

  ControlMode mode() const { return mode_; }

  // Converts `action` (ActionSize(mode) numbers) for the state of `sim` it
  // is applied to. Throws std::invalid_argument naming the mode, the entry
  // and the value for a wrong length or a non-finite entry. In pd_joint_pos
  // the action is returned as given and `clipped` lists
  // scenes::ClampedActionEntries; the simulator validates it.
  ConvertedAction Convert(const std::vector<double>& action, const scenes::Simulation& sim);
  // Convert's joint action; `clipped`, if given, gets the clipped entries.
  std::vector<double> ToJointAction(const std::vector<double>& action,
                                    const scenes::Simulation& sim,
                                    std::vector<int>* clipped = nullptr);

  // The inverse, for scripted controllers: the mode's action that aims, from
  // the state of `sim`, at the joint configuration of the 8-number
  // `joint_action` (its TCP pose for the end-effector modes), normalised and
  // clipped into ActionBounds. In pd_joint_pos, `joint_action` itself.
  std::vector<double> ActionTowards(const std::vector<double>& joint_action,
                                    const scenes::Simulation& sim);

 private:
  std::shared_ptr<const scenes::World> world_;
  ControlMode mode_;
  ControllerOptions options_;
  std::unique_ptr<scenes::RobotKinematics> kinematics_;  // the IK's scratch; null in joint modes
};

// Euler XYZ angles (ManiSkill's convention, R = Rx(a) Ry(b) Rz(c)) to a
// rotation matrix and back (b in [-pi/2, pi/2]).
Eigen::Matrix3d EulerXyzToMatrix(const Eigen::Vector3d& angles);
Eigen::Vector3d MatrixToEulerXyz(const Eigen::Matrix3d& R);

}  // namespace wiser::tasks
