// The WISER world: robot, table, four dynamic cubes, three pictures, cameras.
//
// A World is the immutable model (Simbody's System): built once from a plain
// SceneDescription, then shared (std::shared_ptr<const World>) by any number
// of Simulation objects, each of which owns the changing episode state. The
// public interface is free of Simbody types; Simbody lives in the .cc files.
// Thread safety: a World may be read from several threads only if each
// thread uses its own Simulation / RobotKinematics.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scenes/layout.h"
#include "scenes/robot.h"
#include "scenes/visual.h"

namespace wiser::scenes {

struct CubeSpec {
  std::string name;              // e.g. "red"; used in messages and segment names
  Eigen::Vector3f rgb{1, 0, 0};  // each in [0, 1]
};

struct PictureSpec {
  std::string name;
  std::string texture_path;  // PNG or JPEG; read when the world is built
};

// Physics versions. A run records the version it was made with and replay
// rebuilds that version, so logs made with an older version stay verifiable
// after the default changes (docs/simulation.md compares them):
//   1: error-controlled Runge-Kutta-Merson integration (steps of at most
//      10 ms), every cube dynamic all the time.
//   2: linearly implicit Euler with fixed 5 ms steps (contact and drive
//      damping and stiffness taken implicitly), and sleeping cubes: a cube at
//      rest that nothing comes near is locked until something does.
// Same contact model, drives and geometry in both.
inline constexpr int kOldestPhysicsVersion = 1;
inline constexpr int kLatestPhysicsVersion = 2;

// Contact and integration parameters; see docs/simulation.md for the
// measurements behind each default. A default-constructed PhysicsOptions is
// the latest version; PhysicsOptions::ForVersion gives any supported one.
struct PhysicsOptions {
  // The physics version these options implement (recorded in runs). The
  // benches' flags may change single parameters for experiments; evaluations
  // and replays always use ForVersion(version) unchanged.
  int version = kLatestPhysicsVersion;
  double contact_stiffness = 2000.0;   // N/m per point (normal): cube-table, cube-cube
  double finger_stiffness = 1000.0;    // N/m per point (normal): robot-cube
  double contact_dissipation = 2.0;    // s/m, Hunt-Crossley
  double friction_stiffness = 1000.0;  // N/m per point (tangential spring)
  double friction_damping = 2.0;       // N s/m per point
  double mu_finger_cube = 1.0;
  double mu_cube_table = 0.5;
  double mu_cube_cube = 0.5;
  double mu_robot_table = 0.5;
  int pad_grid = 4;        // contact points per side on each finger pad face
  int cube_face_grid = 3;  // points per cube edge (3 -> 26 surface points)
  // "implicit-euler" (version 2): fixed steps of `fixed_step_s`, linearly
  // implicit in the contact and joint-drive forces. The others are Simbody's
  // error-controlled explicit integrators ("rk-merson" is version 1's),
  // with `integrator_accuracy` and steps of at most `max_step_s`.
  std::string integrator = "implicit-euler";
  double fixed_step_s = 0.005;  // must divide the control period (1/20 s)
  double integrator_accuracy = 1e-3;
  double max_step_s = 1.0 / kPhysicsHz;
  // Sleeping cubes (implicit-euler only): a cube that has been at rest for
  // `sleep_after_s` with no robot collision box or moving cube within
  // `sleep_margin_m` of it is locked in place; it wakes as soon as one comes
  // that near. Cubes start each episode asleep, resting on the table.
  bool sleeping = true;
  double sleep_margin_m = 0.02;
  double sleep_after_s = 0.1;
  double sleep_speed_m_s = 0.002;  // "at rest": centre speed below this
  double sleep_spin_rad_s = 0.05;  // and angular speed below this
  // Reflected rotor inertia of arm joints 1..7, kg m^2: the values Franka
  // publishes for its FR3 drives (docs/simulation.md). A robot with fewer arm
  // joints takes the first ones (the xArm6: scenes/robots/xarm6/README.md).
  std::array<double, kNumArmJoints> armature = {0.605721456, 0.605721456, 0.462474144, 0.462474144,
                                                0.205544064, 0.205544064, 0.205544064};
  double finger_armature = 0.2;  // kg per finger, reflected mass of the gripper drive
  // Enforce the second finger's URDF mimic with a constraint. Off by default:
  // both fingers get the same PD target, as in the original simulator, and
  // forward dynamics costs half as much (docs/simulation.md).
  bool mimic_constraint = false;

