#include "tasks/waypoint_planner.h"

#include <cmath>
#include <stdexcept>

#include "scenes/inverse_kinematics.h"

namespace wiser::tasks {

Eigen::Matrix3d TopDownGraspRotation(scenes::RobotKinematics& kinematics,
                                     const scenes::JointVector& q) {
  kinematics.SetJoints(q);
  const Eigen::Matrix3d R = kinematics.TcpPose().linear();
  const Eigen::Vector3d x = R.col(0).dot(Eigen::Vector3d::UnitY()) >= 0
                                ? Eigen::Vector3d::UnitY()
                                : Eigen::Vector3d(-Eigen::Vector3d::UnitY());
  const Eigen::Vector3d z(0, 0, -1);
  Eigen::Matrix3d R_down;
  R_down.col(0) = x;
  R_down.col(1) = z.cross(x);
  R_down.col(2) = z;
  return R_down;
}

std::vector<PlannedStep> PlanThroughWaypoints(
    scenes::RobotKinematics& kinematics,
    const std::array<scenes::JointInfo, scenes::kNumJoints>& joints,
    const scenes::JointVector& start, const Eigen::Matrix3d& R_WTcp,
    const std::vector<TcpWaypoint>& waypoints) {
  std::vector<PlannedStep> steps;
  scenes::JointVector q_prev = start;
  for (size_t w = 0; w < waypoints.size(); ++w) {
    const TcpWaypoint& wp = waypoints[w];
    if (wp.steps < 1) {
      throw std::invalid_argument("planner: waypoint " + std::to_string(w) + " has " +
                                  std::to_string(wp.steps) + " steps; valid: >= 1");
    }
    Eigen::Isometry3d X_target = Eigen::Isometry3d::Identity();
    X_target.linear() = R_WTcp;
    X_target.translation() = wp.p_WTcp;
    const scenes::IkResult ik = scenes::SolveTcpPose(kinematics, joints, X_target, q_prev);
    if (!ik.converged) {
      throw std::runtime_error("planner: IK did not converge for waypoint " + std::to_string(w) +
                               " (position error " + std::to_string(ik.position_error_m) +
                               " m, rotation error " + std::to_string(ik.rotation_error_rad) +
                               " rad)");
    }
    for (int k = 1; k <= wp.steps; ++k) {
      const double s = 0.5 - 0.5 * std::cos(scenes::kPi * k / wp.steps);
      PlannedStep step;
      step.waypoint = static_cast<int>(w);
      for (int i = 0; i < kinematics.arm_joints(); ++i) {
        step.action.push_back(q_prev[i] + s * (ik.q[i] - q_prev[i]));
      }
      step.action.push_back(wp.gripper);
      steps.push_back(std::move(step));
    }
    q_prev = ik.q;
  }
  return steps;
}

}  // namespace wiser::tasks
