// Joint-space trajectories through TCP waypoints, for scripted motions.
//
// Each waypoint is a TCP position (with a fixed top-down gripper
// orientation), a gripper command and a number of 20 Hz control steps to get
// there. IK (damped least squares on the robot model, warm-started from the
// previous waypoint) gives a joint configuration per waypoint; between them
// the joints follow a smooth cosine profile (zero velocity at every
// waypoint). Used by the privileged expert and the scripted grasp check.
// Pure planning, no physics; not thread-safe (uses the given kinematics).
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "scenes/world.h"

namespace wiser::tasks {

struct TcpWaypoint {
  Eigen::Vector3d p_WTcp;
  double gripper = 1.0;  // +1 open, -1 closed
  int steps = 1;         // control steps to reach it (>= 1)
};

struct PlannedStep {
  int waypoint = 0;            // index of the waypoint this step moves towards
  std::vector<double> action;  // pd_joint_pos: arm targets, then the gripper
};

// Gripper pointing straight down with the fingers closing along world x (so an
// opening finger never sweeps towards the neighbouring cubes, which sit along
// y); of the two such headings, the one nearer the TCP heading at `q`.
Eigen::Matrix3d TopDownGraspRotation(scenes::RobotKinematics& kinematics,
                                     const scenes::JointVector& q);

// Plans from `start` through `waypoints` with TCP orientation R_WTcp.
// Throws std::runtime_error naming the waypoint if IK does not converge and
// std::invalid_argument for a waypoint with steps < 1.
std::vector<PlannedStep> PlanThroughWaypoints(
    scenes::RobotKinematics& kinematics,
    const std::array<scenes::JointInfo, scenes::kNumJoints>& joints,
    const scenes::JointVector& start, const Eigen::Matrix3d& R_WTcp,
    const std::vector<TcpWaypoint>& waypoints);

}  // namespace wiser::tasks
