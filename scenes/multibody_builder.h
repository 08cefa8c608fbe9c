// Builds a Simbody multibody tree from a UrdfModel.
//
// Fixed joints are lumped into their parent body (mass properties merged,
// each link's pose in its body kept for visuals, TCP and camera frames).
// Revolute/continuous joints become Pin mobilizers and prismatic joints
// Slider mobilizers, oriented so that every body frame equals its URDF link
// frame. Limits become MobilityLinearStop forces and mimic joints
// CoordinateCoupler constraints (optional, see MultibodyBuildOptions). Only included by
// Simbody-facing .cc files.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Simbody.h>

#include "scenes/urdf_model.h"

namespace wiser::scenes {

struct MultibodyBuildOptions {
  SimTK::Transform X_WRoot;  // where the root link is welded to ground
  // Reflected rotor inertia added about each revolute axis, kg m^2, by joint
  // name; joints not listed get `default_armature`. A geared joint's rotor
  // dominates the light wrist links' inertia; leaving it out would also give
  // the wrist stiff poles under PD damping.
  std::map<std::string, double> armature;
  double default_armature = 0.0;
  // Reflected mass of the drive of each prismatic joint, kg, lumped into the
  // joint's body at its centre of mass. A 15 g finger under the gripper's PD
  // damping (1e2 N s/m) has a 0.15 ms time constant that forces an explicit
  // integrator into ~0.4 ms steps; a geared drive's reflected mass removes
  // that pole without changing the finger's slow response (kd / kp = 0.1 s).
  double prismatic_reflected_mass = 0.2;
  // Enforce URDF mimic joints with a CoordinateCoupler constraint. When
  // false the follower is a free coordinate; the caller drives it (the
  // original simulator drives both fingers to the same PD target). The
  // constraint roughly doubles the cost of forward dynamics.
  bool mimic_constraints = true;
  double min_body_mass = 1e-3;    // kg, for bodies whose links carry no inertial
  double stop_stiffness = 1e4;    // N m/rad or N/m, joint limit stops
  double stop_dissipation = 1.0;  // s/rad or s/m (Hunt-Crossley style)
};

struct BuiltLink {
  SimTK::MobilizedBodyIndex body;  // Ground for links welded to the root
  SimTK::Transform X_BL;           // link frame L in body frame B
};

struct BuiltCoordinate {
  std::string joint;
  JointType type = JointType::kRevolute;
  SimTK::MobilizedBodyIndex body;
  double lower = 0, upper = 0;  // -inf/inf for continuous joints
  double effort = 0, velocity = 0;
  int mimic_of = -1;  // index into coordinates, or -1
  // The MobilityLinearStop at the limits (stiffness 0: none): force
  // -k x (1 + d qdot) beyond a limit, x the overshoot, pushing back only.
  double stop_stiffness = 0, stop_dissipation = 0;
};

struct BuiltRobot {
  std::map<std::string, BuiltLink> links;         // every URDF link
  std::vector<BuiltCoordinate> coordinates;       // moving joints, URDF order
  std::vector<SimTK::MobilizedBodyIndex> bodies;  // the robot's mobilized bodies

  // Throws std::out_of_range naming the link and listing valid names.
  const BuiltLink& Link(const std::string& name) const;
};

// Adds `model` to `matter` and `forces`. Throws std::runtime_error naming the
// model's file if the model cannot be built (e.g. a mimic of a fixed joint).
BuiltRobot AddUrdfRobot(const UrdfModel& model, SimTK::SimbodyMatterSubsystem& matter,
                        SimTK::GeneralForceSubsystem& forces, const MultibodyBuildOptions& options);

}  // namespace wiser::scenes
