#include "scenes/inverse_kinematics.h"

#include <algorithm>

namespace wiser::scenes {

IkResult SolveTcpPose(RobotKinematics& kinematics, const std::array<JointInfo, kNumJoints>& joints,
                      const Eigen::Isometry3d& X_WTarget, const JointVector& seed,
                      const IkOptions& options) {
  IkResult result;
  result.q = seed;
  using Vector7 = Eigen::Matrix<double, kNumArmJoints, 1>;
  Vector7 q_seed;
  for (int i = 0; i < kNumArmJoints; ++i) q_seed[i] = seed[i];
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
    Eigen::Matrix<double, 6, kNumArmJoints> J = kinematics.TcpJacobian();
    if (options.position_only) J.topRows<3>().setZero();
    const Eigen::Matrix<double, 6, 6> JJt =
        J * J.transpose() +
        options.damping * options.damping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, kNumArmJoints, 6> J_pinv =
        J.transpose() * JJt.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    Vector7 q;
    for (int i = 0; i < kNumArmJoints; ++i) q[i] = result.q[i];
    const Vector7 nullspace = (Vector7::Ones().asDiagonal().toDenseMatrix() - J_pinv * J) *
                              (options.nullspace_gain * (q_seed - q));
    Vector7 dq = J_pinv * error + nullspace;
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options.max_step_rad) dq *= options.max_step_rad / largest;
    for (int i = 0; i < kNumArmJoints; ++i) {
      result.q[i] = std::clamp(q[i] + dq[i], joints[i].lower, joints[i].upper);
    }
  }
  return result;
}

}  // namespace wiser::scenes
