#include "scenes/multibody_builder.h"

#include <limits>
#include <stdexcept>

namespace wiser::scenes {
namespace {

SimTK::Transform ToTransform(const Eigen::Isometry3d& X) {
  SimTK::Mat33 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = X.linear()(r, c);
  const auto& t = X.translation();
  return SimTK::Transform(SimTK::Rotation(R, true), SimTK::Vec3(t.x(), t.y(), t.z()));
}

SimTK::Vec3 ToVec3(const Eigen::Vector3d& v) { return SimTK::Vec3(v.x(), v.y(), v.z()); }

// Mass properties of several links rigidly attached to one body, about the
// body origin, in the body frame.
struct LumpedMass {
  double mass = 0;
  SimTK::Vec3 first_moment{0};           // sum m * com
  SimTK::Mat33 inertia_about_origin{0};  // sum of link inertias about B's origin

  void Add(const UrdfInertial& inertial, const SimTK::Transform& X_BL) {
    const SimTK::Vec3 p_BCom = X_BL * ToVec3(inertial.p_LCom);
    SimTK::Mat33 I_L;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) I_L(r, c) = inertial.I_Com_L(r, c);
    const SimTK::Mat33 R = X_BL.R().asMat33();
    const SimTK::Mat33 I_B_com = R * I_L * ~R;
    // Parallel-axis shift from the COM to the body origin.
    const double m = inertial.mass;
    const SimTK::Mat33 shift = m * (SimTK::Mat33(1) * (~p_BCom * p_BCom) - p_BCom * ~p_BCom);
    mass += m;
    first_moment += m * p_BCom;
    inertia_about_origin += I_B_com + shift;
  }
};

}  // namespace

const BuiltLink& BuiltRobot::Link(const std::string& name) const {
  const auto it = links.find(name);
  if (it != links.end()) return it->second;
  std::string valid;
  for (const auto& [link_name, link] : links) valid += (valid.empty() ? "" : ", ") + link_name;
  throw std::out_of_range("robot: no link '" + name + "'; valid: " + valid);
}

