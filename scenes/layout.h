// The WISER table-top layout: fixed facts of the benchmark's world.
//
// Metres and radians, world frame W with z up and the table top at z = 0.
// Values follow the original implementation (see docs/simulation.md).
#pragma once

#include <array>

#include <Eigen/Core>

namespace wiser::scenes {

inline constexpr int kNumCubes = 4;
inline constexpr int kNumPictures = 3;
inline constexpr int kNumArmJoints = 7;
inline constexpr int kNumJoints = 9;   // 7 arm + 2 fingers
inline constexpr int kActionSize = 8;  // 7 arm targets + gripper

inline constexpr double kCubeEdge = 0.04;
inline constexpr double kCubeX = -0.115;
inline constexpr std::array<double, kNumCubes> kCubeY = {-0.225, -0.075, 0.075, 0.225};
inline constexpr double kCubeZ = 0.0201;        // cube centre at rest
inline constexpr double kCubeDensity = 1000.0;  // kg/m^3 -> 0.064 kg per cube

inline constexpr double kPictureSize = 0.18;  // edge of the square picture card
inline constexpr double kPictureX = 0.085;
inline constexpr std::array<double, kNumPictures> kPictureY = {-0.2, 0.0, 0.2};
inline constexpr double kPictureZ = 0.005;
inline constexpr double kGoalZ = 0.0201;  // goal point: cube centre resting on a picture

inline const Eigen::Vector3d kRobotBase{-0.615, 0.0, 0.0};

// Reset ("retract") configuration: 7 arm joints then 2 finger joints.
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr std::array<double, kNumJoints> kResetJoints = {
    0.0, kPi / 8, 0.0, -5 * kPi / 8, 0.0, 3 * kPi / 4, kPi / 4, 0.04, 0.04};

// Main camera.
inline const Eigen::Vector3d kMainCameraEye{0.47, 0.0, 0.2};
inline const Eigen::Vector3d kMainCameraTarget{0.02, 0.0, 0.08};
inline constexpr int kMainCameraWidth = 448;
inline constexpr int kMainCameraHeight = 224;
inline constexpr double kMainCameraFovYDeg = 38.0;
inline constexpr double kWristCameraFovYDeg = 90.0;

// Control.
inline constexpr double kControlHz = 20.0;
inline constexpr double kPhysicsHz = 100.0;
inline constexpr int kEpisodeSteps = 120;
inline constexpr double kJointStiffness = 1e3;
inline constexpr double kJointDamping = 1e2;
inline constexpr double kJointForceLimit = 100.0;
inline constexpr double kFingerTargetClosed = -0.01;  // gripper -1
inline constexpr double kFingerTargetOpen = 0.04;     // gripper +1

inline Eigen::Vector3d CubeRestPosition(int slot) { return {kCubeX, kCubeY[slot], kCubeZ}; }
inline Eigen::Vector3d GoalPoint(int picture_slot) {
  return {kPictureX, kPictureY[picture_slot], kGoalZ};
}

}  // namespace wiser::scenes
