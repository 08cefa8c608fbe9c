#include "scenes/world.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "scenes/image.h"
#include "scenes/test_cards.h"
#include "scenes/world_impl.h"

namespace wiser::scenes {
namespace internal {

Eigen::Isometry3d ToEigen(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = X.R().asMat33()(r, c);
    out.translation()(r) = X.p()[r];
  }
  return out;
}

SimTK::Transform ToSimTK(const Eigen::Isometry3d& X) {
  SimTK::Mat33 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = X.linear()(r, c);
  const auto& t = X.translation();
  return SimTK::Transform(SimTK::Rotation(R, true), SimTK::Vec3(t.x(), t.y(), t.z()));
}

JointPdController::JointPdController(const SimTK::SimbodyMatterSubsystem& matter,
                                     const SimTK::GeneralForceSubsystem& forces,
                                     std::vector<SimTK::MobilizedBodyIndex> joint_bodies,
                                     std::vector<SimTK::MobilizedBodyIndex> robot_bodies,
                                     SimTK::Vec3 gravity)
    : matter_(matter),
      forces_(forces),
      joint_bodies_(std::move(joint_bodies)),
      robot_bodies_(std::move(robot_bodies)),
      gravity_(gravity) {}

void JointPdController::realizeTopology(SimTK::State& state) const {
  targets_index_ = forces_.allocateDiscreteVariable(
      state, SimTK::Stage::Dynamics,
      new SimTK::Value<SimTK::Vector>(SimTK::Vector(static_cast<int>(joint_bodies_.size()), 0.0)));
}

const SimTK::Vector& JointPdController::Targets(const SimTK::State& state) const {
  return SimTK::Value<SimTK::Vector>::downcast(forces_.getDiscreteVariable(state, targets_index_))
      .get();
}

SimTK::Vector& JointPdController::UpdTargets(SimTK::State& state) const {
  return SimTK::Value<SimTK::Vector>::updDowncast(
             forces_.updDiscreteVariable(state, targets_index_))
      .upd();
}

std::vector<JointGains> JointPdController::Gains(const SimTK::State& state) const {
  const SimTK::Vector& targets = Targets(state);
  std::vector<JointGains> gains;
  for (size_t i = 0; i < joint_bodies_.size(); ++i) {
    const auto& mobod = matter_.getMobilizedBody(joint_bodies_[i]);
    const double tau = kJointStiffness * (targets[static_cast<int>(i)] - mobod.getOneQ(state, 0)) -
                       kJointDamping * mobod.getOneU(state, 0);
    const bool saturated = std::abs(tau) >= kJointForceLimit;
    gains.push_back(JointGains{mobod.getFirstUIndex(state), saturated ? 0.0 : kJointStiffness,
                               saturated ? 0.0 : kJointDamping});
  }
  return gains;
}

void JointPdController::calcForce(const SimTK::State& state,
                                  SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                                  SimTK::Vector_<SimTK::Vec3>&,
                                  SimTK::Vector& mobility_forces) const {
  const SimTK::Vector& targets = Targets(state);
  for (size_t i = 0; i < joint_bodies_.size(); ++i) {
    const auto& mobod = matter_.getMobilizedBody(joint_bodies_[i]);
    const double q = mobod.getOneQ(state, 0);
    const double u = mobod.getOneU(state, 0);
    const double tau =
        std::clamp(kJointStiffness * (targets[static_cast<int>(i)] - q) - kJointDamping * u,
                   -kJointForceLimit, kJointForceLimit);
    mobod.applyOneMobilityForce(state, 0, tau, mobility_forces);
  }
  // Gravity compensation of the robot's own links (as the original's
  // simulator balances passive forces): tau_g = -J^T F_gravity.
  SimTK::Vector_<SimTK::SpatialVec> gravity_forces(
      matter_.getNumBodies(), SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
  for (const auto index : robot_bodies_) {
    const auto& mobod = matter_.getMobilizedBody(index);
    const double m = mobod.getBodyMass(state);
    const SimTK::Vec3 com_G = mobod.getBodyRotation(state) * mobod.getBodyMassCenterStation(state);
    const SimTK::Vec3 f = m * gravity_;
    gravity_forces[index] = SimTK::SpatialVec(com_G % f, f);
  }
  SimTK::Vector generalized;
  matter_.multiplyBySystemJacobianTranspose(state, gravity_forces, generalized);
  for (const auto index : robot_bodies_) {
    const auto& mobod = matter_.getMobilizedBody(index);
    const int u0 = mobod.getFirstUIndex(state);
    for (int k = 0; k < mobod.getNumU(state); ++k) mobility_forces[u0 + k] -= generalized[u0 + k];
  }
  (void)body_forces;
}

void WorldImpl::SetJointPositions(SimTK::State& state, const JointVector& q) const {
  const int n = static_cast<int>(actuated.size());
  for (int i = 0; i < n; ++i) {
    const BuiltCoordinate& coordinate = robot.coordinates[actuated[i]];
    double value = q[slots[i]];
    if (coordinate.mimic_of >= 0) {
      const UrdfJoint& joint = urdf.Joint(coordinate.joint);
      for (int j = 0; j < n; ++j) {
        if (actuated[j] == coordinate.mimic_of) {
          value = joint.mimic->multiplier * q[slots[j]] + joint.mimic->offset;
        }
      }
    }
    matter.getMobilizedBody(coordinate.body).setOneQ(state, 0, value);
  }
}

JointVector WorldImpl::JointPositions(const SimTK::State& state) const {
  JointVector q{};
  for (size_t i = 0; i < actuated.size(); ++i) {
    q[slots[i]] = matter.getMobilizedBody(robot.coordinates[actuated[i]].body).getOneQ(state, 0);
  }
  return q;
}

std::vector<JointGains> WorldImpl::StopGains(const SimTK::State& state) const {
  // Simbody's MobilityLinearStop: beyond the upper limit f = -k x (1 + d qdot)
  // with x = q - upper > 0, beyond the lower one f = -k x (1 - d qdot) with
  // x = q - lower < 0, each only while it pushes back. (q and u are the same
  // for the robot's one-dof Pin and Slider mobilizers.)
  std::vector<JointGains> gains;
  for (const BuiltCoordinate& c : robot.coordinates) {
    if (c.stop_stiffness <= 0) continue;
    const SimTK::MobilizedBody& mobod = matter.getMobilizedBody(c.body);
    const double q = mobod.getOneQ(state, 0), qdot = mobod.getOneU(state, 0);
    const double k = c.stop_stiffness, d = c.stop_dissipation;
    if (q > c.upper && k * (q - c.upper) * (1 + d * qdot) > 0) {
      gains.push_back(
          JointGains{mobod.getFirstUIndex(state), k * (1 + d * qdot), k * (q - c.upper) * d});
    } else if (q < c.lower && k * (q - c.lower) * (1 - d * qdot) < 0) {
      gains.push_back(
          JointGains{mobod.getFirstUIndex(state), k * (1 - d * qdot), k * (c.lower - q) * d});
    }
  }
  return gains;
}

JointVector WorldImpl::JointVelocities(const SimTK::State& state) const {
  JointVector u{};
  for (size_t i = 0; i < actuated.size(); ++i) {
    u[slots[i]] = matter.getMobilizedBody(robot.coordinates[actuated[i]].body).getOneU(state, 0);
  }
  return u;
}

SimTK::Transform WorldImpl::LinkPose(const SimTK::State& state, const BuiltLink& link) const {
  return matter.getMobilizedBody(link.body).getBodyTransform(state) * link.X_BL;
}

std::vector<Eigen::Isometry3d> WorldImpl::VisualPoses(const SimTK::State& state) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(bindings.size());
  for (const auto& binding : bindings) {
    poses.push_back(
        ToEigen(matter.getMobilizedBody(binding.body).getBodyTransform(state) * binding.X_BV));
  }
  return poses;
}

namespace {

void CheckDescription(const SceneDescription& d) {
  if (d.cubes.size() != kNumCubes) {
    throw std::invalid_argument("scene: got " + std::to_string(d.cubes.size()) +
                                " cubes; valid: exactly " + std::to_string(kNumCubes));
  }
  if (d.pictures.size() != kNumPictures) {
    throw std::invalid_argument("scene: got " + std::to_string(d.pictures.size()) +
                                " pictures; valid: exactly " + std::to_string(kNumPictures));
  }
  for (size_t i = 0; i < d.cubes.size(); ++i) {
    const auto& rgb = d.cubes[i].rgb;
    if (!rgb.allFinite() || rgb.minCoeff() < 0 || rgb.maxCoeff() > 1) {
      std::ostringstream value;
      value << rgb.transpose();
      throw std::invalid_argument("scene: cube " + std::to_string(i) + " ('" + d.cubes[i].name +
                                  "') has colour (" + value.str() +
                                  "); valid: each channel in [0, 1]");
    }
  }
  if (d.wrist_width < 16 || d.wrist_height < 16 || d.wrist_width > 2048 || d.wrist_height > 2048) {
    throw std::invalid_argument("scene: wrist camera size " + std::to_string(d.wrist_width) + "x" +
                                std::to_string(d.wrist_height) +
                                " is invalid; valid: 16..2048 pixels per side");
  }
  const PhysicsOptions& p = d.physics;
  if (p.version < kOldestPhysicsVersion || p.version > kLatestPhysicsVersion) {
    throw std::invalid_argument(
        "scene: physics version " + std::to_string(p.version) + " is not supported; valid: " +
        std::to_string(kOldestPhysicsVersion) + ".." + std::to_string(kLatestPhysicsVersion));
  }
  const std::vector<std::string> integrators = {"implicit-euler", "rk-merson", "rk3", "rk2",
                                                "rk-feldberg",    "verlet"};
  if (std::find(integrators.begin(), integrators.end(), p.integrator) == integrators.end()) {
    throw std::invalid_argument("scene: unknown integrator '" + p.integrator +
                                "'; valid: implicit-euler, rk-merson, rk3, rk2, rk-feldberg, "
                                "verlet");
  }
  if (p.pad_grid < 2 || p.cube_face_grid < 2) {
    throw std::invalid_argument("scene: pad_grid and cube_face_grid must be >= 2");
  }
  if (!(p.contact_stiffness > 0 && p.finger_stiffness > 0 && p.friction_stiffness > 0 &&
        p.integrator_accuracy > 0 && p.max_step_s > 0)) {
    throw std::invalid_argument(
        "scene: contact/friction stiffness, integrator accuracy and max step must be > 0");
  }
  if (p.integrator == "implicit-euler") {
    const double steps = 1.0 / (kControlHz * p.fixed_step_s);
    if (!(p.fixed_step_s > 0) || std::abs(steps - std::round(steps)) > 1e-9) {
      std::ostringstream value;
      value << p.fixed_step_s;
      throw std::invalid_argument("scene: fixed step " + value.str() +
                                  " s does not divide the control period; valid: 0.05 / n s, "
                                  "e.g. 0.005");
    }
    if (p.mimic_constraint) {
      throw std::invalid_argument(
          "scene: the implicit-euler integrator does not handle constraints; drop "
          "mimic_constraint or use an rk-* integrator");
    }
  } else if (p.sleeping) {
    throw std::invalid_argument("scene: sleeping cubes need the implicit-euler integrator (got '" +
                                p.integrator + "')");
  }
  if (p.sleeping && !(p.sleep_margin_m > 0 && p.sleep_after_s >= 0 && p.sleep_speed_m_s > 0 &&
                      p.sleep_spin_rad_s > 0)) {
    throw std::invalid_argument(
        "scene: sleep margin, speed and spin must be > 0 and sleep_after_s >= 0");
  }
}

// Points on the face of `box` whose outward normal is closest to `normal_B`
// (body frame), an n x n grid spanning 90 % of the face.
ContactPointSet PadGrid(const ContactBox& box, const SimTK::Vec3& normal_B, int n) {
  const SimTK::Vec3 normal_Box = ~box.X_BBox.R() * normal_B;
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(normal_Box[k]) > std::abs(normal_Box[axis])) axis = k;
  }
  const double sign = normal_Box[axis] >= 0 ? 1.0 : -1.0;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  ContactPointSet set{box.body, {}, ContactRole::kFinger, box.index};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      SimTK::Vec3 p(0);
      p[axis] = sign * box.half[axis];
      p[a] = 0.9 * box.half[a] * (2.0 * i / (n - 1) - 1.0);
      p[b] = 0.9 * box.half[b] * (2.0 * j / (n - 1) - 1.0);
      set.points.push_back(box.X_BBox * p);
    }
  }
  return set;
}

