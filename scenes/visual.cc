#include "scenes/visual.h"

#include <cmath>
#include <stdexcept>

namespace wiser::scenes {

double CameraSpec::fy() const {
  return 0.5 * height / std::tan(0.5 * fov_y_deg * 3.14159265358979323846 / 180.0);
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = target - eye;
  if (forward.norm() < 1e-12) throw std::invalid_argument("LookAt: eye equals target");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d right = z.cross(up);
  if (right.norm() < 1e-9) {
    throw std::invalid_argument("LookAt: view direction is parallel to the up vector");
  }
  const Eigen::Vector3d x = right.normalized();
  const Eigen::Vector3d y = z.cross(x);  // image-down
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear().col(0) = x;
  X_WC.linear().col(1) = y;
  X_WC.linear().col(2) = z;
  X_WC.translation() = eye;
  return X_WC;
}

}  // namespace wiser::scenes
