// WISER metrics: grasp, reach, success, computed at every control step.
//
// Pure functions of a MetricInput (what the simulator reports at one step),
// so unit tests can build states on either side of each threshold. Tables use
// the values at the final (120th) step, as the original benchmark does;
// success_once records success at any step. EpisodeMetrics accumulates one
// episode; value type, not thread-safe.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "scenes/simulation.h"

namespace wiser::tasks {

struct MetricThresholds {
  // Grasp: each finger presses the target cube with at least this normal
  // force (N) — the original simulator's min_force — and its net force on the
  // cube lies within `grasp_max_angle_deg` of the finger's closing direction.
  double grasp_min_force_N = 0.5;
  double grasp_max_angle_deg = 85.0;
  double reach_m = 0.05;            // TCP within this of the goal point (3-D)
  double success_m = 0.025;         // target cube centre within this of the goal (3-D)
  double static_joint_speed = 0.2;  // rad/s, max |arm joint velocity| for success
};

// What one step's metrics need; MetricInputFrom(sim) fills it.
struct MetricInput {
  scenes::ContactReport contacts;
  Eigen::Vector3d p_WTcp = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, scenes::kNumCubes> p_WCubes{};
  std::array<double, scenes::kNumArmJoints> arm_speeds{};  // rad/s
};
MetricInput MetricInputFrom(const scenes::Simulation& sim);

struct StepMetrics {
  bool grasp = false;
  bool reach = false;
  bool success = false;
  int held_cube = -1;  // cube gripped by both fingers, or -1
  double tcp_to_goal_m = 0;
  double cube_to_goal_m = 0;
  double max_arm_speed = 0;  // rad/s
};

// True if both fingers hold cube `cube` by the grasp criterion above.
bool IsGrasping(const scenes::ContactReport& contacts, int cube, const MetricThresholds& t);

StepMetrics ComputeStepMetrics(const MetricInput& input, int target_cube, int goal_picture,
                               const MetricThresholds& thresholds = {});

// Index of the picture slot whose centre is nearest to `p_W` in the table
// plane.
int NearestPicture(const Eigen::Vector3d& p_W);

struct EpisodeMetrics {
  // Values at the final step.
  bool grasp = false;
  bool reach = false;
  bool success = false;
  bool success_once = false;
  // Diagnostics.
  int first_grasp_step = -1;      // 1-based control step of the first grasp of the target, or -1
  int held_cube_end = -1;         // cube held at the end, or -1
  int cube_nearest_picture = -1;  // picture slot nearest the target cube at the end
  int tcp_nearest_picture = -1;   // picture slot nearest the TCP at the end
  double cube_to_goal_m = 0;
  double tcp_to_goal_m = 0;
  int steps = 0;
  std::vector<StepMetrics> per_step;
};

class EpisodeMetricsAccumulator {
 public:
  EpisodeMetricsAccumulator(int target_cube, int goal_picture, MetricThresholds thresholds = {});
  // Adds the metrics of the step just taken (steps are numbered from 1).
  void Add(const MetricInput& input);
  const EpisodeMetrics& result() const { return result_; }

 private:
  int target_cube_;
  int goal_picture_;
  MetricThresholds thresholds_;
  EpisodeMetrics result_;
};

}  // namespace wiser::tasks