VisualGeometry BoxVisual(const Eigen::Vector3d& half, const Eigen::Vector4f& rgba,
                         const Eigen::Isometry3d& X_BS = Eigen::Isometry3d::Identity()) {
  VisualGeometry g;
  g.shape.type = ShapeType::kBox;
  g.shape.dims = half;
  g.shape.X_BS = X_BS;
  g.rgba = rgba;
  return g;
}

}  // namespace
}  // namespace internal

using internal::ContactBox;
using internal::ContactRole;
using internal::ToEigen;
using internal::ToSimTK;

PhysicsOptions PhysicsOptions::ForVersion(int version) {
  PhysicsOptions options;
  switch (version) {
    case 1:
      options.version = 1;
      options.integrator = "rk-merson";
      options.sleeping = false;
      return options;
    case 2:
      return options;
    default:
      throw std::invalid_argument(
          "physics version " + std::to_string(version) + " is not supported; valid: " +
          std::to_string(kOldestPhysicsVersion) + ".." + std::to_string(kLatestPhysicsVersion));
  }
}

std::string PhysicsOptions::Canonical() const {
  std::ostringstream out;
  out.precision(17);
  out << "version=" << version << " contact_stiffness=" << contact_stiffness
      << " finger_stiffness=" << finger_stiffness << " contact_dissipation=" << contact_dissipation
      << " friction_stiffness=" << friction_stiffness << " friction_damping=" << friction_damping
      << " mu_finger_cube=" << mu_finger_cube << " mu_cube_table=" << mu_cube_table
      << " mu_cube_cube=" << mu_cube_cube << " mu_robot_table=" << mu_robot_table
      << " pad_grid=" << pad_grid << " cube_face_grid=" << cube_face_grid
      << " integrator=" << integrator << " fixed_step_s=" << fixed_step_s
      << " integrator_accuracy=" << integrator_accuracy << " max_step_s=" << max_step_s
      << " sleeping=" << sleeping << " sleep_margin_m=" << sleep_margin_m
      << " sleep_after_s=" << sleep_after_s << " sleep_speed_m_s=" << sleep_speed_m_s
      << " sleep_spin_rad_s=" << sleep_spin_rad_s << " armature=";
  for (size_t i = 0; i < armature.size(); ++i) out << (i ? "," : "") << armature[i];
  out << " finger_armature=" << finger_armature << " mimic_constraint=" << mimic_constraint;
  return out.str();
}

