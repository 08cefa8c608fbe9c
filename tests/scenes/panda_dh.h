// Forward kinematics of the Franka Emika Panda from Franka's published
// modified (Craig) Denavit-Hartenberg parameters, for tests only.
//
// This is an independent reference for checking what the simulator builds
// from scenes/robots/panda/panda.urdf: it uses nothing from the URDF, only the
// DH table below as Franka documents it ("Robot and interface specifications",
// Denavit-Hartenberg parameters of the Panda). Franka chose its link frames
// so that frame i of this table is the frame of panda_link<i>; the flange is
// panda_link8. All functions are pure and thread-safe; they hold no state.
//
// Modified DH, frame i relative to frame i-1:
//   X_{i-1,i} = RotX(alpha_{i-1}) * TransX(a_{i-1}) * RotZ(theta_i) * TransZ(d_i)
//
//   i       a_{i-1} [m]   d_i [m]   alpha_{i-1} [rad]   theta_i
//   1        0            0.333      0                  q1
//   2        0            0         -pi/2               q2
//   3        0            0.316      pi/2               q3
//   4        0.0825       0          pi/2               q4
//   5       -0.0825       0.384     -pi/2               q5
//   6        0            0          pi/2               q6
//   7        0.088        0          pi/2               q7
//   flange   0            0.107      0                  0
//
// The Franka Hand sits on the flange turned by -pi/4 about the flange z; its
// tool centre point is 0.1034 further along the hand's z.
#pragma once

#include <array>
#include <cstddef>
#include <numbers>

#include <Eigen/Geometry>

namespace wiser::testing {

// One row of the modified-DH table: the parameters that place frame i in
// frame i-1, except the joint angle.
struct PandaDhRow {
  double a_prev_m = 0;        // a_{i-1}, along x_{i-1}
  double d_m = 0;             // d_i, along z_i
  double alpha_prev_rad = 0;  // alpha_{i-1}, about x_{i-1}
};

// Rows for joints 1..7, then the flange (a fixed frame, theta = 0).
inline constexpr std::array<PandaDhRow, 8> kPandaDhTable = {{
    {0.0, 0.333, 0.0},
    {0.0, 0.0, -std::numbers::pi / 2},
    {0.0, 0.316, std::numbers::pi / 2},
    {0.0825, 0.0, std::numbers::pi / 2},
    {-0.0825, 0.384, -std::numbers::pi / 2},
    {0.0, 0.0, std::numbers::pi / 2},
    {0.088, 0.0, std::numbers::pi / 2},
    {0.0, 0.107, 0.0},
}};

inline constexpr double kPandaHandYawRad = -std::numbers::pi / 4;  // hand about flange z
inline constexpr double kPandaTcpOffsetM = 0.1034;                 // TCP along hand z

// X_{i-1,i} for one modified-DH row and joint angle theta_rad.
inline Eigen::Isometry3d PandaDhTransform(const PandaDhRow& row, double theta_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.rotate(Eigen::AngleAxisd(row.alpha_prev_rad, Eigen::Vector3d::UnitX()));
  X.translate(Eigen::Vector3d(row.a_prev_m, 0, 0));
  X.rotate(Eigen::AngleAxisd(theta_rad, Eigen::Vector3d::UnitZ()));
  X.translate(Eigen::Vector3d(0, 0, row.d_m));
  return X;
}

// Poses X_0i of link1..link7 (entries 0..6) and of the flange, link8 (entry
// 7), in the base frame panda_link0, for joint angles q in radians. No limits
// are checked: the formula holds for any angle.
inline std::array<Eigen::Isometry3d, 8> PandaDhLinkFrames(const std::array<double, 7>& q) {
  std::array<Eigen::Isometry3d, 8> frames;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < kPandaDhTable.size(); ++i) {
    const double theta_rad = i < q.size() ? q[i] : 0.0;
    X = X * PandaDhTransform(kPandaDhTable[i], theta_rad);
    frames[i] = X;
  }
  return frames;
}

// Pose of the flange (panda_link8) in the base frame.
inline Eigen::Isometry3d PandaDhFlange(const std::array<double, 7>& q) {
  return PandaDhLinkFrames(q)[7];
}

// Pose of the hand (panda_hand) in the base frame: the flange turned by -pi/4
// about its z.
inline Eigen::Isometry3d PandaDhHand(const std::array<double, 7>& q) {
  return PandaDhFlange(q) * Eigen::AngleAxisd(kPandaHandYawRad, Eigen::Vector3d::UnitZ());
}

// Pose of the tool centre point (panda_hand_tcp) in the base frame: 0.1034
// along the hand's z, between the fingertips.
inline Eigen::Isometry3d PandaDhTcp(const std::array<double, 7>& q) {
  return PandaDhHand(q) * Eigen::Translation3d(0, 0, kPandaTcpOffsetM);
}

}  // namespace wiser::testing
