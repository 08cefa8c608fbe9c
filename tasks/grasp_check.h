// The scripted grasp check: a physics acceptance test of the world.
//
// Drives the arm with joint targets from IK (no expert planner involved)
// through: above the cube in `cube_slot`, down, close, lift 8 cm, carry 20 cm
// sideways, hold 3 s, lower, open, settle. It measures what a credible grasp
// needs: the held cube follows the hand, the other cubes stay put, the
// released cube rests on the table. Owns nothing beyond the run; not
// thread-safe (runs on the Simulation it is given).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "scenes/simulation.h"

namespace wiser::tasks {

struct GraspCheckOptions {
  int cube_slot = 1;
  double lift_m = 0.08;
  double carry_m = 0.20;  // along world +y
  double hold_s = 3.0;
  // Pass thresholds.
  double max_slip_m = 0.005;  // held cube vs hand
  double max_other_motion_m = 0.001;
  double rest_height_tolerance_m = 0.002;
};

struct GraspCheckResult {
  bool passed = false;
  std::string failure;  // empty when passed; otherwise which check failed and by how much
  int steps = 0;
  double max_slip_m = 0;          // max |(p_cube - p_tcp) - offset at lift start| while held
  double lift_height_m = 0;       // cube centre rise at the end of the hold
  double carried_m = 0;           // cube displacement along +y at the end of the hold
  double max_other_motion_m = 0;  // largest displacement of any other cube
  double final_height_m = 0;      // cube centre z after release
  double final_speed_m_s = 0;
  double final_table_force_N = 0;
  double grip_force_N = 0;  // mean finger normal force while held
  double finger_gap_m = 0;  // finger joint sum while held
  double wall_s = 0;
};

enum class GraspPhase { kAbove, kDown, kClose, kLift, kCarry, kHold, kLower, kOpen, kRetreat };

struct GraspCheckStep {
  GraspPhase phase = GraspPhase::kAbove;
  std::vector<double> action;  // pd_joint_pos (the robot's action_size() numbers)
};

// The check's action sequence, from IK at the waypoints and smooth joint-space
// interpolation between them (no physics). Throws std::invalid_argument for a
// bad cube slot and std::runtime_error if IK fails.
std::vector<GraspCheckStep> PlanGraspCheck(std::shared_ptr<const scenes::World> world,
                                           const GraspCheckOptions& options = {});

// Runs the check on `sim` (Reset is called first). Throws only for harness
// errors (e.g. IK failure), never for a failed check.
GraspCheckResult RunGraspCheck(scenes::Simulation& sim, std::shared_ptr<const scenes::World> world,
                               const GraspCheckOptions& options = {});

// A human-readable multi-line summary.
std::string FormatGraspCheck(const GraspCheckResult& result, const GraspCheckOptions& options);

}  // namespace wiser::tasks