std::string BundledPandaUrdf() {
  return std::string(WISER_SOURCE_DIR) + "/scenes/robots/panda/panda.urdf";
}

World::World() : impl_(std::make_unique<internal::WorldImpl>()) {}
World::~World() = default;

std::shared_ptr<const World> World::Build(const SceneDescription& description) {
  internal::CheckDescription(description);
  std::shared_ptr<World> world(new World());
  internal::WorldImpl& w = *world->impl_;
  w.description = description;
  w.robot_spec = RobotByName(description.robot);
  const RobotSpec& spec = w.robot_spec;
  const std::string urdf_path =
      description.robot_urdf.empty() ? spec.urdf_path : description.robot_urdf;
  w.urdf = LoadUrdf(urdf_path);

  // Textures first: a bad picture fails before any physics is built.
  for (size_t i = 0; i < description.pictures.size(); ++i) {
    const auto& picture = description.pictures[i];
    try {
      w.visuals.textures.push_back(ReadImageRgb(picture.texture_path));
    } catch (const std::exception& e) {
      throw std::runtime_error("scene: picture " + std::to_string(i) + " ('" + picture.name +
                               "'): " + e.what());
    }
  }

  const SimTK::Vec3 gravity(0, 0, -9.81);
  SimTK::Force::Gravity(w.forces, w.matter, -SimTK::ZAxis, 9.81);
  MultibodyBuildOptions build_options;
  build_options.X_WRoot =
      SimTK::Transform(SimTK::Vec3(spec.p_WBase.x(), spec.p_WBase.y(), spec.p_WBase.z()));
  {
    // Arm joints in URDF order are the first revolute joints.
    int arm_index = 0;
    for (const auto& joint : w.urdf.joints) {
      if (joint.type == JointType::kRevolute || joint.type == JointType::kContinuous) {
        if (arm_index < spec.arm_joints) {
          build_options.armature[joint.name] = description.physics.armature[arm_index];
        }
        ++arm_index;
      }
    }
  }
  build_options.prismatic_reflected_mass = description.physics.finger_armature;
  build_options.mimic_constraints = description.physics.mimic_constraint;
  w.robot = AddUrdfRobot(w.urdf, w.matter, w.forces, build_options);

  // Actuated joints: the revolute arm joints then 2 prismatic fingers.
  std::vector<int> arm, fingers;
  for (size_t i = 0; i < w.robot.coordinates.size(); ++i) {
    (w.robot.coordinates[i].type == JointType::kPrismatic ? fingers : arm)
        .push_back(static_cast<int>(i));
  }
  if (static_cast<int>(arm.size()) != spec.arm_joints || fingers.size() != 2) {
    throw std::runtime_error(
        "urdf: " + urdf_path + ": has " + std::to_string(arm.size()) + " revolute and " +
        std::to_string(fingers.size()) + " prismatic joints; valid for robot '" + spec.name +
        "': " + std::to_string(spec.arm_joints) + " arm joints and 2 finger joints");
  }
  w.actuated = arm;
  w.actuated.insert(w.actuated.end(), fingers.begin(), fingers.end());
  for (int i = 0; i < spec.arm_joints; ++i) w.slots.push_back(i);
  w.slots.push_back(kFingerSlot);
  w.slots.push_back(kFingerSlot + 1);
  for (size_t i = 0; i < w.actuated.size(); ++i) {
    const auto& c = w.robot.coordinates[w.actuated[i]];
    w.joints[w.slots[i]] = JointInfo{c.joint, c.lower, c.upper};
  }
  const auto required_link = [&](const std::string& name, const std::string& role) {
    try {
      return w.robot.Link(name);
    } catch (const std::out_of_range& e) {
      throw std::out_of_range("urdf: " + urdf_path + ": the world needs link '" + name + "' (" +
                              role + "); " + e.what());
    }
  };
  w.tcp = required_link(spec.tcp_link, "the TCP frame");
  w.wrist_camera = required_link(spec.wrist_camera_link, "the wrist camera frame");

  // Cubes: free bodies.
  const double h = 0.5 * kCubeEdge;
  const double cube_mass = kCubeDensity * kCubeEdge * kCubeEdge * kCubeEdge;
  internal::ContactScene contact_scene;
  for (int c = 0; c < kNumCubes; ++c) {
    const SimTK::Body::Rigid body(SimTK::MassProperties(
        cube_mass, SimTK::Vec3(0), cube_mass * SimTK::UnitInertia::brick(h, h, h)));
    SimTK::MobilizedBody::Free cube(w.matter.Ground(), SimTK::Transform(), body,
                                    SimTK::Transform());
    w.cubes.push_back(cube.getMobilizedBodyIndex());
    contact_scene.cubes.push_back(ContactBox{cube.getMobilizedBodyIndex(), SimTK::Transform(),
                                             SimTK::Vec3(h), ContactRole::kCube, c});
  }

  // Robot collision boxes; those on finger bodies get pad grids.
  for (int f = 0; f < 2; ++f) contact_scene.pad_closing_B.emplace_back(0);
  for (const auto& link : w.urdf.links) {
    const BuiltLink& built = w.robot.Link(link.name);
    int finger = -1;
    for (int f = 0; f < 2; ++f) {
      if (w.robot.coordinates[fingers[f]].body == built.body) finger = f;
    }
    for (const auto& shape : link.collisions) {
      if (shape.type != ShapeType::kBox) continue;  // only boxes take part in contact
      ContactBox box{built.body, built.X_BL * ToSimTK(shape.X_BS),
                     SimTK::Vec3(shape.dims.x(), shape.dims.y(), shape.dims.z()),
                     finger >= 0 ? ContactRole::kFinger : ContactRole::kRobot, std::max(finger, 0)};
      contact_scene.robot_boxes.push_back(box);
      if (finger >= 0) {
        // The pad closes opposite to its joint's opening axis.
        const auto& joint = w.urdf.Joint(w.robot.coordinates[fingers[finger]].joint);
        const SimTK::Vec3 closing_B =
            -(built.X_BL.R() * SimTK::Vec3(joint.axis.x(), joint.axis.y(), joint.axis.z()));
        contact_scene.pad_closing_B[finger] = closing_B;
        contact_scene.pads.push_back(
            internal::PadGrid(box, closing_B, description.physics.pad_grid));
      }
    }
  }
  if (contact_scene.pads.size() != 2) {
    throw std::runtime_error("urdf: " + urdf_path + ": found " +
                             std::to_string(contact_scene.pads.size()) +
                             " finger pad boxes; valid: one <collision><box> per finger link");
  }

  std::vector<SimTK::MobilizedBodyIndex> joint_bodies;
  for (int i : w.actuated) joint_bodies.push_back(w.robot.coordinates[i].body);
  auto* controller =
      new internal::JointPdController(w.matter, w.forces, joint_bodies, w.robot.bodies, gravity);
  SimTK::Force::Custom(w.forces, controller);
  w.controller = controller;
  auto* contact =
      new internal::PenaltyContact(w.matter, w.forces, contact_scene, description.physics);
  SimTK::Force::Custom(w.forces, contact);
  w.contact = contact;

  // Visuals and segments: robot links, table, cubes, pictures.
  std::uint16_t next_id = 1;
  const auto add_visual = [&](VisualBody body, internal::VisualBinding binding, SegmentKind kind,
                              int slot) {
    body.segment_id = next_id++;
    w.segments.push_back(SegmentInfo{body.segment_id, kind, body.name, slot});
    w.visuals.bodies.push_back(std::move(body));
    w.bindings.push_back(binding);
  };
  for (const auto& link : w.urdf.links) {
    if (link.visuals.empty()) continue;
    const BuiltLink& built = w.robot.Link(link.name);
    add_visual(VisualBody{link.name, 0, true, link.visuals}, {built.body, built.X_BL},
               SegmentKind::kRobotLink, -1);
  }
  {
    VisualBody table{"table", 0, false, {}};
    table.geometries.push_back(
        internal::BoxVisual({0.75, 0.9, 0.025}, {0.76, 0.66, 0.53, 1.0},
                            Eigen::Isometry3d(Eigen::Translation3d(-0.2, 0.0, -0.025))));
    add_visual(table, {SimTK::GroundIndex, SimTK::Transform()}, SegmentKind::kTable, -1);
  }
  for (int c = 0; c < kNumCubes; ++c) {
    const auto& spec = description.cubes[c];
    VisualBody cube{"cube/" + std::to_string(c) + ":" + spec.name, 0, false, {}};
    cube.geometries.push_back(
        internal::BoxVisual(Eigen::Vector3d::Constant(h),
                            Eigen::Vector4f(spec.rgb.x(), spec.rgb.y(), spec.rgb.z(), 1)));
    add_visual(cube, {w.cubes[c], SimTK::Transform()}, SegmentKind::kCube, c);
  }
  for (int p = 0; p < kNumPictures; ++p) {
    VisualBody picture{
        "picture/" + std::to_string(p) + ":" + description.pictures[p].name, 0, false, {}};
    VisualGeometry plane;
    plane.shape.type = ShapeType::kPlane;
    plane.shape.dims = Eigen::Vector3d(0.5 * kPictureSize, 0.5 * kPictureSize, 0);
    plane.rgba = Eigen::Vector4f(1, 1, 1, 1);
    plane.texture = p;
    picture.geometries.push_back(plane);
    // Plane +x (image-right) along world +y, plane +y (image-up) along world
    // -x: upright and readable from the main camera, which looks along -x.
    Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
    X_WP.translation() = Eigen::Vector3d(kPictureX, kPictureY[p], kPictureZ);
    X_WP.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    add_visual(picture, {SimTK::GroundIndex, ToSimTK(X_WP)}, SegmentKind::kPicture, p);
  }

  // Each bottom-face point of a resting cube carries an equal share of its
  // weight: depth = m g / (n^2 kn).
  const int bottom_points = description.physics.cube_face_grid * description.physics.cube_face_grid;
  w.cube_rest_z = h - cube_mass * 9.81 / (bottom_points * description.physics.contact_stiffness);

  w.system.realizeTopology();
  w.default_state = w.system.getDefaultState();
  w.SetJointPositions(w.default_state, spec.reset);
  for (int c = 0; c < kNumCubes; ++c) {
    const Eigen::Vector3d p = CubeRestPosition(c);
    w.matter.getMobilizedBody(w.cubes[c])
        .setQToFitTransform(w.default_state, SimTK::Transform(SimTK::Vec3(p.x(), p.y(), p.z())));
  }
  w.system.realize(w.default_state, SimTK::Stage::Position);
  return world;
}

