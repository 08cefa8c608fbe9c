#include "scenes/urdf_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

namespace wiser::scenes {
namespace {

// Collects urdfdom's console messages so a parse failure can say why.
// urdfdom reports through console_bridge's process-wide handler; we install
// ours only for the duration of one parse and restore the previous one.
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages_.empty()) messages_ += "; ";
      messages_ += text;
    }
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  X.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return X;
}

[[noreturn]] void Fail(const std::string& source, const std::string& what) {
  throw std::runtime_error("urdf: " + source + ": " + what);
}

Shape ToShape(const urdf::Geometry& geometry, const urdf::Pose& origin, const std::string& source,
              const std::string& where) {
  Shape shape;
  shape.X_BS = ToIsometry(origin);
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(geometry);
      shape.type = ShapeType::kBox;
      shape.dims = 0.5 * Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
      shape.type = ShapeType::kCylinder;
      shape.dims = Eigen::Vector3d(cylinder.radius, 0.5 * cylinder.length, 0);
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& sphere = static_cast<const urdf::Sphere&>(geometry);
      shape.type = ShapeType::kSphere;
      shape.dims = Eigen::Vector3d(sphere.radius, 0, 0);
      break;
    }
    default:
      Fail(source, where + " uses a mesh; valid geometry: box, cylinder, sphere");
  }
  if (!(shape.dims.array() >= 0).all() || shape.dims.maxCoeff() <= 0) {
    Fail(source, where + " has a non-positive size");
  }
  return shape;
}

}  // namespace

const UrdfLink& UrdfModel::Link(const std::string& link_name) const {
  for (const auto& link : links) {
    if (link.name == link_name) return link;
  }
  std::string valid;
  for (const auto& link : links) valid += (valid.empty() ? "" : ", ") + link.name;
  throw std::out_of_range("urdf: " + source + ": no link '" + link_name + "'; valid: " + valid);
}

int UrdfModel::JointIndex(const std::string& joint_name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint_name) return static_cast<int>(i);
  }
  std::string valid;
  for (const auto& joint : joints) valid += (valid.empty() ? "" : ", ") + joint.name;
  throw std::out_of_range("urdf: " + source + ": no joint '" + joint_name + "'; valid: " + valid);
}

const UrdfJoint& UrdfModel::Joint(const std::string& joint_name) const {
  return joints[JointIndex(joint_name)];
}

UrdfModel LoadUrdf(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, "cannot open the file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseUrdf(buffer.str(), path);
}