BuiltRobot AddUrdfRobot(const UrdfModel& model, SimTK::SimbodyMatterSubsystem& matter,
                        SimTK::GeneralForceSubsystem& forces,
                        const MultibodyBuildOptions& options) {
  // Pass 1: assign every link to a body: the link itself if its parent joint
  // moves, else its parent's body. "Body key" = name of the link whose frame
  // is the body frame ("" = ground).
  std::map<std::string, std::string> body_key_of_link;
  std::map<std::string, SimTK::Transform> X_BL_of_link;
  body_key_of_link[model.root] = "";
  X_BL_of_link[model.root] = options.X_WRoot;
  for (const auto& joint : model.joints) {  // parents come before children
    if (joint.IsMoving()) {
      body_key_of_link[joint.child] = joint.child;
      X_BL_of_link[joint.child] = SimTK::Transform();
    } else {
      body_key_of_link[joint.child] = body_key_of_link.at(joint.parent);
      X_BL_of_link[joint.child] = X_BL_of_link.at(joint.parent) * ToTransform(joint.X_PJ);
    }
  }
  std::map<std::string, LumpedMass> lumped;
  for (const auto& link : model.links) {
    if (link.inertial) {
      lumped[body_key_of_link.at(link.name)].Add(*link.inertial, X_BL_of_link.at(link.name));
    }
  }

  // Pass 2: create mobilized bodies in parent-before-child order.
  BuiltRobot robot;
  std::map<std::string, SimTK::MobilizedBodyIndex> body_of_key;
  body_of_key[""] = SimTK::GroundIndex;
  std::map<std::string, int> coordinate_of_joint;
  for (const auto& joint : model.joints) {
    if (!joint.IsMoving()) continue;
    const LumpedMass& lm = lumped[joint.child];
    SimTK::MassProperties mass_properties;
    SimTK::Mat33 I = lm.inertia_about_origin;
    double mass = lm.mass;
    SimTK::Vec3 com = mass > 0 ? lm.first_moment / mass : SimTK::Vec3(0);
    if (mass < options.min_body_mass) {
      mass = options.min_body_mass;
      com = SimTK::Vec3(0);
      I = SimTK::Mat33(1) * (mass * 1e-4);
    }
    if (joint.type == JointType::kPrismatic && options.prismatic_reflected_mass > 0) {
      // Drive mass lumped at the body's own centre of mass: the COM stays put.
      const double extra = options.prismatic_reflected_mass;
      const SimTK::Vec3 c = mass > 0 ? com : SimTK::Vec3(0);
      const SimTK::Mat33 point = extra * (SimTK::Mat33(1) * (~c * c) - c * ~c);
      I += point;
      mass += extra;
      com = c;
    }
    SimTK::Rotation R_LM;  // maps the mobilizer's own axis onto the URDF axis
    const SimTK::UnitVec3 axis(ToVec3(joint.axis));
    if (joint.type == JointType::kPrismatic) {
      R_LM = SimTK::Rotation(axis, SimTK::XAxis);
    } else {
      R_LM = SimTK::Rotation(axis, SimTK::ZAxis);
      const auto it = options.armature.find(joint.name);
      const double armature = it != options.armature.end() ? it->second : options.default_armature;
      if (armature > 0) {
        // Rotor inertia about the joint axis; the transverse half keeps the
        // inertia physically valid (triangle inequality).
        SimTK::Mat33 I_M(0);
        I_M(0, 0) = I_M(1, 1) = 0.5 * armature;
        I_M(2, 2) = armature;
        const SimTK::Mat33 Rm = R_LM.asMat33();
        I += Rm * I_M * ~Rm;
      }
    }
    mass_properties = SimTK::MassProperties(mass, com, SimTK::Inertia(I));
    const SimTK::MobilizedBodyIndex parent_index =
        body_of_key.at(body_key_of_link.at(joint.parent));
    SimTK::MobilizedBody& parent = matter.updMobilizedBody(parent_index);
    const SimTK::Transform X_PF =
        X_BL_of_link.at(joint.parent) * ToTransform(joint.X_PJ) * SimTK::Transform(R_LM);
    const SimTK::Transform X_BM(R_LM);
    const SimTK::Body::Rigid body(mass_properties);
    SimTK::MobilizedBodyIndex index;
    if (joint.type == JointType::kPrismatic) {
      SimTK::MobilizedBody::Slider slider(parent, X_PF, body, X_BM);
      index = slider.getMobilizedBodyIndex();
    } else {
      SimTK::MobilizedBody::Pin pin(parent, X_PF, body, X_BM);
      index = pin.getMobilizedBodyIndex();
    }
    body_of_key[joint.child] = index;
    robot.bodies.push_back(index);

    BuiltCoordinate coordinate;
    coordinate.joint = joint.name;
    coordinate.type = joint.type;
    coordinate.body = index;
    coordinate.effort = joint.effort;
    coordinate.velocity = joint.velocity;
    if (joint.HasLimits()) {
      coordinate.lower = joint.lower;
      coordinate.upper = joint.upper;
      coordinate.stop_stiffness = options.stop_stiffness;
      coordinate.stop_dissipation = options.stop_dissipation;
      SimTK::Force::MobilityLinearStop(forces, matter.getMobilizedBody(index),
                                       SimTK::MobilizerQIndex(0), options.stop_stiffness,
                                       options.stop_dissipation, joint.lower, joint.upper);
    } else {
      coordinate.lower = -std::numeric_limits<double>::infinity();
      coordinate.upper = std::numeric_limits<double>::infinity();
    }
    coordinate_of_joint[joint.name] = static_cast<int>(robot.coordinates.size());
    robot.coordinates.push_back(coordinate);
  }

  for (auto& coordinate : robot.coordinates) {
    const UrdfJoint& joint = model.Joint(coordinate.joint);
    if (!joint.mimic) continue;
    // (leader lookup below; the constraint is optional, see the options)
    const auto leader = coordinate_of_joint.find(joint.mimic->joint);
    if (leader == coordinate_of_joint.end()) {
      throw std::runtime_error("urdf: " + model.source + ": joint '" + joint.name + "' mimics '" +
                               joint.mimic->joint + "', which does not move");
    }
    coordinate.mimic_of = leader->second;
    // f(q_leader, q_follower) = multiplier * q_leader + offset - q_follower = 0.
    SimTK::Vector coefficients(3);
    coefficients[0] = joint.mimic->multiplier;
    coefficients[1] = -1.0;
    coefficients[2] = joint.mimic->offset;
    std::vector<SimTK::MobilizedBodyIndex> bodies{robot.coordinates[leader->second].body,
                                                  coordinate.body};
    std::vector<SimTK::MobilizerQIndex> qs{SimTK::MobilizerQIndex(0), SimTK::MobilizerQIndex(0)};
    if (options.mimic_constraints) {
      SimTK::Constraint::CoordinateCoupler(matter, new SimTK::Function::Linear(coefficients),
                                           bodies, qs);
    }
  }

  for (const auto& link : model.links) {
    robot.links[link.name] =
        BuiltLink{body_of_key.at(body_key_of_link.at(link.name)), X_BL_of_link.at(link.name)};
  }
  return robot;
}

}  // namespace wiser::scenes
