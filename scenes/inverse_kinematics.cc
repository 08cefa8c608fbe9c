#include "scenes/inverse_kinematics.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace wiser::scenes {
namespace {

// The solver for a robot with N arm joints. Fixed-size Eigen types per N keep
// every robot's arithmetic what it was for the 7-joint Panda alone.
template <int N>
IkResult Solve(RobotKinematics& kinematics, const std::array<JointInfo, kNumJoints>& joints,
               const Eigen::Isometry3d& X_WTarget, const JointVector& seed,
               const IkOptions& options) {
  IkResult result;
  result.q = seed;
  using VectorN = Eigen::Matrix<double, N, 1>;
  VectorN q_seed;
  for (int i = 0; i < N; ++i) q_seed[i] = seed[i];
  for (int it = 0; it <= options.max_iterations; ++it) {
    kinematics.SetJoints(result.q);
    const Eigen::Isometry3d X_WTcp = kinematics.TcpPose();
    Eigen::Matrix<double, 6, 1> error;
    const Eigen::AngleAxisd rotation_error(X_WTarget.linear() * X_WTcp.linear().transpose());
    error.head<3>() = options.position_only
                          ? Eigen::Vector3d::Zero()
                          : Eigen::Vector3d(rotation_error.axis() * rotation_error.angle());
    error.tail<3>() = X_WTarget.translation() - X_WTcp.translation();
    result.position_error_m = error.tail<3>().norm();
    result.rotation_error_rad = options.position_only ? 0.0 : std::abs(rotation_error.angle());
    result.iterations = it;
    if (result.position_error_m <= options.position_tolerance_m &&
        result.rotation_error_rad <= options.rotation_tolerance_rad) {
      result.converged = true;
      return result;
    }
    if (it == options.max_iterations) break;
    Eigen::Matrix<double, 6, N> J = kinematics.TcpJacobian().template leftCols<N>();
    if (options.position_only) J.template topRows<3>().setZero();
    const Eigen::Matrix<double, 6, 6> JJt =
        J * J.transpose() +
        options.damping * options.damping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, N, 6> J_pinv =
        J.transpose() * JJt.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    VectorN q;
    for (int i = 0; i < N; ++i) q[i] = result.q[i];
    const VectorN nullspace = (VectorN::Ones().asDiagonal().toDenseMatrix() - J_pinv * J) *
                              (options.nullspace_gain * (q_seed - q));
    VectorN dq = J_pinv * error + nullspace;
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options.max_step_rad) dq *= options.max_step_rad / largest;
    for (int i = 0; i < N; ++i) {
      result.q[i] = std::clamp(q[i] + dq[i], joints[i].lower, joints[i].upper);
    }
  }
  return result;
}

}  // namespace

IkResult SolveTcpPose(RobotKinematics& kinematics, const std::array<JointInfo, kNumJoints>& joints,
                      const Eigen::Isometry3d& X_WTarget, const JointVector& seed,
                      const IkOptions& options) {
  switch (kinematics.arm_joints()) {
    case 7:
      return Solve<7>(kinematics, joints, X_WTarget, seed, options);
    case 6:
      return Solve<6>(kinematics, joints, X_WTarget, seed, options);
    default:
      throw std::invalid_argument("ik: robots with " + std::to_string(kinematics.arm_joints()) +
                                  " arm joints are not supported; valid: 6 or 7");
  }
}

}  // namespace wiser::scenes
