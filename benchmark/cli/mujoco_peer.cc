#include "benchmark/cli/mujoco_peer.h"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>

#include "common/stopwatch.h"
#include "scenes/layout.h"
#include "scenes/simulation.h"
#include "scenes/urdf_model.h"

#ifdef WISER_HAVE_MUJOCO_HEADERS
#include <dlfcn.h>
#include <mujoco/mujoco.h>
#endif

namespace wiser::benchmark {
namespace {

std::string Numbers(std::initializer_list<double> values) {
  std::ostringstream out;
  out.precision(12);
  bool first = true;
  for (const double v : values) {
    out << (first ? "" : " ") << v;
    first = false;
  }
  return out.str();
}

std::string PoseAttributes(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d p = X.translation();
  const Eigen::Quaterniond q(X.rotation());
  return "pos=\"" + Numbers({p.x(), p.y(), p.z()}) + "\" quat=\"" +
         Numbers({q.w(), q.x(), q.y(), q.z()}) + "\"";
}

constexpr const char* kRobotFriction = "1 0.005 0.0001";
constexpr const char* kCubeFriction = "0.5 0.005 0.0001";

// One URDF link as an MJCF body, its children inside it.
void WriteBody(const scenes::UrdfModel& model, const scenes::PhysicsOptions& physics,
               const std::string& link_name, const Eigen::Isometry3d& X_PL,
               const scenes::UrdfJoint* joint, int* arm_joint_index, std::ostringstream& out) {
  const scenes::UrdfLink& link = model.Link(link_name);
  out << "<body name=\"" << link.name << "\" " << PoseAttributes(X_PL) << ">\n";
  if (joint != nullptr && joint->IsMoving()) {
    const bool slide = joint->type == scenes::JointType::kPrismatic;
    double armature = physics.finger_armature;
    if (!slide) {
      armature = *arm_joint_index < scenes::kNumArmJoints ? physics.armature[*arm_joint_index] : 0;
      ++*arm_joint_index;
    }
    out << "<joint name=\"" << joint->name << "\" type=\"" << (slide ? "slide" : "hinge")
        << "\" axis=\"" << Numbers({joint->axis.x(), joint->axis.y(), joint->axis.z()})
        << "\" armature=\"" << Numbers({armature}) << "\"";
    if (joint->HasLimits()) {
      out << " limited=\"true\" range=\"" << Numbers({joint->lower, joint->upper}) << "\"";
    }
    out << "/>\n";
  }
  if (link.inertial) {
    const scenes::UrdfInertial& in = *link.inertial;
    const Eigen::Matrix3d& I = in.I_Com_L;
    out << "<inertial pos=\"" << Numbers({in.p_LCom.x(), in.p_LCom.y(), in.p_LCom.z()})
        << "\" mass=\"" << Numbers({in.mass}) << "\" fullinertia=\""
        << Numbers({I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)}) << "\"/>\n";
  } else if (joint != nullptr && joint->IsMoving()) {
    out << "<inertial pos=\"0 0 0\" mass=\"0.001\" diaginertia=\"1e-7 1e-7 1e-7\"/>\n";
  }
  for (const scenes::Shape& shape : link.collisions) {
    if (shape.type != scenes::ShapeType::kBox) continue;  // as in wiser: boxes only
    out << "<geom type=\"box\" size=\"" << Numbers({shape.dims.x(), shape.dims.y(), shape.dims.z()})
        << "\" " << PoseAttributes(shape.X_BS) << " friction=\"" << kRobotFriction
        << "\" mass=\"0\"/>\n";
  }
  for (const scenes::UrdfJoint& child : model.joints) {
    if (child.parent != link.name) continue;
    WriteBody(model, physics, child.child, child.X_PJ, &child, arm_joint_index, out);
  }
  out << "</body>\n";
}

}  // namespace

