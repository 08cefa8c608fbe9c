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
#include "scenes/visual.h"

namespace wiser::scenes {

using JointVector = std::array<double, kNumJoints>;  // 7 arm (rad) + 2 fingers (m)

struct CubeSpec {
  std::string name;              // e.g. "red"; used in messages and segment names
  Eigen::Vector3f rgb{1, 0, 0};  // each in [0, 1]
};

struct PictureSpec {
  std::string name;
  std::string texture_path;  // PNG or JPEG; read when the world is built
};

// Contact and integration parameters; see docs/simulation.md for the
// measurements behind each default.
struct PhysicsOptions {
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
  // Error-controlled explicit integrator: "rk-merson" (default), "rk3",
  // "rk2", "rk-feldberg", "verlet".
  std::string integrator = "rk-merson";
  double integrator_accuracy = 1e-3;
  double max_step_s = 1.0 / kPhysicsHz;
  // Reflected rotor inertia of arm joints 1..7, kg m^2: the values Franka
  // publishes for its FR3 drives (docs/simulation.md).
  std::array<double, kNumArmJoints> armature = {0.605721456, 0.605721456, 0.462474144, 0.462474144,
                                                0.205544064, 0.205544064, 0.205544064};
  double finger_armature = 0.2;  // kg per finger, reflected mass of the gripper drive
  // Enforce the second finger's URDF mimic with a constraint. Off by default:
  // both fingers get the same PD target, as in the original simulator, and
  // forward dynamics costs half as much (docs/simulation.md).
  bool mimic_constraint = false;
};

struct SceneDescription {
  std::string robot_urdf;             // empty = the bundled Panda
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

  // Sets the 9 joint positions (fingers: the mimic follower is set from the
  // leader) and computes positions.
  void SetJoints(const JointVector& q);

  // Pose of a URDF link frame in W. Throws std::out_of_range for an unknown
  // link, listing the valid names.
  Eigen::Isometry3d LinkPose(const std::string& link) const;
  Eigen::Isometry3d TcpPose() const;          // panda_hand_tcp (the TCP frame)
  Eigen::Isometry3d WristCameraPose() const;  // camera frame, OpenCV convention

  // Jacobian of the TCP frame w.r.t. the 7 arm joints, in W: rows 0-2 angular
  // velocity, rows 3-5 linear velocity of the TCP origin.
  Eigen::Matrix<double, 6, kNumArmJoints> TcpJacobian() const;

  // One pose per SceneVisuals body: robot links at this configuration, every
  // other body at its reset pose. For robot-only renders.
  std::vector<Eigen::Isometry3d> VisualPoses() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wiser::scenes
