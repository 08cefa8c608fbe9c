#include "tasks/control_modes.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/text.h"

namespace wiser::tasks {
namespace {

// ManiSkill 3's Panda defaults (mani_skill/agents/robots/panda/panda.py).
constexpr double kJointDeltaRad = 0.1;  // pd_joint_delta_pos: lower -0.1, upper 0.1
constexpr double kEeDeltaM = 0.1;       // pd_ee_delta_pose: pos_lower -0.1, pos_upper 0.1
constexpr double kEeDeltaRad = 0.1;     // pd_ee_delta_pose: rot bound 0.1
// LIBERO's OSC_POSE (robosuite controller config): output_max.
constexpr double kOscDeltaM = 0.05;
constexpr double kOscDeltaRad = 0.5;
// pd_ee_pose: absolute targets, bounded to a box around the base (the Panda
// reaches 0.855 m) and to Euler angles within +-pi.
constexpr double kEePoseBoxM = 1.0;

bool IsEndEffectorMode(ControlMode mode) {
  return mode == ControlMode::kPdEeDeltaPose || mode == ControlMode::kPdEePose ||
         mode == ControlMode::kOscPose;
}

std::string NumberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double Clip(double v, double low, double high, int entry, std::vector<int>* clipped) {
  if (v < low || v > high) {
    clipped->push_back(entry);
    return std::clamp(v, low, high);
  }
  return v;
}

}  // namespace

const char* ControlModeName(ControlMode mode) {
  switch (mode) {
    case ControlMode::kPdJointPos:
      return "pd_joint_pos";
    case ControlMode::kPdJointDeltaPos:
      return "pd_joint_delta_pos";
    case ControlMode::kPdEeDeltaPose:
      return "pd_ee_delta_pose";
    case ControlMode::kPdEePose:
      return "pd_ee_pose";
    case ControlMode::kOscPose:
      return "osc_pose";
  }
  return "unknown";
}

const std::vector<ControlMode>& AllControlModes() {
  static const std::vector<ControlMode> modes = {
      ControlMode::kPdJointPos, ControlMode::kPdJointDeltaPos, ControlMode::kPdEeDeltaPose,
      ControlMode::kPdEePose, ControlMode::kOscPose};
  return modes;
}

std::string ControlModeNames() {
  std::vector<std::string> names;
  for (const ControlMode m : AllControlModes()) names.push_back(ControlModeName(m));
  return common::Join(names);
}

ControlMode ParseControlMode(const std::string& name) {
  for (const ControlMode m : AllControlModes()) {
    if (name == ControlModeName(m)) return m;
  }
  if (name == "OSC_POSE") return ControlMode::kOscPose;
  throw std::invalid_argument("control mode '" + name +
                              "' is not valid; valid: " + ControlModeNames() + " (or OSC_POSE)");
}

int ActionSize(ControlMode mode, const scenes::RobotSpec& robot) {
  return IsEndEffectorMode(mode) ? 7 : robot.action_size();
}

int ActionSize(ControlMode mode) { return ActionSize(mode, scenes::PandaRobot()); }

std::vector<std::array<double, 2>> ActionBounds(ControlMode mode, const scenes::World& world) {
  std::vector<std::array<double, 2>> bounds(static_cast<size_t>(ActionSize(mode, world.robot())),
                                            std::array<double, 2>{-1.0, 1.0});
  if (mode == ControlMode::kPdJointPos) {
    for (int i = 0; i < world.robot().arm_joints; ++i) {
      bounds[i] = scenes::ActionEntryRange(world, i);
    }
  } else if (mode == ControlMode::kPdEePose) {
    for (int i = 0; i < 3; ++i) bounds[i] = {-kEePoseBoxM, kEePoseBoxM};
    for (int i = 3; i < 6; ++i) bounds[i] = {-scenes::kPi, scenes::kPi};
  }
  return bounds;
}

std::string ActionEntryName(ControlMode mode, const scenes::World& world, int entry) {
  const int size = ActionSize(mode, world.robot());
  if (entry < 0 || entry >= size) {
    throw std::out_of_range("control mode " + std::string(ControlModeName(mode)) + ": entry " +
                            std::to_string(entry) + " is not valid; valid: 0.." +
                            std::to_string(size - 1));
  }
  if (entry == size - 1) return "gripper";
  if (!IsEndEffectorMode(mode)) {
    return "joint " + std::to_string(entry + 1) + " (" +
           world.joints()[static_cast<size_t>(entry)].name + ")";
  }
  static const char* const kDelta[] = {"dx", "dy", "dz", "rot_x", "rot_y", "rot_z"};
  static const char* const kPose[] = {"x", "y", "z", "euler_x", "euler_y", "euler_z"};
  return mode == ControlMode::kPdEePose ? kPose[entry] : kDelta[entry];
}

Eigen::Matrix3d EulerXyzToMatrix(const Eigen::Vector3d& a) {
  return (Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Vector3d MatrixToEulerXyz(const Eigen::Matrix3d& R) {
  // R = Rx(a) Ry(b) Rz(c): R02 = sin b, R12 = -sin a cos b, R22 = cos a cos b,
  // R01 = -cos b sin c, R00 = cos b cos c.
  const double b = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  return {std::atan2(-R(1, 2), R(2, 2)), b, std::atan2(-R(0, 1), R(0, 0))};
}

ActionController::ActionController(std::shared_ptr<const scenes::World> world, ControlMode mode,
                                   ControllerOptions options)
    : world_(std::move(world)), mode_(mode), options_(options) {
  if (mode_ != ControlMode::kPdJointPos) {
    kinematics_ = std::make_unique<scenes::RobotKinematics>(world_);
  }
}

ActionController::~ActionController() = default;

ConvertedAction ActionController::Convert(const std::vector<double>& action,
                                          const scenes::Simulation& sim) {
  ConvertedAction out;
  if (mode_ == ControlMode::kPdJointPos) {
    out.joint_action = action;
    if (action.size() == static_cast<size_t>(world_->robot().action_size())) {
      out.clipped = scenes::ClampedActionEntries(*world_, action);
    }
    return out;
  }
  const int n = ActionSize(mode_, world_->robot());
  if (static_cast<int>(action.size()) != n) {
    std::string entries;
    for (int i = 0; i < n; ++i) entries += (i ? ", " : "") + ActionEntryName(mode_, *world_, i);
    throw std::invalid_argument("control mode " + std::string(ControlModeName(mode_)) +
                                ": action has " + std::to_string(action.size()) +
                                " numbers; valid: " + std::to_string(n) + " (" + entries + ")");
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(action[i])) {
      throw std::invalid_argument("control mode " + std::string(ControlModeName(mode_)) +
                                  ": action entry " + std::to_string(i) + " (" +
                                  ActionEntryName(mode_, *world_, i) + ") is " +
                                  NumberText(action[i]) + "; valid: finite numbers");
    }
  }
  const std::vector<std::array<double, 2>> bounds = ActionBounds(mode_, *world_);
  std::vector<int>& clipped = out.clipped;
  const scenes::JointVector q = sim.Robot().q;
  const int arm = world_->robot().arm_joints;
  out.joint_action.assign(static_cast<size_t>(world_->robot().action_size()), 0.0);
  double gripper = Clip(action[n - 1], -1, 1, n - 1, &clipped);
  if (mode_ == ControlMode::kPdJointDeltaPos) {
    scenes::JointVector target = q;
    for (int i = 0; i < arm; ++i) {
      target[i] = q[i] + kJointDeltaRad * Clip(action[i], -1, 1, i, &clipped);
    }
    std::sort(clipped.begin(), clipped.end());
    target = world_->ClampToLimits(target);
    for (int i = 0; i < arm; ++i) out.joint_action[i] = target[i];
    out.joint_action[arm] = gripper;
    return out;
  }

  kinematics_->SetJoints(q);
  const Eigen::Isometry3d X_WTcp = kinematics_->TcpPose();
  Eigen::Isometry3d X_WTarget = Eigen::Isometry3d::Identity();
  if (mode_ == ControlMode::kPdEeDeltaPose) {
    Eigen::Vector3d dp, rot;
    for (int i = 0; i < 3; ++i) dp[i] = kEeDeltaM * Clip(action[i], -1, 1, i, &clipped);
    rot = Eigen::Vector3d(action[3], action[4], action[5]);
    const double norm = rot.norm();
    if (norm > 1) {  // ManiSkill clips the rotation by its norm
      rot /= norm;
      for (int i = 3; i < 6; ++i) clipped.push_back(i);
    }
    X_WTarget.linear() = EulerXyzToMatrix(kEeDeltaRad * rot) * X_WTcp.linear();
    X_WTarget.translation() = X_WTcp.translation() + dp;
  } else if (mode_ == ControlMode::kOscPose) {
    Eigen::Vector3d dp, rot;
    for (int i = 0; i < 3; ++i) dp[i] = kOscDeltaM * Clip(action[i], -1, 1, i, &clipped);
    for (int i = 0; i < 3; ++i) rot[i] = kOscDeltaRad * Clip(action[3 + i], -1, 1, 3 + i, &clipped);
    const double angle = rot.norm();
    const Eigen::Matrix3d R_delta = angle > 0
                                        ? Eigen::AngleAxisd(angle, rot / angle).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
    X_WTarget.linear() = R_delta * X_WTcp.linear();
    X_WTarget.translation() = X_WTcp.translation() + dp;
  } else {               // kPdEePose
    Eigen::Vector3d p_B, angles;
    for (int i = 0; i < 3; ++i) p_B[i] = Clip(action[i], bounds[i][0], bounds[i][1], i, &clipped);
    for (int i = 0; i < 3; ++i) {
      angles[i] = Clip(action[3 + i], bounds[3 + i][0], bounds[3 + i][1], 3 + i, &clipped);
    }
    X_WTarget.linear() = EulerXyzToMatrix(angles);
    // The base frame B is W translated to the robot's base (mounted unrotated).
    X_WTarget.translation() = p_B + world_->robot().p_WBase;
  }
  std::sort(clipped.begin(), clipped.end());
  const scenes::IkResult ik =
      scenes::SolveTcpPose(*kinematics_, world_->joints(), X_WTarget, q, options_.ik);
  const scenes::JointVector held = sim.Targets();
  out.ik_failed = !ik.converged;
  for (int i = 0; i < arm; ++i) out.joint_action[i] = ik.converged ? ik.q[i] : held[i];
  out.joint_action[arm] = gripper;
  return out;
}

std::vector<double> ActionController::ToJointAction(const std::vector<double>& action,
                                                    const scenes::Simulation& sim,
                                                    std::vector<int>* clipped) {
  ConvertedAction converted = Convert(action, sim);
  if (clipped) *clipped = std::move(converted.clipped);
  return std::move(converted.joint_action);
}

std::vector<double> ActionController::ActionTowards(const std::vector<double>& joint_action,
                                                    const scenes::Simulation& sim) {
  const int arm = world_->robot().arm_joints;
  if (joint_action.size() != static_cast<size_t>(world_->robot().action_size())) {
    throw std::invalid_argument(
        "control mode: ActionTowards needs a " + std::to_string(world_->robot().action_size()) +
        "-number joint action, got " + std::to_string(joint_action.size()) + " numbers");
  }
  if (mode_ == ControlMode::kPdJointPos) return joint_action;
  const int n = ActionSize(mode_, world_->robot());
  std::vector<double> out(static_cast<size_t>(n), 0.0);
  const double gripper = std::clamp(joint_action[arm], -1.0, 1.0);
  out[n - 1] = gripper;
  const scenes::JointVector q = sim.Robot().q;
  if (mode_ == ControlMode::kPdJointDeltaPos) {
    for (int i = 0; i < arm; ++i) {
      out[i] = std::clamp((joint_action[i] - q[i]) / kJointDeltaRad, -1.0, 1.0);
    }
    return out;
  }
  kinematics_->SetJoints(q);
  const Eigen::Isometry3d X_WTcp = kinematics_->TcpPose();
  scenes::JointVector q_goal = q;
  for (int i = 0; i < arm; ++i) q_goal[i] = joint_action[i];
  kinematics_->SetJoints(q_goal);
  const Eigen::Isometry3d X_WGoal = kinematics_->TcpPose();
  const Eigen::Vector3d dp = X_WGoal.translation() - X_WTcp.translation();
  const Eigen::Matrix3d R_delta = X_WGoal.linear() * X_WTcp.linear().transpose();
  if (mode_ == ControlMode::kPdEeDeltaPose) {
    for (int i = 0; i < 3; ++i) out[i] = std::clamp(dp[i] / kEeDeltaM, -1.0, 1.0);
    Eigen::Vector3d rot = MatrixToEulerXyz(R_delta) / kEeDeltaRad;
    if (rot.norm() > 1) rot /= rot.norm();
    for (int i = 0; i < 3; ++i) out[3 + i] = rot[i];
  } else if (mode_ == ControlMode::kOscPose) {
    for (int i = 0; i < 3; ++i) out[i] = std::clamp(dp[i] / kOscDeltaM, -1.0, 1.0);
    const Eigen::AngleAxisd aa(R_delta);
    const Eigen::Vector3d rot = aa.axis() * aa.angle() / kOscDeltaRad;
    for (int i = 0; i < 3; ++i) out[3 + i] = std::clamp(rot[i], -1.0, 1.0);
  } else {  // kPdEePose
    const Eigen::Vector3d p_B = X_WGoal.translation() - world_->robot().p_WBase;
    const Eigen::Vector3d angles = MatrixToEulerXyz(X_WGoal.linear());
    for (int i = 0; i < 3; ++i) out[i] = std::clamp(p_B[i], -kEePoseBoxM, kEePoseBoxM);
    for (int i = 0; i < 3; ++i) out[3 + i] = angles[i];
  }
  return out;
}

}  // namespace wiser::tasks
