// One episode of physics over an immutable World: state, integrator, control.
//
// Simulation owns everything an episode changes (Simbody State, integrator,
// contact anchors, control targets). Reset() starts an episode; Step() applies
// one pd_joint_pos action and advances one control period (1/20 s). Same
// World, same Reset arguments and same actions give bitwise-identical states.
// Not thread-safe; use one Simulation per thread.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scenes/world.h"

namespace wiser::scenes {

struct RobotObservation {
  JointVector q{};   // arm (rad), unused zeros, 2 fingers (m): scenes/robot.h
  JointVector qd{};  // rad/s, m/s
  Eigen::Isometry3d X_WTcp = Eigen::Isometry3d::Identity();
};

// Contact between the fingers (0 = left, 1 = right) and each cube, and between
// each cube and the table, from the same penalty model that drives physics.
struct ContactReport {
  // Total normal force magnitude (N) between finger f and cube c.
  std::array<std::array<double, kNumCubes>, 2> finger_cube_normal_N{};
  // Net contact force exerted BY finger f ON cube c, in W (N).
  std::array<std::array<Eigen::Vector3d, kNumCubes>, 2> finger_cube_force_W{};
  // Normal force between cube c and the table (N).
  std::array<double, kNumCubes> cube_table_normal_N{};
  // Normal force between finger f's pad and the table (N).
  std::array<double, 2> finger_table_normal_N{};
  // Closing direction of each finger in W (unit): the direction its pad moves
  // when the gripper closes.
  std::array<Eigen::Vector3d, 2> finger_closing_W{};
};

// Validates a pd_joint_pos action (the robot's action_size() numbers: 8 for
// the Panda, 7 for the xArm6) and maps it to joint targets. Throws
// std::invalid_argument naming the index and value for a wrong length or a
// NaN/Inf entry. The gripper value is clamped to [-1, 1] and mapped linearly
// to a finger target in [finger_closed, finger_open] (the Panda's
// [-0.01, 0.04] m); then every target is clamped into the URDF joint limits
// (so the closed target -0.01 becomes 0.0 m).
JointVector ActionToJointTargets(const World& world, const std::vector<double>& action);

// The entries of an action that ActionToJointTargets clamps: arm joint i
// whose target lies outside that joint's URDF limits, and arm_joints (7 on
// the Panda) when the gripper value lies outside [-1, 1] (the closed finger target's own
// clamp to 0 m is by design and not reported). Ascending; empty for an
// in-range action. Non-finite entries are not reported (ActionToJointTargets
// refuses them).
std::vector<int> ClampedActionEntries(const World& world, const std::vector<double>& action);
// The valid range of action entry 0..arm_joints, as [lower, upper]: the URDF
// limits of arm joint `entry` (rad), [-1, 1] for the gripper (arm_joints). Throws
// std::out_of_range for another index.
std::array<double, 2> ActionEntryRange(const World& world, int entry);

// "Simbody 3.7.0 (SimTKcommon build N), Eigen 3.4.0", for run provenance.
std::string PhysicsLibraryVersions();

class Simulation {
 public:
  explicit Simulation(std::shared_ptr<const World> world);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Starts an episode at t = 0 with the robot at `q` (at rest, targets = q)
  // and the cubes at rest in their slots. Throws std::invalid_argument for a
  // non-finite q.
  void Reset(const JointVector& q);
  void Reset() { Reset(world().robot().reset); }

  // Applies `action` (see ActionToJointTargets) and advances 1/20 s.
  // Throws std::invalid_argument for a bad action (state unchanged) and
  // std::runtime_error if the integrator fails or the state becomes
  // non-finite.
  void Step(const std::vector<double>& action);

  // Advances with the current targets held (used by scripted checks).
  void StepHold();

  int step_count() const;
  double time() const;
  const World& world() const;

  RobotObservation Robot() const;
  JointVector Targets() const;
  std::vector<Eigen::Isometry3d> CubePoses() const;
  std::vector<Eigen::Vector3d> CubeVelocities() const;  // linear, m/s
  ContactReport Contacts() const;
  std::vector<Eigen::Isometry3d> VisualPoses() const;  // one per SceneVisuals body
  Eigen::Isometry3d WristCameraPose() const;

  // Exact bytes of the dynamic state (time, q, u, discrete variables), for
  // determinism checks and replay hashes; and a 64-bit FNV-1a hash of them.
  std::string StateBytes() const;
  std::uint64_t StateHash() const;

  // Which cubes are asleep (locked at rest; physics version 2), by slot.
  std::array<bool, kNumCubes> SleepingCubes() const;

  // Integrator statistics since Reset (steps taken, steps attempted, force
  // realizations), for benches.
  long long integrator_steps() const;
  long long integrator_attempts() const;
  long long integrator_realizations() const;

 private:
  void Advance();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wiser::scenes
