#include "tasks/grasp_check.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <utility>

#include <gtest/gtest.h>

#include "tests/support/test_world.h"

namespace wiser::tasks {
namespace {

std::shared_ptr<const scenes::World> DefaultWorld() { return testing::DefaultTestWorld(); }

std::shared_ptr<const scenes::World> WorldWithPhysics(int version) {
  scenes::SceneDescription d = scenes::DefaultSceneDescription(testing::TestAssetDir());
  d.physics = scenes::PhysicsOptions::ForVersion(version);
  return scenes::World::Build(d);
}

// The acceptance test of the physics, in every version: close on the cube in
// slot 1, lift 8 cm, carry 20 cm sideways, hold 3 s, lower, open. The bounds
// are the check's own; the margins measured are in docs/simulation.md.
class GraspCheckInVersion : public ::testing::TestWithParam<int> {};

TEST_P(GraspCheckInVersion, HeldCubeFollowsTheHandAndIsReleasedOntoTheTable) {
  const auto world = WorldWithPhysics(GetParam());
  scenes::Simulation sim(world);
  const GraspCheckOptions options;
  const GraspCheckResult r = RunGraspCheck(sim, world, options);
  EXPECT_TRUE(r.passed) << FormatGraspCheck(r, options);
  EXPECT_LE(r.max_slip_m, 0.001);  // measured: 0.47 mm (v1), 0.32 mm (v2)
  EXPECT_LE(r.max_other_motion_m, 0.001);
  EXPECT_GT(r.lift_height_m, 0.075);
  EXPECT_GT(r.carried_m, 0.19);
  EXPECT_NEAR(r.final_height_m, scenes::kCubeZ, 0.002);
  // The grip is the PD's squeeze: about kp * (0.02 m - 0 m) per finger.
  EXPECT_NEAR(r.grip_force_N, 19.0, 0.5);
  EXPECT_NEAR(r.finger_gap_m, 0.0381, 0.0005);
}

INSTANTIATE_TEST_SUITE_P(Physics, GraspCheckInVersion, ::testing::Values(1, 2),
                         [](const auto& info) { return "v" + std::to_string(info.param); });

// Version 2's sleeping cubes: all four start asleep at their resting height,
// carrying their weight on the table; the one the hand comes for wakes and
// is carried; the untouched ones never move at all.
TEST(GraspCheck, UntouchedCubesSleepAndTheGraspedOneWakes) {
  const auto world = WorldWithPhysics(2);
  scenes::Simulation sim(world);
  sim.Reset();
  const auto asleep0 = sim.SleepingCubes();
  const auto poses0 = sim.CubePoses();
  const double weight = scenes::kCubeDensity * std::pow(scenes::kCubeEdge, 3) * 9.81;
  for (int c = 0; c < scenes::kNumCubes; ++c) {
    EXPECT_TRUE(asleep0[c]) << "cube " << c;
    EXPECT_NEAR(poses0[c].translation().z(), 0.02 - weight / (9 * 2000.0), 1e-12);
    EXPECT_NEAR(sim.Contacts().cube_table_normal_N[c], weight, 1e-9) << "cube " << c;
  }
  GraspCheckOptions options;
  options.cube_slot = 0;
  const std::vector<GraspCheckStep> plan = PlanGraspCheck(world, options);
  bool woke = false;
  for (const GraspCheckStep& step : plan) {
    sim.Step(step.action);
    const auto asleep = sim.SleepingCubes();
    if (step.phase == GraspPhase::kHold) EXPECT_FALSE(asleep[0]);
    woke = woke || !asleep[0];
    // Cube 3 is never approached (cube 0 is carried towards cube 1).
    EXPECT_TRUE(asleep[3]);
  }
  EXPECT_TRUE(woke);
  const auto poses = sim.CubePoses();
  EXPECT_EQ(poses[3].translation(), poses0[3].translation());
  EXPECT_EQ(poses[3].linear(), poses0[3].linear());
  // When the arm has gone back to its reset pose the released cube, at rest,
  // falls asleep again.
  std::vector<double> retract(scenes::kResetJoints.begin(), scenes::kResetJoints.begin() + 7);
  retract.push_back(1.0);
  for (int i = 0; i < 20; ++i) sim.Step(retract);
  EXPECT_TRUE(sim.SleepingCubes()[0]);
}

// The exact state after the first 120 steps of the grasp check, per version.
// Version 1's value is the one every log made before version 2 was recorded
// with (the committed v1 run fixture replays against the same code); a
// change here means logs of that version no longer verify.
TEST(GraspCheck, EachPhysicsVersionIsPinnedBitwise) {
  for (const auto& [version, hash] : std::vector<std::pair<int, std::uint64_t>>{
           {1, 0x880678f0d76bd8eeull}, {2, 0x1be642161bce10a2ull}}) {
    const auto world = WorldWithPhysics(version);
    scenes::Simulation sim(world);
    std::vector<GraspCheckStep> plan = PlanGraspCheck(world);
    plan.resize(scenes::kEpisodeSteps);
    sim.Reset();
    for (const GraspCheckStep& step : plan) sim.Step(step.action);
    EXPECT_EQ(sim.StateHash(), hash)
        << "physics version " << version << ": got 0x" << std::hex << sim.StateHash();
  }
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
