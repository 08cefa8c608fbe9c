#include "tasks/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wiser::tasks {

MetricInput MetricInputFrom(const scenes::Simulation& sim) {
  MetricInput input;
  input.contacts = sim.Contacts();
  const scenes::RobotObservation robot = sim.Robot();
  input.p_WTcp = robot.X_WTcp.translation();
  const auto cubes = sim.CubePoses();
  for (int c = 0; c < scenes::kNumCubes; ++c) input.p_WCubes[c] = cubes[c].translation();
  for (int i = 0; i < scenes::kNumArmJoints; ++i) input.arm_speeds[i] = robot.qd[i];
  return input;
}

bool IsGrasping(const scenes::ContactReport& contacts, int cube, const MetricThresholds& t) {
  const double cos_max = std::cos(t.grasp_max_angle_deg * scenes::kPi / 180.0);
  for (int f = 0; f < 2; ++f) {
    if (contacts.finger_cube_normal_N[f][cube] < t.grasp_min_force_N) return false;
    const Eigen::Vector3d& force = contacts.finger_cube_force_W[f][cube];
    const double norm = force.norm();
    if (norm <= 0) return false;
    if (force.dot(contacts.finger_closing_W[f]) < cos_max * norm) return false;
  }
  return true;
}

StepMetrics ComputeStepMetrics(const MetricInput& input, int target_cube, int goal_picture,
                               const MetricThresholds& t) {
  StepMetrics m;
  const Eigen::Vector3d goal = scenes::GoalPoint(goal_picture);
  for (int c = 0; c < scenes::kNumCubes; ++c) {
    if (IsGrasping(input.contacts, c, t)) {
      m.held_cube = c;
      break;
    }
  }
  m.grasp = IsGrasping(input.contacts, target_cube, t);
  m.tcp_to_goal_m = (input.p_WTcp - goal).norm();
  m.cube_to_goal_m = (input.p_WCubes[target_cube] - goal).norm();
  for (double speed : input.arm_speeds)
    m.max_arm_speed = std::max(m.max_arm_speed, std::abs(speed));
  m.reach = m.tcp_to_goal_m <= t.reach_m;
  m.success = m.cube_to_goal_m <= t.success_m && m.max_arm_speed <= t.static_joint_speed;
  return m;
}

int NearestPicture(const Eigen::Vector3d& p_W) {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int p = 0; p < scenes::kNumPictures; ++p) {
    const double d = (p_W.head<2>() - scenes::GoalPoint(p).head<2>()).norm();
    if (d < best_d) {
      best_d = d;
      best = p;
    }
  }
  return best;
}

EpisodeMetricsAccumulator::EpisodeMetricsAccumulator(int target_cube, int goal_picture,
                                                     MetricThresholds thresholds)
    : target_cube_(target_cube), goal_picture_(goal_picture), thresholds_(thresholds) {}

void EpisodeMetricsAccumulator::Add(const MetricInput& input) {
  const StepMetrics m = ComputeStepMetrics(input, target_cube_, goal_picture_, thresholds_);
  ++result_.steps;
  result_.per_step.push_back(m);
  result_.grasp = m.grasp;
  result_.reach = m.reach;
  result_.success = m.success;
  result_.success_once = result_.success_once || m.success;
  if (m.grasp && result_.first_grasp_step < 0) result_.first_grasp_step = result_.steps;
  result_.held_cube_end = m.held_cube;
  result_.cube_nearest_picture = NearestPicture(input.p_WCubes[target_cube_]);
  result_.tcp_nearest_picture = NearestPicture(input.p_WTcp);
  result_.cube_to_goal_m = m.cube_to_goal_m;
  result_.tcp_to_goal_m = m.tcp_to_goal_m;
}

}  // namespace wiser::tasks
