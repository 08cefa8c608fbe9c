// Damped-least-squares inverse kinematics of the TCP on the robot model.
//
// Pure function of the kinematics scratch object it is given (no physics):
// iterates q <- q + J^T (J J^T + lambda^2 I)^-1 e on the robot's arm joints (6x7
// for the Panda, 6x6 for the xArm6), with a
// small null-space pull towards the seed and joint limits enforced, until the
// TCP pose error is within tolerance. Finger joints are carried through
// unchanged.
#pragma once

#include <Eigen/Geometry>

#include "scenes/world.h"

namespace wiser::scenes {

struct IkOptions {
  int max_iterations = 200;
  double damping = 0.01;  // lambda
  double position_tolerance_m = 1e-4;
  double rotation_tolerance_rad = 1e-3;
  double max_step_rad = 0.2;     // per iteration, per joint
  double nullspace_gain = 0.05;  // pull towards the seed
  bool position_only = false;    // ignore orientation
};

struct IkResult {
  JointVector q{};
  bool converged = false;
  double position_error_m = 0;
  double rotation_error_rad = 0;
  int iterations = 0;
};

// Solves for the TCP frame reaching X_WTarget, starting from `seed`. Throws
// std::invalid_argument for a robot with other than 6 or 7 arm joints.
IkResult SolveTcpPose(RobotKinematics& kinematics, const std::array<JointInfo, kNumJoints>& joints,
                      const Eigen::Isometry3d& X_WTarget, const JointVector& seed,
                      const IkOptions& options = {});

}  // namespace wiser::scenes