UrdfModel ParseUrdf(const std::string& xml, const std::string& source) {
  CapturingHandler handler;
  urdf::ModelInterfaceSharedPtr parsed;
  {
    // console_bridge's output handler is one process-wide setting: worlds are
    // built on several threads at once (wiser expert, wiser demos), so the
    // swap-parse-restore must not interleave.
    static std::mutex handler_mutex;  // guards console_bridge's global handler
    std::lock_guard<std::mutex> lock(handler_mutex);
    console_bridge::useOutputHandler(&handler);
    parsed = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
  }
  if (!parsed) {
    Fail(source,
         "not a valid URDF" +
             (handler.messages().empty() ? std::string() : " (" + handler.messages() + ")"));
  }
  if (!parsed->getRoot()) Fail(source, "has no root link");

  UrdfModel model;
  model.name = parsed->getName();
  model.source = source;
  model.root = parsed->getRoot()->name;

  // Depth-first from the root, children in name order: a deterministic order
  // with every parent before its children.
  std::function<void(const urdf::Link&)> visit = [&](const urdf::Link& link) {
    UrdfLink out;
    out.name = link.name;
    if (link.inertial) {
      const auto& in = *link.inertial;
      const std::string where = "link '" + link.name + "'";
      if (!std::isfinite(in.mass) || in.mass <= 0) {
        std::ostringstream value;
        value << in.mass;
        Fail(source, where + " has mass " + value.str() + "; valid: a finite mass > 0 kg");
      }
      UrdfInertial inertial;
      inertial.mass = in.mass;
      const Eigen::Isometry3d X_LI = ToIsometry(in.origin);
      Eigen::Matrix3d I_I;
      I_I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      inertial.p_LCom = X_LI.translation();
      inertial.I_Com_L = X_LI.linear() * I_I * X_LI.linear().transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertial.I_Com_L);
      const Eigen::Vector3d p = eig.eigenvalues();
      const double tol = 1e-12 + 1e-9 * p.cwiseAbs().maxCoeff();
      if (!I_I.allFinite() || p.minCoeff() < -tol || p(0) + p(1) < p(2) - tol) {
        Fail(source, where + " has an invalid inertia (principal moments " + std::to_string(p(0)) +
                         ", " + std::to_string(p(1)) + ", " + std::to_string(p(2)) +
                         "); valid: non-negative and satisfying the triangle inequality");
      }
      out.inertial = inertial;
    }
    for (size_t i = 0; i < link.visual_array.size(); ++i) {
      const auto& visual = *link.visual_array[i];
      if (!visual.geometry) continue;
      VisualGeometry geometry;
      geometry.shape = ToShape(*visual.geometry, visual.origin, source,
                               "visual " + std::to_string(i) + " of link '" + link.name + "'");
      if (visual.material) {
        const auto& c = visual.material->color;
        geometry.rgba = Eigen::Vector4f(c.r, c.g, c.b, c.a);
      }
      out.visuals.push_back(geometry);
    }
    for (size_t i = 0; i < link.collision_array.size(); ++i) {
      const auto& collision = *link.collision_array[i];
      if (!collision.geometry) continue;
      out.collisions.push_back(
          ToShape(*collision.geometry, collision.origin, source,
                  "collision " + std::to_string(i) + " of link '" + link.name + "'"));
    }
    model.links.push_back(std::move(out));

    std::vector<urdf::JointSharedPtr> children = link.child_joints;
    std::sort(children.begin(), children.end(),
              [](const auto& a, const auto& b) { return a->name < b->name; });
    for (const auto& joint : children) {
      UrdfJoint j;
      j.name = joint->name;
      j.parent = joint->parent_link_name;
      j.child = joint->child_link_name;
      j.X_PJ = ToIsometry(joint->parent_to_joint_origin_transform);
      const std::string where = "joint '" + joint->name + "'";
      switch (joint->type) {
        case urdf::Joint::REVOLUTE:
          j.type = JointType::kRevolute;
          break;
        case urdf::Joint::CONTINUOUS:
          j.type = JointType::kContinuous;
          break;
        case urdf::Joint::PRISMATIC:
          j.type = JointType::kPrismatic;
          break;
        case urdf::Joint::FIXED:
          j.type = JointType::kFixed;
          break;
        default:
          Fail(source, where +
                           " has an unsupported type; valid: revolute, continuous, "
                           "prismatic, fixed");
      }
      if (j.IsMoving()) {
        j.axis = Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z);
        if (!j.axis.allFinite() || j.axis.norm() < 1e-9) Fail(source, where + " has a zero axis");
        j.axis.normalize();
      }
      if (j.HasLimits()) {
        if (!joint->limits)
          Fail(source, where + " has no <limit>; revolute and prismatic need one");
        j.lower = joint->limits->lower;
        j.upper = joint->limits->upper;
        if (!(j.lower <= j.upper)) {
          Fail(source, where + " has lower limit " + std::to_string(j.lower) + " above upper " +
                           std::to_string(j.upper));
        }
      }
      if (joint->limits) {
        j.effort = joint->limits->effort;
        j.velocity = joint->limits->velocity;
      }
      if (joint->mimic) {
        j.mimic =
            UrdfMimic{joint->mimic->joint_name, joint->mimic->multiplier, joint->mimic->offset};
      }
      model.joints.push_back(j);
      visit(*parsed->getLink(joint->child_link_name));
    }
  };
  visit(*parsed->getRoot());

  for (const auto& joint : model.joints) {
    if (!joint.mimic) continue;
    bool found = false;
    for (const auto& other : model.joints) {
      if (other.name == joint.mimic->joint && other.IsMoving() && other.name != joint.name) {
        found = true;
      }
    }
    if (!found) {
      std::string valid;
      for (const auto& other : model.joints) {
        if (other.IsMoving() && other.name != joint.name) {
          valid += (valid.empty() ? "" : ", ") + other.name;
        }
      }
      Fail(source, "joint '" + joint.name + "' mimics missing joint '" + joint.mimic->joint +
                       "'; valid: " + valid);
    }
  }
  return model;
}

}  // namespace wiser::scenes
