// A robot description read from URDF, as plain validated data.
//
// LoadUrdf parses a file with urdfdom and checks what the simulator relies on
// (positive masses, supported joint and geometry types, a tree rooted at one
// link, mimic targets that exist). The result is an immutable value; the
// Simbody builder (multibody_builder.h) turns it into a multibody system, so
// any arm written as plain URDF with primitive geometry loads the same way.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "scenes/visual.h"

namespace wiser::scenes {

enum class JointType { kRevolute, kContinuous, kPrismatic, kFixed };

struct UrdfInertial {
  double mass = 0;                                    // kg, > 0
  Eigen::Vector3d p_LCom = Eigen::Vector3d::Zero();   // centre of mass in link frame L
  Eigen::Matrix3d I_Com_L = Eigen::Matrix3d::Zero();  // about the COM, in L's axes
};

struct UrdfLink {
  std::string name;
  std::optional<UrdfInertial> inertial;
  std::vector<VisualGeometry> visuals;  // shapes posed in the link frame
  std::vector<Shape> collisions;        // shapes posed in the link frame
};

struct UrdfMimic {
  std::string joint;  // the joint this one follows
  double multiplier = 1;
  double offset = 0;
};

struct UrdfJoint {
  std::string name;
  JointType type = JointType::kFixed;
  std::string parent;  // link names
  std::string child;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  // child link frame in parent at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // unit, in the child (= joint) frame
  double lower = 0;                                        // rad or m (revolute, prismatic)
  double upper = 0;
  double effort = 0;    // N m or N; 0 = not given
  double velocity = 0;  // rad/s or m/s; 0 = not given
  std::optional<UrdfMimic> mimic;

  bool IsMoving() const { return type != JointType::kFixed; }
  bool HasLimits() const { return type == JointType::kRevolute || type == JointType::kPrismatic; }
};

struct UrdfModel {
  std::string name;
  std::string source;  // file the model came from, for messages
  std::string root;    // the root link
  std::vector<UrdfLink> links;
  std::vector<UrdfJoint> joints;  // ordered parent before child (depth-first from the root)

  // Throw std::out_of_range naming the missing name and listing the valid ones.
  const UrdfLink& Link(const std::string& name) const;
  const UrdfJoint& Joint(const std::string& name) const;
  int JointIndex(const std::string& name) const;
};

// Parses and validates a URDF file. Throws std::runtime_error naming the file
// and the problem: unreadable file, XML/URDF parse error (with urdfdom's
// message), a link mass <= 0 or non-finite, an invalid inertia, an unsupported
// joint type (floating, planar) or geometry (mesh), a mimic naming a missing
// joint, or a revolute/prismatic joint without limits.
UrdfModel LoadUrdf(const std::string& path);

// The same from XML text; `source` names it in messages.
UrdfModel ParseUrdf(const std::string& xml, const std::string& source);

}  // namespace wiser::scenes