  // The options of physics `version`. Throws std::invalid_argument naming
  // the version and the supported ones.
  static PhysicsOptions ForVersion(int version);

  // Every field as "name=value" (values exact), space separated: equal
  // strings, equal physics.
  std::string Canonical() const;
};

struct SceneDescription {
  std::string robot = "panda";        // a RobotByName name (scenes/robot.h)
  std::string robot_urdf;             // empty = the robot's bundled URDF
  std::vector<CubeSpec> cubes;        // exactly kNumCubes, slot order (image-left first)
  std::vector<PictureSpec> pictures;  // exactly kNumPictures, slot order
  int wrist_width = 128;
  int wrist_height = 128;
  PhysicsOptions physics;
};

// The scene used by `wiser render` and the grasp check: red, green, blue,
// yellow cubes and three generated test cards (written under `asset_dir`).
SceneDescription DefaultSceneDescription(const std::string& asset_dir);

// Path of the bundled Panda URDF (scenes/robots/panda/panda.urdf).
std::string BundledPandaUrdf();

struct JointInfo {
  std::string name;
  double lower = 0, upper = 0;  // URDF limits
};

// Kinds of segmentation id, for readers of segmentation images.
enum class SegmentKind { kBackground, kRobotLink, kTable, kCube, kPicture };
struct SegmentInfo {
  std::uint16_t id = 0;
  SegmentKind kind = SegmentKind::kBackground;
  std::string name;  // link name, "table", "cube/0:red", "picture/1:name"
  int slot = -1;     // cube or picture slot
};

namespace internal {
struct WorldImpl;
}

class World {
 public:
  // Builds and validates the world. Throws std::invalid_argument for a bad
  // description (wrong number of cubes or pictures, colour outside [0, 1],
  // bad wrist size) and std::runtime_error for a URDF or texture that cannot be
  // read, naming the file.
  static std::shared_ptr<const World> Build(const SceneDescription& description);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const SceneDescription& description() const;
  // The robot this world was built with (description().robot).
  const RobotSpec& robot() const;
  const SceneVisuals& visuals() const;
  const std::vector<SegmentInfo>& segments() const;
  const std::array<JointInfo, kNumJoints>& joints() const;

  // Clamps joint targets into the URDF limits.
  JointVector ClampToLimits(const JointVector& q) const;

  CameraSpec main_camera() const;
  Eigen::Isometry3d X_WMainCamera() const;
  CameraSpec wrist_camera() const;

  const internal::WorldImpl& impl() const { return *impl_; }

 private:
  World();
  std::unique_ptr<internal::WorldImpl> impl_;
};

// Forward kinematics of the robot at any joint configuration, on a scratch
// state of its own (physics untouched). Not thread-safe; cheap to create.
class RobotKinematics {
 public:
  explicit RobotKinematics(std::shared_ptr<const World> world);
  ~RobotKinematics();

  // Sets the joint positions (unused slots ignored; fingers: the mimic
  // follower is set from the leader) and computes positions.
  void SetJoints(const JointVector& q);

  // Pose of a URDF link frame in W. Throws std::out_of_range for an unknown
  // link, listing the valid names.
  Eigen::Isometry3d LinkPose(const std::string& link) const;
  Eigen::Isometry3d TcpPose() const;          // the robot's TCP frame (RobotSpec::tcp_link)
  Eigen::Isometry3d WristCameraPose() const;  // camera frame, OpenCV convention

  // Jacobian of the TCP frame w.r.t. the arm joints, in W: rows 0-2 angular
  // velocity, rows 3-5 linear velocity of the TCP origin; column i is arm
  // joint i, columns from robot().arm_joints on are zero.
  Eigen::Matrix<double, 6, kNumArmJoints> TcpJacobian() const;
  // The robot's number of arm joints (world robot().arm_joints).
  int arm_joints() const;

  // One pose per SceneVisuals body: robot links at this configuration, every
  // other body at its reset pose. For robot-only renders.
  std::vector<Eigen::Isometry3d> VisualPoses() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wiser::scenes