std::string PeerMjcf(const scenes::World& world, double timestep_s) {
  const scenes::SceneDescription& d = world.description();
  const scenes::UrdfModel model =
      scenes::LoadUrdf(d.robot_urdf.empty() ? scenes::BundledPandaUrdf() : d.robot_urdf);
  std::ostringstream out;
  out << "<mujoco model=\"wiser-peer\">\n"
      << "<compiler angle=\"radian\"/>\n"
      << "<option timestep=\"" << Numbers({timestep_s})
      << "\" integrator=\"implicit\" gravity=\"0 0 -9.81\"/>\n"
      << "<worldbody>\n"
      << "<geom name=\"table\" type=\"plane\" size=\"1 1 0.01\" friction=\"" << kCubeFriction
      << "\"/>\n";
  int arm_joint_index = 0;
  Eigen::Isometry3d X_WRoot = Eigen::Isometry3d::Identity();
  X_WRoot.translation() = scenes::kRobotBase;
  WriteBody(model, d.physics, model.root, X_WRoot, nullptr, &arm_joint_index, out);
  const double h = 0.5 * scenes::kCubeEdge;
  for (int c = 0; c < scenes::kNumCubes; ++c) {
    const Eigen::Vector3d p = scenes::CubeRestPosition(c);
    out << "<body name=\"cube" << c << "\" pos=\"" << Numbers({p.x(), p.y(), p.z()})
        << "\">\n<freejoint/>\n<geom type=\"box\" size=\"" << Numbers({h, h, h}) << "\" density=\""
        << Numbers({scenes::kCubeDensity}) << "\" friction=\"" << kCubeFriction
        << "\"/>\n</body>\n";
  }
  out << "</worldbody>\n<actuator>\n";
  for (const scenes::JointInfo& joint : world.joints()) {
    out << "<general joint=\"" << joint.name << "\" biastype=\"affine\" gainprm=\""
        << Numbers({scenes::kJointStiffness}) << "\" biasprm=\""
        << Numbers({0, -scenes::kJointStiffness, -scenes::kJointDamping})
        << "\" forcelimited=\"true\" forcerange=\""
        << Numbers({-scenes::kJointForceLimit, scenes::kJointForceLimit}) << "\"/>\n";
  }
  out << "</actuator>\n</mujoco>\n";
  return out.str();
}

#ifdef WISER_HAVE_MUJOCO_HEADERS

namespace {

// The few MuJoCo functions the peer calls, from libmujoco.so at run time.
struct MujocoLibrary {
  void* handle = nullptr;
  decltype(&mj_loadXML) loadXML = nullptr;
  decltype(&mj_makeData) makeData = nullptr;
  decltype(&mj_resetData) resetData = nullptr;
  decltype(&mj_forward) forward = nullptr;
  decltype(&mj_step) step = nullptr;
  decltype(&mj_deleteData) deleteData = nullptr;
  decltype(&mj_deleteModel) deleteModel = nullptr;
  decltype(&mj_name2id) name2id = nullptr;
  decltype(&mj_versionString) versionString = nullptr;

  MujocoLibrary() {
    for (const char* name : {"libmujoco.so", "libmujoco.so.2.2.2", "libmujoco.so.2"}) {
      handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (handle != nullptr) break;
    }
    if (handle == nullptr) {
      throw std::runtime_error(
          "bench sim: --peer mujoco: cannot load libmujoco.so (install libmujoco-dev): " +
          std::string(dlerror()));
    }
    const auto symbol = [this](auto* fn, const char* name) {
      *fn = reinterpret_cast<std::remove_pointer_t<decltype(fn)>>(dlsym(handle, name));
      if (*fn == nullptr) {
        throw std::runtime_error(std::string("bench sim: --peer mujoco: libmujoco.so lacks ") +
                                 name);
      }
    };
    symbol(&loadXML, "mj_loadXML");
    symbol(&makeData, "mj_makeData");
    symbol(&resetData, "mj_resetData");
    symbol(&forward, "mj_forward");
    symbol(&step, "mj_step");
    symbol(&deleteData, "mj_deleteData");
    symbol(&deleteModel, "mj_deleteModel");
    symbol(&name2id, "mj_name2id");
    symbol(&versionString, "mj_versionString");
  }
  ~MujocoLibrary() {
    if (handle != nullptr) dlclose(handle);
  }
};

}  // namespace

struct MujocoPeer::Impl {
  MujocoLibrary mj;
  std::shared_ptr<const scenes::World> world_keepalive;
  const scenes::World* world = nullptr;
  std::string mjcf;
  mjModel* model = nullptr;
  mjData* data = nullptr;
  int substeps = 0;
  std::vector<int> robot_bodies;  // bodies whose weight is compensated
  std::vector<int> cube_bodies;
  ~Impl() {
    if (data != nullptr) mj.deleteData(data);
    if (model != nullptr) mj.deleteModel(model);
  }
};

bool MujocoPeer::Built() { return true; }

