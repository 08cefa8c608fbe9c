// The MuJoCo yardstick of `wiser bench sim --peer mujoco`.
//
// An equivalent scene in MuJoCo 2.2 (Debian's libmujoco-dev): the same robot
// URDF (kinematics, masses, inertias, joint limits), the same reflected
// rotor inertias (as MuJoCo joint armature), four free 4 cm cubes of the same
// mass in their slots, the table plane, friction 1.0 on the robot's boxes and
// 0.5 on cubes and table, joint PD with our gains and force limit (general
// actuators kp (target - q) - kd qdot), the robot's weight compensated
// (xfrc_applied at each link's centre of mass), MuJoCo's implicit integrator
// and its own contact model. The bench drives it with the same scripted grasp
// at 20 Hz and times it beside wiser's physics.
//
// Only a comparison: wiser does not link MuJoCo. A build that finds MuJoCo's
// headers compiles this peer, which loads libmujoco.so at run time (dlopen);
// without the headers, or without the library at run time, the peer reports
// why and nothing else changes. Not thread-safe; one peer per thread.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "scenes/world.h"

namespace wiser::benchmark {

struct PeerEpisode {
  double wall_s = 0;       // the control steps only (reset excluded)
  double cpu_s = 0;        // this thread's CPU time over the same span
  long long steps = 0;     // MuJoCo steps taken
  double cube_lift_m = 0;  // rise of the grasped cube's centre at the end
};

class MujocoPeer {
 public:
  // Whether this build has the peer (MuJoCo's headers were found).
  static bool Built();

  // Builds the peer scene of `world` with MuJoCo steps of `timestep_s`
  // (must divide the 50 ms control period). Throws std::runtime_error
  // saying why MuJoCo cannot be used: not built with its headers, library
  // not loadable, or the generated model rejected (with MuJoCo's message).
  MujocoPeer(const scenes::World& world, double timestep_s);
  ~MujocoPeer();
  MujocoPeer(const MujocoPeer&) = delete;
  MujocoPeer& operator=(const MujocoPeer&) = delete;

  std::string Version() const;  // "MuJoCo 2.2.2"
  std::string Mjcf() const;     // the model it simulates, as MJCF text

  // One episode from the reset pose: each action (8 numbers, pd_joint_pos)
  // held for one 50 ms control period. `cube_slot` is the cube whose rise is
  // reported.
  PeerEpisode Run(const std::vector<std::vector<double>>& actions, int cube_slot);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The MJCF text of the peer scene (no MuJoCo needed), for tests and for
// reading what the peer simulates.
std::string PeerMjcf(const scenes::World& world, double timestep_s);

}  // namespace wiser::benchmark
