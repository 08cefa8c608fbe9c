#include "tasks/grasp_check.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "tests/support/test_world.h"

namespace wiser::tasks {
namespace {

std::shared_ptr<const scenes::World> DefaultWorld() { return testing::DefaultTestWorld(); }

// The acceptance test of the physics: close on the cube in slot 1, lift 8 cm,
// carry 20 cm sideways, hold 3 s, lower, open.
TEST(GraspCheck, HeldCubeFollowsTheHandAndIsReleasedOntoTheTable) {
  const auto world = DefaultWorld();
  scenes::Simulation sim(world);
  const GraspCheckOptions options;
  const GraspCheckResult r = RunGraspCheck(sim, world, options);
  EXPECT_TRUE(r.passed) << FormatGraspCheck(r, options);
  EXPECT_LE(r.max_slip_m, 0.005);
  EXPECT_LE(r.max_other_motion_m, 0.001);
  EXPECT_GT(r.lift_height_m, 0.075);
  EXPECT_GT(r.carried_m, 0.19);
  EXPECT_NEAR(r.final_height_m, scenes::kCubeZ, 0.002);
  // The grip is the PD's squeeze: about kp * (0.02 m - 0 m) per finger.
  EXPECT_NEAR(r.grip_force_N, 20.0, 3.0);
  EXPECT_NEAR(r.finger_gap_m, 0.04, 0.002);
}

// A grip too weak to carry the cube's weight by friction must fail to lift:
// the check is not satisfied by construction.
TEST(GraspCheck, TooLittleFrictionDropsTheCube) {
  scenes::SceneDescription d = scenes::DefaultSceneDescription(testing::TestAssetDir());
  d.physics.mu_finger_cube = 0.005;  // 2 fingers x 20 N x 0.005 = 0.2 N < 0.63 N weight
  const auto world = scenes::World::Build(d);
  scenes::Simulation sim(world);
  GraspCheckOptions options;
  options.hold_s = 0.5;
  const GraspCheckResult r = RunGraspCheck(sim, world, options);
  EXPECT_FALSE(r.passed);
  EXPECT_LT(r.lift_height_m, 0.01) << FormatGraspCheck(r, options);
}

TEST(GraspCheck, BadCubeSlotIsRejected) {
  GraspCheckOptions options;
  options.cube_slot = 4;
  EXPECT_THROW(PlanGraspCheck(DefaultWorld(), options), std::invalid_argument);
}

}  // namespace
}  // namespace wiser::tasks
