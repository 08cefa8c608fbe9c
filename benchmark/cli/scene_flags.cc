#include "benchmark/cli/scene_flags.h"

namespace wiser::benchmark {

void SceneFlags::Register(FlagParser& flags) {
  flags.AddString("cards-dir", &cards_dir, "folder for the test-card scene's generated pictures");
  flags.AddInt("wrist-size", &wrist_size,
               "wrist camera width and height in pixels (224 reproduces the original code)", 16,
               2048);
  flags.AddChoice("integrator", &physics.integrator, "physics integrator",
                  {"rk-merson", "rk3", "rk2", "rk-feldberg", "verlet"});
  flags.AddDouble("accuracy", &physics.integrator_accuracy, "integrator relative accuracy", 1e-6,
                  0.1);
  flags.AddDouble("finger-armature", &physics.finger_armature,
                  "reflected mass of the gripper drive, kg", 0, 10);
  flags.AddBool("mimic-constraint", &physics.mimic_constraint,
                "enforce the second finger's mimic with a constraint");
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

std::shared_ptr<const scenes::World> SceneFlags::Build() const {
  scenes::SceneDescription d = scenes::DefaultSceneDescription(cards_dir);
  d.wrist_width = d.wrist_height = wrist_size;
  d.physics = physics;
  for (double& a : d.physics.armature) a *= armature_scale;
  return scenes::World::Build(d);
}

}  // namespace wiser::benchmark
