// Simbody internals of World, shared by world.cc, simulation.cc and
// contact_force.cc only. Not part of the public interface.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Simbody.h>

#include "scenes/contact_force.h"
#include "scenes/multibody_builder.h"
#include "scenes/world.h"

namespace wiser::scenes::internal {

// -d f / d q and -d f / d u of a force on one generalized speed (a joint
// drive's or a limit stop's), for the implicit integrator.
struct JointGains {
  int u = 0;  // generalized speed index
  double stiffness = 0, damping = 0;
};

// Joint PD with gravity compensation (pd_joint_pos). Targets live in the State
// (a discrete variable), so the force element itself is immutable.
class JointPdController : public SimTK::Force::Custom::Implementation {
 public:
  JointPdController(const SimTK::SimbodyMatterSubsystem& matter,
                    const SimTK::GeneralForceSubsystem& forces,
                    std::vector<SimTK::MobilizedBodyIndex> joint_bodies,
                    std::vector<SimTK::MobilizedBodyIndex> robot_bodies, SimTK::Vec3 gravity);

  void realizeTopology(SimTK::State& state) const override;
  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>& particle_forces,
                 SimTK::Vector& mobility_forces) const override;
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

  const SimTK::Vector& Targets(const SimTK::State& state) const;
  SimTK::Vector& UpdTargets(SimTK::State& state) const;

  // The drives' gains at `state` (realized to Velocity): the PD gains, or
  // zero while a drive is saturated.
  std::vector<JointGains> Gains(const SimTK::State& state) const;

 private:
  const SimTK::SimbodyMatterSubsystem& matter_;
  const SimTK::GeneralForceSubsystem& forces_;
  std::vector<SimTK::MobilizedBodyIndex> joint_bodies_;  // one per actuated joint
  std::vector<SimTK::MobilizedBodyIndex> robot_bodies_;  // gravity-compensated bodies
  SimTK::Vec3 gravity_;
  // Index of the targets variable, set once in realizeTopology (Simbody's
  // documented pattern for Custom forces that own state).
  mutable SimTK::DiscreteVariableIndex targets_index_;
};

struct VisualBinding {
  SimTK::MobilizedBodyIndex body;  // Ground for static objects
  SimTK::Transform X_BV;           // visual body frame in the mobilized body
};

struct WorldImpl {
  SceneDescription description;
  UrdfModel urdf;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  BuiltRobot robot;
  std::vector<SimTK::MobilizedBodyIndex> cubes;
  RobotSpec robot_spec;
  std::vector<int> actuated;  // indices into robot.coordinates: the arm joints, then 2 fingers
  std::vector<int> slots;     // the JointVector slot of each actuated entry
  const JointPdController* controller = nullptr;  // owned by `forces`
  const PenaltyContact* contact = nullptr;        // owned by `forces`
  SceneVisuals visuals;
  std::vector<VisualBinding> bindings;  // one per visuals.bodies entry
  std::vector<SegmentInfo> segments;
  std::array<JointInfo, kNumJoints> joints;
  BuiltLink tcp;
  BuiltLink wrist_camera;
  SimTK::State default_state;  // realized to Model, robot at reset, cubes in slots
  // Cube centre height at rest on the table under the penalty contact (its
  // bottom points carry its weight): where sleeping cubes start.
  double cube_rest_z = kCubeZ;

  // Writes q's used slots into `state` (mimic follower set from its leader).
  void SetJointPositions(SimTK::State& state, const JointVector& q) const;
  JointVector JointPositions(const SimTK::State& state) const;
  // The gains of the joint-limit stops that are engaged at `state`
  // (realized to Velocity).
  std::vector<JointGains> StopGains(const SimTK::State& state) const;
  JointVector JointVelocities(const SimTK::State& state) const;
  SimTK::Transform LinkPose(const SimTK::State& state, const BuiltLink& link) const;
  std::vector<Eigen::Isometry3d> VisualPoses(const SimTK::State& state) const;
};

Eigen::Isometry3d ToEigen(const SimTK::Transform& X);
SimTK::Transform ToSimTK(const Eigen::Isometry3d& X);

}  // namespace wiser::scenes::internal
