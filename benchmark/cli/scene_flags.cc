#include "benchmark/cli/scene_flags.h"

#include <exception>

namespace wiser::benchmark {

int PhysicsVersionFlag(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    std::string text;
    if (args[i].rfind("--physics-version=", 0) == 0) {
      text = args[i].substr(std::string("--physics-version=").size());
    } else if (args[i] == "--physics-version" && i + 1 < args.size()) {
      text = args[i + 1];
    } else {
      continue;
    }
    try {
      size_t used = 0;
      const int v = std::stoi(text, &used);
      if (used == text.size() && v >= scenes::kOldestPhysicsVersion &&
          v <= scenes::kLatestPhysicsVersion) {
        return v;
      }
    } catch (const std::exception&) {
    }
  }
  return scenes::kLatestPhysicsVersion;
}

void AddRobotFlag(FlagParser& flags, std::string* robot) {
  flags.AddChoice("robot", robot,
                  "the robot: panda (Franka Panda, the benchmark's) or xarm6 (UFACTORY xArm6; "
                  "scenes/robots/*/README.md)",
                  scenes::RobotNames());
}

void SceneFlags::Register(FlagParser& flags, const std::vector<std::string>& args) {
  physics_version = PhysicsVersionFlag(args);
  physics = scenes::PhysicsOptions::ForVersion(physics_version);
  AddRobotFlag(flags, &robot);
  flags.AddString("cards-dir", &cards_dir,
                  "folder for the test-card scene's generated pictures (per user: "
                  "$XDG_CACHE_HOME/wiser/cards, else ~/.cache/wiser/cards)");
  flags.AddInt("wrist-size", &wrist_size,
               "wrist camera width and height in pixels (224 reproduces the original code)", 16,
               2048);
  flags.AddInt("physics-version", &physics_version,
               "physics version (docs/simulation.md); the flags below default to its values",
               scenes::kOldestPhysicsVersion, scenes::kLatestPhysicsVersion);
  flags.AddChoice("integrator", &physics.integrator, "physics integrator",
                  {"implicit-euler", "rk-merson", "rk3", "rk2", "rk-feldberg", "verlet"});
  flags.AddDouble("fixed-step", &physics.fixed_step_s,
                  "step of the implicit-euler integrator, s (must divide 0.05)", 1e-4, 0.05);
  flags.AddBool("sleeping", &physics.sleeping,
                "lock cubes at rest that nothing is near (implicit-euler only)");
  flags.AddDouble("accuracy", &physics.integrator_accuracy,
                  "relative accuracy of the rk-* integrators", 1e-6, 0.1);
  flags.AddDouble("finger-armature", &physics.finger_armature,
                  "reflected mass of the gripper drive, kg", 0, 10);
  flags.AddBool("mimic-constraint", &physics.mimic_constraint,
                "enforce the second finger's mimic with a constraint (rk-* integrators)");
  flags.AddDouble("armature-scale", &armature_scale,
                  "scale on the arm joints' reflected rotor inertias", 0, 100);
  flags.AddDouble("contact-stiffness", &physics.contact_stiffness,
                  "normal contact stiffness per point (cube-table, cube-cube), N/m", 10, 1e6);
  flags.AddDouble("finger-stiffness", &physics.finger_stiffness,
                  "normal contact stiffness per point (robot-cube), N/m", 10, 1e6);
  flags.AddDouble("friction-stiffness", &physics.friction_stiffness,
                  "tangential (stiction) spring per point, N/m", 10, 1e6);
  flags.AddDouble("friction-damping", &physics.friction_damping,
                  "tangential damping per point, N s/m", 0, 1e3);
}

scenes::PhysicsOptions SceneFlags::Physics() const {
  scenes::PhysicsOptions p = physics;
  for (double& a : p.armature) a *= armature_scale;
  return p;
}

bool SceneFlags::IsPlainVersion() const {
  return scenes::PhysicsOptions::ForVersion(physics_version).Canonical() == Physics().Canonical();
}

std::shared_ptr<const scenes::World> SceneFlags::Build() const {
  scenes::SceneDescription d = scenes::DefaultSceneDescription(cards_dir);
  d.wrist_width = d.wrist_height = wrist_size;
  d.robot = robot;
  d.physics = Physics();
  return scenes::World::Build(d);
}

}  // namespace wiser::benchmark