MujocoPeer::MujocoPeer(const scenes::World& world, double timestep_s)
    : impl_(std::make_unique<Impl>()) {
  const double steps = 1.0 / (scenes::kControlHz * timestep_s);
  if (!(timestep_s > 0) || std::abs(steps - std::round(steps)) > 1e-9) {
    throw std::invalid_argument("bench sim: --peer-step " + Numbers({timestep_s}) +
                                " does not divide the 50 ms control period");
  }
  impl_->world = &world;
  impl_->substeps = static_cast<int>(std::lround(steps));
  impl_->mjcf = PeerMjcf(world, timestep_s);
  // MuJoCo compiles models from files: write one of our own (this process,
  // this peer) and remove it once loaded.
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("wiser-mujoco-peer-" + std::to_string(getpid()) + "-" +
                             std::to_string(reinterpret_cast<std::uintptr_t>(this)) + ".xml"))
                               .string();
  {
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file << impl_->mjcf;
    if (!file.flush()) throw std::runtime_error("bench sim: cannot write '" + path + "'");
  }
  char error[1000] = "";
  impl_->model = impl_->mj.loadXML(path.c_str(), nullptr, error, sizeof error);
  std::filesystem::remove(path);
  if (impl_->model == nullptr) {
    throw std::runtime_error(std::string("bench sim: MuJoCo rejected the peer model: ") + error);
  }
  impl_->data = impl_->mj.makeData(impl_->model);
  for (int b = 1; b < impl_->model->nbody; ++b) {
    bool cube = false;
    for (int c = 0; c < scenes::kNumCubes; ++c) {
      if (impl_->mj.name2id(impl_->model, mjOBJ_BODY, ("cube" + std::to_string(c)).c_str()) == b) {
        cube = true;
      }
    }
    (cube ? impl_->cube_bodies : impl_->robot_bodies).push_back(b);
  }
}

MujocoPeer::~MujocoPeer() = default;

std::string MujocoPeer::Version() const {
  return std::string("MuJoCo ") + impl_->mj.versionString();
}

std::string MujocoPeer::Mjcf() const { return impl_->mjcf; }

PeerEpisode MujocoPeer::Run(const std::vector<std::vector<double>>& actions, int cube_slot) {
  Impl& p = *impl_;
  p.mj.resetData(p.model, p.data);
  // The reset pose, targets on it; the robot's weight held up at each
  // link's centre of mass (xfrc_applied acts there), as wiser's drives do.
  const auto& joints = p.world->joints();
  for (int i = 0; i < scenes::kNumJoints; ++i) {
    const int j = p.mj.name2id(p.model, mjOBJ_JOINT, joints[i].name.c_str());
    p.data->qpos[p.model->jnt_qposadr[j]] = scenes::kResetJoints[i];
    p.data->ctrl[i] = scenes::kResetJoints[i];
  }
  for (const int b : p.robot_bodies) {
    p.data->xfrc_applied[6 * b + 2] = p.model->body_mass[b] * 9.81;
  }
  p.mj.forward(p.model, p.data);
  const int cube = p.cube_bodies.at(cube_slot);
  const double z0 = p.data->xpos[3 * cube + 2];
  PeerEpisode episode;
  const common::Stopwatch start;
  const double cpu0 = common::ThreadCpuSeconds();
  for (const std::vector<double>& action : actions) {
    const scenes::JointVector targets = scenes::ActionToJointTargets(*p.world, action);
    for (int i = 0; i < scenes::kNumJoints; ++i) p.data->ctrl[i] = targets[i];
    for (int s = 0; s < p.substeps; ++s) p.mj.step(p.model, p.data);
    episode.steps += p.substeps;
  }
  episode.cpu_s = common::ThreadCpuSeconds() - cpu0;
  episode.wall_s = start.seconds();
  episode.cube_lift_m = p.data->xpos[3 * cube + 2] - z0;
  return episode;
}

#else  // no MuJoCo headers at build time

struct MujocoPeer::Impl {};

bool MujocoPeer::Built() { return false; }

MujocoPeer::MujocoPeer(const scenes::World&, double) {
  throw std::runtime_error(
      "bench sim: --peer mujoco: this wiser was built without MuJoCo's headers (install "
      "libmujoco-dev and rebuild)");
}
MujocoPeer::~MujocoPeer() = default;
std::string MujocoPeer::Version() const { return ""; }
std::string MujocoPeer::Mjcf() const { return ""; }
PeerEpisode MujocoPeer::Run(const std::vector<std::vector<double>>&, int) { return {}; }

#endif

}  // namespace wiser::benchmark