const SceneDescription& World::description() const { return impl_->description; }
const RobotSpec& World::robot() const { return impl_->robot_spec; }
const SceneVisuals& World::visuals() const { return impl_->visuals; }
const std::vector<SegmentInfo>& World::segments() const { return impl_->segments; }
const std::array<JointInfo, kNumJoints>& World::joints() const { return impl_->joints; }

JointVector World::ClampToLimits(const JointVector& q) const {
  // Unused slots have the limits [0, 0]: they clamp to zero.
  JointVector out = q;
  for (int i = 0; i < kNumJoints; ++i) {
    out[i] = std::clamp(q[i], impl_->joints[i].lower, impl_->joints[i].upper);
  }
  return out;
}

CameraSpec World::main_camera() const {
  return CameraSpec{"main", kMainCameraWidth, kMainCameraHeight, kMainCameraFovYDeg, 0.01, 100.0};
}

Eigen::Isometry3d World::X_WMainCamera() const {
  return LookAt(kMainCameraEye, kMainCameraTarget, Eigen::Vector3d::UnitZ());
}

CameraSpec World::wrist_camera() const {
  return CameraSpec{"wrist",
                    impl_->description.wrist_width,
                    impl_->description.wrist_height,
                    kWristCameraFovYDeg,
                    0.01,
                    100.0};
}

