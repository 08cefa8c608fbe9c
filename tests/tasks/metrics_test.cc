#include "tasks/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace wiser::tasks {
namespace {

constexpr int kCube = 2;
constexpr int kPicture = 1;

// A state with the target cube held firmly on the goal and the arm still.
MetricInput HeldOnGoal() {
  MetricInput in;
  for (auto& finger : in.contacts.finger_cube_force_W) {
    for (auto& f : finger) f.setZero();
  }
  in.contacts.finger_closing_W[0] = Eigen::Vector3d(1, 0, 0);
  in.contacts.finger_closing_W[1] = Eigen::Vector3d(-1, 0, 0);
  for (int f = 0; f < 2; ++f) {
    in.contacts.finger_cube_normal_N[f][kCube] = 19.0;
    in.contacts.finger_cube_force_W[f][kCube] = 19.0 * in.contacts.finger_closing_W[f];
  }
  for (int c = 0; c < scenes::kNumCubes; ++c) in.p_WCubes[c] = scenes::CubeRestPosition(c);
  in.p_WCubes[kCube] = scenes::GoalPoint(kPicture);
  in.p_WTcp = scenes::GoalPoint(kPicture);
  return in;
}

TEST(Metrics, HeldOnGoalIsGraspReachAndSuccess) {
  const StepMetrics m = ComputeStepMetrics(HeldOnGoal(), kCube, kPicture);
  EXPECT_TRUE(m.grasp);
  EXPECT_TRUE(m.reach);
  EXPECT_TRUE(m.success);
  EXPECT_EQ(m.held_cube, kCube);
}

TEST(Metrics, GraspForceThreshold) {
  MetricInput in = HeldOnGoal();
  in.contacts.finger_cube_normal_N[1][kCube] = 0.501;
  EXPECT_TRUE(ComputeStepMetrics(in, kCube, kPicture).grasp);
  in.contacts.finger_cube_normal_N[1][kCube] = 0.499;
  EXPECT_FALSE(ComputeStepMetrics(in, kCube, kPicture).grasp);
}

TEST(Metrics, GraspNeedsBothFingersOnTheTargetCube) {
  MetricInput in = HeldOnGoal();
  in.contacts.finger_cube_normal_N[0][kCube] = 0;
  EXPECT_FALSE(ComputeStepMetrics(in, kCube, kPicture).grasp);
  // Holding another cube is not a grasp of the target, but is reported.
  MetricInput other = HeldOnGoal();
  for (int f = 0; f < 2; ++f) {
    other.contacts.finger_cube_normal_N[f][0] = other.contacts.finger_cube_normal_N[f][kCube];
    other.contacts.finger_cube_force_W[f][0] = other.contacts.finger_cube_force_W[f][kCube];
    other.contacts.finger_cube_normal_N[f][kCube] = 0;
    other.contacts.finger_cube_force_W[f][kCube].setZero();
  }
  const StepMetrics m = ComputeStepMetrics(other, kCube, kPicture);
  EXPECT_FALSE(m.grasp);
  EXPECT_EQ(m.held_cube, 0);
}

TEST(Metrics, GraspDirectionWithin85Degrees) {
  MetricInput in = HeldOnGoal();
  const auto tilt = [&](double deg) {
    const double a = deg * scenes::kPi / 180.0;
    in.contacts.finger_cube_force_W[0][kCube] = 19.0 * Eigen::Vector3d(std::cos(a), 0, std::sin(a));
    return ComputeStepMetrics(in, kCube, kPicture).grasp;
  };
  EXPECT_TRUE(tilt(84.9));
  EXPECT_FALSE(tilt(85.1));
  EXPECT_FALSE(tilt(180.0));  // pulling, not pressing
}

TEST(Metrics, ReachThresholdIs5cm3d) {
  MetricInput in = HeldOnGoal();
  in.p_WTcp = scenes::GoalPoint(kPicture) + Eigen::Vector3d(0.03, 0.0, 0.0399);  // 0.04990 m
  EXPECT_TRUE(ComputeStepMetrics(in, kCube, kPicture).reach);
  in.p_WTcp = scenes::GoalPoint(kPicture) + Eigen::Vector3d(0.03, 0.0, 0.0401);  // 0.05008 m
  EXPECT_FALSE(ComputeStepMetrics(in, kCube, kPicture).reach);
}

TEST(Metrics, SuccessNeedsCubeWithin25mmAndArmStatic) {
  MetricInput in = HeldOnGoal();
  in.p_WCubes[kCube] = scenes::GoalPoint(kPicture) + Eigen::Vector3d(0, 0.0249, 0);
  EXPECT_TRUE(ComputeStepMetrics(in, kCube, kPicture).success);
  in.p_WCubes[kCube] = scenes::GoalPoint(kPicture) + Eigen::Vector3d(0, 0.0251, 0);
  EXPECT_FALSE(ComputeStepMetrics(in, kCube, kPicture).success);
  in = HeldOnGoal();
  in.arm_speeds[4] = -0.199;
  EXPECT_TRUE(ComputeStepMetrics(in, kCube, kPicture).success);
  in.arm_speeds[4] = -0.201;
  EXPECT_FALSE(ComputeStepMetrics(in, kCube, kPicture).success);
  // A different cube on the goal is not success.
  in = HeldOnGoal();
  in.p_WCubes[kCube] = scenes::CubeRestPosition(kCube);
  in.p_WCubes[0] = scenes::GoalPoint(kPicture);
  EXPECT_FALSE(ComputeStepMetrics(in, kCube, kPicture).success);
}

TEST(Metrics, EpisodeUsesTheFinalStepAndRecordsSuccessOnce) {
  EpisodeMetricsAccumulator acc(kCube, kPicture);
  MetricInput away = HeldOnGoal();
  away.p_WCubes[kCube] = scenes::CubeRestPosition(kCube);
  away.p_WTcp = scenes::CubeRestPosition(kCube);
  for (int f = 0; f < 2; ++f) away.contacts.finger_cube_normal_N[f][kCube] = 0;
  acc.Add(away);
  acc.Add(HeldOnGoal());  // step 2: grasped, on goal
  acc.Add(away);          // step 3: dropped back
  const EpisodeMetrics& m = acc.result();
  EXPECT_EQ(m.steps, 3);
  EXPECT_FALSE(m.success);
  EXPECT_FALSE(m.grasp);
  EXPECT_TRUE(m.success_once);
  EXPECT_EQ(m.first_grasp_step, 2);
  EXPECT_EQ(m.held_cube_end, -1);
  EXPECT_EQ(m.cube_nearest_picture, NearestPicture(scenes::CubeRestPosition(kCube)));
  EXPECT_EQ(m.per_step.size(), 3u);
}

TEST(Metrics, NearestPicture) {
  EXPECT_EQ(NearestPicture(Eigen::Vector3d(0.0, -0.3, 0.1)), 0);
  EXPECT_EQ(NearestPicture(Eigen::Vector3d(0.5, 0.05, 0.0)), 1);
  EXPECT_EQ(NearestPicture(Eigen::Vector3d(-0.1, 0.11, 0.0)), 2);
}

}  // namespace
}  // namespace wiser::tasks
