#include "tasks/grasp_check.h"

#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "tasks/waypoint_planner.h"

namespace wiser::tasks {

using scenes::JointVector;

std::vector<GraspCheckStep> PlanGraspCheck(std::shared_ptr<const scenes::World> world,
                                           const GraspCheckOptions& options) {
  if (options.cube_slot < 0 || options.cube_slot >= scenes::kNumCubes) {
    throw std::invalid_argument("grasp check: cube slot " + std::to_string(options.cube_slot) +
                                " is invalid; valid: 0..3");
  }
  scenes::RobotKinematics kinematics(world);
  const JointVector q_reset = world->robot().reset;
  const Eigen::Matrix3d R_down = TopDownGraspRotation(kinematics, q_reset);
  const Eigen::Vector3d p_cube0 = scenes::CubeRestPosition(options.cube_slot);
  const Eigen::Vector3d up(0, 0, 1), side(0, 1, 0);
  const int hold_steps = static_cast<int>(std::lround(options.hold_s * scenes::kControlHz));
  const Eigen::Vector3d lifted = p_cube0 + options.lift_m * up;
  const Eigen::Vector3d carried = lifted + options.carry_m * side;
  const std::vector<TcpWaypoint> plan = {
      {p_cube0 + 0.05 * up, 1, 25},                           // above
      {p_cube0, 1, 15},                                       // down
      {p_cube0, -1, 6},                                       // close
      {lifted, -1, 20},                                       // lift
      {carried, -1, 30},                                      // carry
      {carried, -1, std::max(hold_steps, 1)},                 // hold
      {p_cube0 + options.carry_m * side, -1, 20},             // lower
      {p_cube0 + options.carry_m * side, 1, 10},              // open
      {p_cube0 + options.carry_m * side + 0.06 * up, 1, 20},  // retreat
  };
  std::vector<GraspCheckStep> steps;
  for (const PlannedStep& planned :
       PlanThroughWaypoints(kinematics, world->joints(), q_reset, R_down, plan)) {
    steps.push_back({static_cast<GraspPhase>(planned.waypoint), planned.action});
  }
  return steps;
}

GraspCheckResult RunGraspCheck(scenes::Simulation& sim, std::shared_ptr<const scenes::World> world,
                               const GraspCheckOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<GraspCheckStep> steps = PlanGraspCheck(world, options);
  sim.Reset();
  const Eigen::Vector3d p_cube0 = sim.CubePoses()[options.cube_slot].translation();
  GraspCheckResult result;
  const std::vector<Eigen::Isometry3d> cubes0 = sim.CubePoses();
  Eigen::Vector3d offset_at_lift = Eigen::Vector3d::Zero();
  double grip_sum = 0, gap_sum = 0;
  int grip_samples = 0;
  for (const GraspCheckStep& step : steps) {
    sim.Step(step.action);
    const int w = static_cast<int>(step.phase);
    const auto cubes = sim.CubePoses();
    const auto robot = sim.Robot();
    for (int c = 0; c < scenes::kNumCubes; ++c) {
      if (c == options.cube_slot) continue;
      result.max_other_motion_m = std::max(
          result.max_other_motion_m, (cubes[c].translation() - cubes0[c].translation()).norm());
    }
    const Eigen::Vector3d offset =
        cubes[options.cube_slot].translation() - robot.X_WTcp.translation();
    if (w == 2) offset_at_lift = offset;  // last value: end of closing
    if (w >= 3 && w <= 6) {
      result.max_slip_m = std::max(result.max_slip_m, (offset - offset_at_lift).norm());
      const auto contacts = sim.Contacts();
      grip_sum += 0.5 * (contacts.finger_cube_normal_N[0][options.cube_slot] +
                         contacts.finger_cube_normal_N[1][options.cube_slot]);
      gap_sum += robot.q[scenes::kFingerSlot] + robot.q[scenes::kFingerSlot + 1];
      ++grip_samples;
    }
    if (w == 5) {
      result.lift_height_m = cubes[options.cube_slot].translation().z() - p_cube0.z();
      result.carried_m = cubes[options.cube_slot].translation().y() - p_cube0.y();
    }
  }
  result.steps = sim.step_count();
  const auto cubes = sim.CubePoses();
  result.final_height_m = cubes[options.cube_slot].translation().z();
  result.final_speed_m_s = sim.CubeVelocities()[options.cube_slot].norm();
  result.final_table_force_N = sim.Contacts().cube_table_normal_N[options.cube_slot];
  result.grip_force_N = grip_samples > 0 ? grip_sum / grip_samples : 0;
  result.finger_gap_m = grip_samples > 0 ? gap_sum / grip_samples : 0;
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::ostringstream failure;
  const double cube_weight = scenes::kCubeDensity * std::pow(scenes::kCubeEdge, 3) * 9.81;
  if (result.lift_height_m < 0.9 * options.lift_m) {
    failure << "cube rose only " << result.lift_height_m << " m (wanted " << options.lift_m << ")";
  } else if (result.carried_m < 0.9 * options.carry_m) {
    failure << "cube carried only " << result.carried_m << " m (wanted " << options.carry_m << ")";
  } else if (result.max_slip_m > options.max_slip_m) {
    failure << "held cube slipped " << result.max_slip_m << " m relative to the hand (limit "
            << options.max_slip_m << ")";
  } else if (result.max_other_motion_m > options.max_other_motion_m) {
    failure << "another cube moved " << result.max_other_motion_m << " m (limit "
            << options.max_other_motion_m << ")";
  } else if (std::abs(result.final_height_m - scenes::kCubeZ) > options.rest_height_tolerance_m ||
             result.final_speed_m_s > 0.01 || result.final_table_force_N < 0.5 * cube_weight) {
    failure << "released cube is not resting on the table (z " << result.final_height_m
            << " m, speed " << result.final_speed_m_s << " m/s, table force "
            << result.final_table_force_N << " N)";
  }
  result.failure = failure.str();
  result.passed = result.failure.empty();
  return result;
}

std::string FormatGraspCheck(const GraspCheckResult& r, const GraspCheckOptions& o) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(4);
  out << "grasp check (cube slot " << o.cube_slot << "): " << (r.passed ? "PASS" : "FAIL") << "\n";
  if (!r.passed) out << "  failure: " << r.failure << "\n";
  out << "  lift            " << r.lift_height_m << " m   (wanted " << o.lift_m << ")\n"
      << "  carry           " << r.carried_m << " m   (wanted " << o.carry_m << ")\n"
      << "  slip while held " << r.max_slip_m * 1000 << " mm  (limit " << o.max_slip_m * 1000
      << ")\n"
      << "  other cubes     " << r.max_other_motion_m * 1000 << " mm  (limit "
      << o.max_other_motion_m * 1000 << ")\n"
      << "  grip force      " << r.grip_force_N << " N per finger, finger gap " << r.finger_gap_m
      << " m\n"
      << "  after release   z " << r.final_height_m << " m, speed " << r.final_speed_m_s
      << " m/s, table force " << r.final_table_force_N << " N\n"
      << "  " << r.steps << " control steps in " << r.wall_s << " s wall\n";
  return out.str();
}

}  // namespace wiser::tasks