SceneDescription DefaultSceneDescription(const std::string& asset_dir) {
  SceneDescription d;
  d.cubes = {{"red", {1, 0, 0}}, {"green", {0, 1, 0}}, {"blue", {0, 0, 1}}, {"yellow", {1, 1, 0}}};
  const std::vector<std::string> paths = WriteTestCards(asset_dir);
  const char* names[kNumPictures] = {"card-circle", "card-triangle", "card-square"};
  for (int p = 0; p < kNumPictures; ++p) d.pictures.push_back({names[p], paths[p]});
  return d;
}

// ---------------------------------------------------------------------------
struct RobotKinematics::Impl {
  std::shared_ptr<const World> world;
  SimTK::State state;
};

RobotKinematics::RobotKinematics(std::shared_ptr<const World> world)
    : impl_(std::make_unique<Impl>()) {
  impl_->state = world->impl().default_state;
  impl_->world = std::move(world);
}
RobotKinematics::~RobotKinematics() = default;

void RobotKinematics::SetJoints(const JointVector& q) {
  const auto& w = impl_->world->impl();
  w.SetJointPositions(impl_->state, q);
  w.system.realize(impl_->state, SimTK::Stage::Position);
}

Eigen::Isometry3d RobotKinematics::LinkPose(const std::string& link) const {
  const auto& w = impl_->world->impl();
  return ToEigen(w.LinkPose(impl_->state, w.robot.Link(link)));
}

Eigen::Isometry3d RobotKinematics::TcpPose() const {
  const auto& w = impl_->world->impl();
  return ToEigen(w.LinkPose(impl_->state, w.tcp));
}

Eigen::Isometry3d RobotKinematics::WristCameraPose() const {
  const auto& w = impl_->world->impl();
  return ToEigen(w.LinkPose(impl_->state, w.wrist_camera));
}

Eigen::Matrix<double, 6, kNumArmJoints> RobotKinematics::TcpJacobian() const {
  const auto& w = impl_->world->impl();
  SimTK::Matrix J;
  w.matter.calcFrameJacobian(impl_->state, w.tcp.body, w.tcp.X_BL.p(), J);
  Eigen::Matrix<double, 6, kNumArmJoints> out = Eigen::Matrix<double, 6, kNumArmJoints>::Zero();
  for (int i = 0; i < w.robot_spec.arm_joints; ++i) {
    const auto& mobod = w.matter.getMobilizedBody(w.robot.coordinates[w.actuated[i]].body);
    const int u = mobod.getFirstUIndex(impl_->state);
    for (int r = 0; r < 6; ++r) out(r, i) = J(r, u);
  }
  return out;
}

int RobotKinematics::arm_joints() const { return impl_->world->robot().arm_joints; }

std::vector<Eigen::Isometry3d> RobotKinematics::VisualPoses() const {
  return impl_->world->impl().VisualPoses(impl_->state);
}

}  // namespace wiser::scenes
