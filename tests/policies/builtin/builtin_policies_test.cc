// The built-in policies: proposal library and KNN, planner pieces (keyframes,
// prompt decomposition, gating, softmax and tie-break), the offline scoring
// backends, clip composition, the baselines, and a few whole episodes through
// the episode runner.
#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "benchmark/cli/builtin_policy_flags.h"
#include "benchmark/episode_runner.h"
#include "policies/builtin/baselines.h"
#include "policies/builtin/demo_library.h"
#include "policies/builtin/gwm_mpc_policy.h"
#include "policies/scoring/offline_backends.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/expert.h"
#include "tasks/scene_setup.h"
#include "tests/support/test_world.h"

namespace wiser::policies {
namespace {

std::string PictureCache() { return testing::TestAssetDir() + "/pictures"; }

// Worlds of catalog scenes as the commands build them, pictures in the test cache.
tasks::WorldOptions TestWorldOptions() {
  tasks::WorldOptions options;
  options.picture_cache = PictureCache();
  return options;
}

const tasks::Catalog& Catalog() {
  static const tasks::Catalog catalog = tasks::LoadCatalog(tasks::BundledCatalogPath());
  return catalog;
}

// One cache for the whole binary (CTest runs it as one process), so each
// library is recorded once.
DemoLibraryCache& Libraries() {
  static DemoLibraryCache cache(Catalog(), PictureCache(), scenes::kLatestPhysicsVersion);
  return cache;
}

std::shared_ptr<const DemoLibrary> TrainLibrary() {
  return Libraries().Get(tasks::Split::kTrain, Catalog().CategoryNames()[0]);
}

LibraryProvider TrainProvider() {
  return {[](const tasks::Task&) { return TrainLibrary(); }, "train/first"};
}

LibraryProvider SceneProvider() {
  return {[](const tasks::Task& t) { return Libraries().Get(t.id.split, t.id.category); },
          "evaluated scene"};
}

scenes::JointVector Filled(double v) {
  scenes::JointVector q;
  q.fill(v);
  return q;
}

// An episode whose states have every joint equal to values[t] (the last value
// is the state after the last action) and whose action t is all t.
LibraryEpisode SyntheticEpisode(int motion, const std::vector<double>& values) {
  LibraryEpisode e;
  e.task = tasks::TaskId{tasks::Split::kTrain, "synthetic", motion};
  e.instruction = "synthetic " + std::to_string(motion);
  for (double v : values) e.joints.push_back(Filled(v));
  for (size_t t = 0; t + 1 < values.size(); ++t) {
    e.actions.push_back(std::vector<double>(scenes::kActionSize, static_cast<double>(t)));
  }
  return e;
}

// A simulator and renderer of one catalog scene, for planner tests.
struct SceneFixture {
  explicit SceneFixture(const tasks::TaskId& id)
      : task(&Catalog().Find(id)),
        world(tasks::BuildWorld(Catalog().Find(id.split, id.category), TestWorldOptions())),
        sim(world),
        renderer(world->visuals()) {
    sim.Reset();
    context.task = task;
    context.seed = 7;
    context.sim = &sim;
    context.world = world;
  }
  Observation Observe(int step, bool render) {
    Observation obs;
    obs.step = step;
    obs.episode = &context;
    obs.joint_positions = sim.Robot().q;
    if (render) {
      obs.main_rgb =
          renderer.Render(world->main_camera(), world->X_WMainCamera(), sim.VisualPoses(), {}).rgb;
      obs.first_rgb = obs.main_rgb;
    }
    return obs;
  }
  const tasks::Task* task;
  std::shared_ptr<const scenes::World> world;
  scenes::Simulation sim;
  scenes::Renderer renderer;
  EpisodeContext context;
};

// Episode and frame exactly; distances to 1e-12 (Nearest subtracts states
// scaled in advance, Distance scales the difference: the roundings differ).
void ExpectMatch(const LibraryMatch& m, int episode, int frame, double distance) {
  EXPECT_EQ(m.episode, episode);
  EXPECT_EQ(m.frame, frame);
  EXPECT_NEAR(m.distance, distance, 1e-12);
}

MpcOptions NoClips() {
  MpcOptions o;
  o.render_clips = false;
  return o;
}

// ---------------------------------------------------------------- library

TEST(DemoLibrary, StandardScalerAndDistanceAreExact) {
  // Matchable frames hold 0, 2, 4, 6 (the final states 2 and 6 are not
  // fitted): mean 3, population variance 5.
  const DemoLibrary library({SyntheticEpisode(0, {0, 2, 2}), SyntheticEpisode(1, {4, 6, 6})},
                            nullptr, "synthetic");
  for (int j = 0; j < scenes::kNumJoints; ++j) {
    EXPECT_DOUBLE_EQ(library.mean()[j], 3.0);
    EXPECT_DOUBLE_EQ(library.scale()[j], std::sqrt(5.0));
  }
  // Mean over joints of ((a - b) / sqrt(5))^2 = (a - b)^2 / 5.
  EXPECT_DOUBLE_EQ(library.Distance(Filled(1), Filled(0)), 0.2);
  EXPECT_DOUBLE_EQ(library.Distance(Filled(1), Filled(4)), 1.8);
}

TEST(DemoLibrary, ConstantJointsKeepScaleOne) {
  LibraryEpisode e = SyntheticEpisode(0, {0, 2, 4, 6, 6});
  for (auto& q : e.joints) {
    for (int j = 1; j < scenes::kNumJoints; ++j) q[j] = 0.3;
  }
  const DemoLibrary library({e}, nullptr, "synthetic");
  EXPECT_DOUBLE_EQ(library.scale()[1], 1.0);
  EXPECT_DOUBLE_EQ(library.mean()[1], 0.3);
  scenes::JointVector a = e.joints[0], b = e.joints[0];
  b[1] += 1.0;
  EXPECT_DOUBLE_EQ(library.Distance(a, b), 1.0 / 9.0);
}

TEST(DemoLibrary, NearestKeepsTheBestFramePerEpisodeAndDropsFarOnes) {
  // Episode 0 holds 0, 0, 2; episode 1 holds 4, 6 (then their final states).
  const DemoLibrary library({SyntheticEpisode(0, {0, 0, 2, 2}), SyntheticEpisode(1, {4, 6, 6})},
                            nullptr, "synthetic");
  const auto d = [&](double x, double v) { return library.Distance(Filled(x), Filled(v)); };
  // x = 0.5: episode 0's frames 0 and 1 tie exactly (the earliest wins);
  // episode 1 is best at frame 0 (value 4).
  ASSERT_LT(d(0.5, 0), 0.2);
  ASSERT_GT(d(0.5, 4), 0.2);
  const auto near = library.Nearest(Filled(0.5), 12, 0.2);
  ASSERT_EQ(near.size(), 1u);
  ExpectMatch(near[0], 0, 0, d(0.5, 0));
  // Nothing within the cut: fall back to all k, nearest first.
  const auto fallback = library.Nearest(Filled(0.5), 12, 0.01);
  ASSERT_EQ(fallback.size(), 2u);
  ExpectMatch(fallback[0], 0, 0, d(0.5, 0));
  ExpectMatch(fallback[1], 1, 0, d(0.5, 4));
  // k cuts before the distance filter.
  ASSERT_EQ(library.Nearest(Filled(0.5), 1, 0.01).size(), 1u);
  // x = 5.2: episode 1 first (frame 1, value 6), then episode 0 at frame 2.
  const auto other = library.Nearest(Filled(5.2), 2, 100.0);
  ASSERT_EQ(other.size(), 2u);
  ExpectMatch(other[0], 1, 1, d(5.2, 6));
  ExpectMatch(other[1], 0, 2, d(5.2, 2));
  ExpectMatch(library.NearestInEpisode(Filled(5.2), 0), 0, 2, d(5.2, 2));
  EXPECT_THROW(library.Nearest(Filled(0), 0, 1.0), std::invalid_argument);
  EXPECT_THROW(library.NearestInEpisode(Filled(0), 2), std::out_of_range);
}

TEST(DemoLibrary, RejectsInconsistentEpisodes) {
  LibraryEpisode e = SyntheticEpisode(0, {0, 1, 2});
  e.joints.pop_back();
  try {
    DemoLibrary({e}, nullptr, "bad");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("2 joint states for 2 actions; valid: actions + 1"),
              std::string::npos)
        << ex.what();
  }
  EXPECT_THROW(DemoLibrary({}, nullptr, "empty"), std::invalid_argument);
}

TEST(DemoLibrary, CandidatesArePaddedWithTheLastAction) {
  const LibraryEpisode e = SyntheticEpisode(0, {0, 1, 2, 2});  // actions 0, 1, 2
  const auto a = CandidateActions(e, 1, 4);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a[0][0], 1);
  EXPECT_EQ(a[1][0], 2);
  EXPECT_EQ(a[3][0], 2);
  EXPECT_EQ(e.JointsAt(99)[0], 2);  // the state after the last action
  EXPECT_EQ(e.JointsAt(-3)[0], 0);
}

TEST(DemoLibrary, RecordsTheTwelveCleanMotions) {
  const auto library = TrainLibrary();
  ASSERT_EQ(library->size(), 12);
  for (int i = 0; i < 12; ++i) {
    const LibraryEpisode& e = library->episodes()[i];
    EXPECT_EQ(e.motion(), i);
    EXPECT_EQ(e.frames(), scenes::kEpisodeSteps);
    EXPECT_EQ(e.joints.size(), static_cast<size_t>(scenes::kEpisodeSteps + 1));
    EXPECT_EQ(e.visual_poses.size(), e.joints.size());
    EXPECT_EQ(e.joints[0], scenes::JointVector(scenes::kResetJoints));
    EXPECT_EQ(library->FindMotion(i), i);
  }
  // Every episode starts at the reset pose: all 12 match frame 0 exactly.
  const auto near = library->Nearest(scenes::JointVector(scenes::kResetJoints), 12, 0.04);
  ASSERT_EQ(near.size(), 12u);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(near[i], (LibraryMatch{i, 0, 0.0}));  // exact
}

// A planner run with --physics-version 1 plans from demonstrations simulated
// in version 1: a fresh version-1 simulator stepping the recorded actions
// reproduces the library's states bitwise, and they differ from version 2's.
TEST(DemoLibrary, RecordsWithTheRunsPhysicsVersion) {
  const tasks::Scene& scene = Catalog().Find(tasks::Split::kTrain, Catalog().CategoryNames()[0]);
  const auto v1 = DemoLibrary::Record(scene, PictureCache(), 1);
  EXPECT_EQ(v1->world()->description().physics.Canonical(),
            scenes::PhysicsOptions::ForVersion(1).Canonical());
  tasks::WorldOptions options = TestWorldOptions();
  options.physics = scenes::PhysicsOptions::ForVersion(1);
  scenes::Simulation sim(tasks::BuildWorld(scene, options));
  const auto v2 = TrainLibrary();
  ASSERT_EQ(v1->size(), v2->size());
  for (const int i : {0, 7}) {
    const LibraryEpisode& e = v1->episodes()[i];
    sim.Reset(scenes::JointVector(scenes::kResetJoints));
    for (int t = 0; t < e.frames(); ++t) {
      ASSERT_EQ(sim.Robot().q, e.joints[t]) << e.task.ToString() << " frame " << t;
      sim.Step(e.actions[t]);
    }
    EXPECT_EQ(sim.Robot().q, e.joints.back()) << e.task.ToString();
    EXPECT_NE(e.joints.back(), v2->episodes()[i].joints.back()) << e.task.ToString();
  }
}

// ---------------------------------------------------------------- planner pieces

TEST(Planner, KeyframeOffsets) {
  EXPECT_EQ(KeyframeOffsets(60, 6), (std::vector<int>{0, 11, 23, 35, 47, 59}));
  EXPECT_EQ(KeyframeOffsets(30, 2), (std::vector<int>{0, 29}));
  EXPECT_EQ(KeyframeOffsets(65, 4), (std::vector<int>{0, 21, 42, 64}));
  EXPECT_EQ(KeyframeOffsets(90, 10), (std::vector<int>{0, 9, 19, 29, 39, 49, 59, 69, 79, 89}));
  EXPECT_EQ(KeyframeOffsets(45, 8), (std::vector<int>{0, 6, 12, 18, 25, 31, 37, 44}));
  EXPECT_THROW(KeyframeOffsets(60, 1), std::invalid_argument);
  EXPECT_THROW(KeyframeOffsets(4, 5), std::invalid_argument);
}

TEST(Planner, DecomposesEveryCatalogInstruction) {
  int positional = 0, colour = 0;
  for (const tasks::Scene& scene : Catalog().scenes) {
    for (const tasks::Task& t : scene.tasks) {
      const SubTaskPrompts p = DecomposeInstruction(t.instruction);
      const auto strip = [](std::string s) { return s.rfind("the ", 0) == 0 ? s.substr(4) : s; };
      EXPECT_EQ(p.cube, strip(t.cube_phrase)) << t.instruction;
      EXPECT_EQ(p.picture, strip(t.picture_phrase)) << t.instruction;
      EXPECT_EQ(p.pick, "Pick up the " + p.cube + " from the table");
      EXPECT_EQ(p.place, "Place the grasped object to the " + p.picture + " on the table");
      (t.cube_by_colour ? colour : positional) += 1;
    }
  }
  EXPECT_EQ(colour, 288);
  EXPECT_EQ(positional, 288);
  const SubTaskPrompts p = DecomposeInstruction(
      "Pick up the cube with no neighbour on its left and place it onto the Australian animal "
      "that carries its baby in a pouch.");
  EXPECT_EQ(p.pick, "Pick up the cube with no neighbour on its left from the table");
  EXPECT_EQ(p.place,
            "Place the grasped object to the Australian animal that carries its baby in a pouch "
            "on the table");
  EXPECT_EQ(
      DecomposeInstruction("Pick up the red cube and place it onto the image of a giraffe.").pick,
      "Pick up the red cube from the table");
  try {
    DecomposeInstruction("Move the red cube.");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'Move the red cube.' does not follow the template"),
              std::string::npos)
        << e.what();
  }
}

TEST(Planner, GatesOnTheLastFingerJoint) {
  scenes::JointVector q(scenes::kResetJoints);
  EXPECT_EQ(GatePhase(q, 0.02), Phase::kPick);
  q[8] = 0.02;
  EXPECT_EQ(GatePhase(q, 0.02), Phase::kPick);
  q[8] = 0.0199;
  EXPECT_EQ(GatePhase(q, 0.02), Phase::kPlace);
  q[7] = 0.0;  // only the last finger joint counts
  q[8] = 0.03;
  EXPECT_EQ(GatePhase(q, 0.02), Phase::kPick);
}

TEST(Planner, SoftmaxAndArgmax) {
  const auto p = Softmax({0.0, std::log(2.0)}, 1.0);
  EXPECT_NEAR(p[0], 1.0 / 3, 1e-15);
  EXPECT_NEAR(p[1], 2.0 / 3, 1e-15);
  const auto cold = Softmax({0.0, std::log(2.0)}, 0.5);  // 1 : 4
  EXPECT_NEAR(cold[1], 0.8, 1e-15);
  const auto big = Softmax({1000.0, 1000.0}, 1.0);  // stable
  EXPECT_EQ(big[0], 0.5);
  EXPECT_THROW(Softmax({0.0}, 0.0), std::invalid_argument);
  EXPECT_THROW(Softmax({NAN}, 1.0), std::invalid_argument);

  std::mt19937_64 rng(1), untouched(1);
  EXPECT_EQ(ArgmaxBreakingTies({0.1, 0.7, 0.2}, rng), 1);
  EXPECT_EQ(rng(), untouched());  // no tie: the generator did not advance
  // Ties: the same seed picks the same one; seeds reach every tied index and
  // never a lower value.
  std::set<int> picked;
  for (std::uint64_t seed = 0; seed < 64; ++seed) {
    std::mt19937_64 a(seed), b(seed);
    const int i = ArgmaxBreakingTies({0.25, 0.1, 0.25, 0.25, 0.15}, a);
    EXPECT_EQ(i, ArgmaxBreakingTies({0.25, 0.1, 0.25, 0.25, 0.15}, b));
    picked.insert(i);
  }
  EXPECT_EQ(picked, (std::set<int>{0, 2, 3}));
  EXPECT_THROW(ArgmaxBreakingTies({}, rng), std::invalid_argument);
}

TEST(Planner, OptionsAreValidatedWithClearMessages) {
  MpcOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.keyframes = 70;
  try {
    o.Validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "gwm-mpc: keyframes 70 is invalid; valid: 2..horizon (60)");
  }
  o = MpcOptions{};
  o.temperature = 0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  EXPECT_EQ(ParseMpcVariant("gt-mpc"), MpcVariant::kGtMpc);
  try {
    ParseMpcVariant("gwm");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown MPC variant 'gwm'; valid: gwm-mpc, mpc-no-gwm, gt-mpc");
  }
}

// ---------------------------------------------------------------- backends and clips

TEST(Oracle, PicksTheRightCubeThenTheRightPicture) {
  const tasks::Split test = tasks::Split::kTest, train = tasks::Split::kTrain;
  for (const tasks::TaskId& id :
       {tasks::TaskId{test, "animal", 0}, tasks::TaskId{test, "animal", 5},
        tasks::TaskId{test, "fruit", 10}, tasks::TaskId{train, "number", 7}}) {
    SCOPED_TRACE(id.ToString());
    SceneFixture f(id);
    GwmMpcPolicy policy(MpcVariant::kGwmMpc, NoClips(), TrainProvider(),
                        std::make_unique<OracleBackend>());
    EXPECT_EQ(policy.Start().parameters["privileged"], true);
    policy.BeginEpisode(f.context);
    const MpcPlan pick = policy.Plan(f.Observe(0, false));
    EXPECT_EQ(pick.phase, Phase::kPick);
    ASSERT_EQ(pick.matches.size(), 12u);
    const int chosen = policy.library()->episodes()[pick.matches[pick.chosen].episode].motion();
    EXPECT_EQ(chosen / 3, id.cube_slot());
    ASSERT_EQ(pick.actions.size(), 59u);  // candidate actions 1..59
    // Holding the cube after lifting it (the expert's first 60 steps): the
    // place phase, and the motion to the right picture wins.
    const auto plan = tasks::PlanExpert(f.world, id.cube_slot(), id.picture_slot(), f.sim.Robot().q,
                                        f.sim.CubePoses()[id.cube_slot()].translation());
    for (int s = 0; s < 60; ++s) f.sim.Step(plan[s]);
    const MpcPlan place = policy.Plan(f.Observe(60, false));
    EXPECT_EQ(place.phase, Phase::kPlace);
    EXPECT_EQ(policy.library()->episodes()[place.matches[place.chosen].episode].motion(), id.index);
  }
}

TEST(Oracle, NeedsSimulatorTruth) {
  OracleBackend oracle;
  ScoringRequest request;
  request.candidates.resize(1);
  try {
    oracle.Score(request);
    FAIL() << "no exception";
  } catch (const PolicyError& e) {
    EXPECT_EQ(e.reason(), ErrorReason::kPolicyFailed);
    EXPECT_NE(std::string(e.what()).find("no simulator truth"), std::string::npos);
  }
  EXPECT_EQ(oracle.Describe()["privileged"], true);
  UniformBackend uniform;
  EXPECT_EQ(uniform.Score(request).scores, (std::vector<double>{0.0}));
  EXPECT_EQ(uniform.Describe()["privileged"], false);
}

bool IsBlack(const scenes::ImageRgb8& image, int x, int y) {
  const size_t i = (static_cast<size_t>(y) * image.width + x) * 3;
  return image.data[i] == 0 && image.data[i + 1] == 0 && image.data[i + 2] == 0;
}

double BlackFraction(const scenes::ImageRgb8& image) {
  size_t black = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) black += IsBlack(image, x, y);
  }
  return static_cast<double>(black) / (static_cast<double>(image.width) * image.height);
}

TEST(Clips, RenderedActionClipsStartWithTheCurrentFrame) {
  SceneFixture f({tasks::Split::kTest, "animal", 4});
  GwmMpcPolicy policy(MpcVariant::kGwmMpc, MpcOptions{}, TrainProvider(),
                      std::make_unique<UniformBackend>());
  const PolicyInfo info = policy.Start();
  EXPECT_EQ(info.replan_steps, 20);
  EXPECT_TRUE(info.observations.first_image);
  EXPECT_EQ(info.parameters["privileged"], false);
  EXPECT_EQ(info.parameters["backend"]["backend"], "uniform");
  EXPECT_EQ(info.parameters["planner"]["keyframe_offsets"],
            nlohmann::json({0, 11, 23, 35, 47, 59}));
  policy.BeginEpisode(f.context);
  const Observation obs = f.Observe(0, true);
  const MpcPlan plan = policy.Plan(obs);
  EXPECT_EQ(plan.request.pick_prompt,
            "Pick up the left one of the two middle cubes from the table");
  EXPECT_EQ(plan.request.place_prompt,
            "Place the grasped object to the image of a penguin on the table");
  EXPECT_NEAR(plan.request.intrinsics(0, 0), 325.27, 0.01);
  EXPECT_EQ(plan.request.intrinsics(0, 2), 224);
  EXPECT_EQ(plan.request.intrinsics(1, 2), 112);
  ASSERT_EQ(plan.request.candidates.size(), 12u);
  for (const ScoringCandidate& c : plan.request.candidates) {
    EXPECT_EQ(c.keyframe_offsets, (std::vector<int>{0, 11, 23, 35, 47, 59}));
    ASSERT_EQ(c.clip.size(), 6u);
    ASSERT_EQ(c.keyframe_joints.size(), 6u);
    ASSERT_EQ(c.keyframe_gripper.size(), 6u);
    EXPECT_EQ(c.keyframe_gripper[0], 1.0);   // open while reaching
    EXPECT_EQ(c.keyframe_gripper[5], -1.0);  // closed on the cube by step 59
    EXPECT_TRUE(c.clip[0] == obs.main_rgb);
    for (int j = 1; j < 6; ++j) {
      EXPECT_EQ(c.clip[j].width, 448);
      EXPECT_EQ(c.clip[j].height, 224);
      EXPECT_TRUE(IsBlack(c.clip[j], 0, 0));
      EXPECT_TRUE(IsBlack(c.clip[j], 447, 223));
      const double black = BlackFraction(c.clip[j]);
      EXPECT_GT(black, 0.5);   // only the robot is drawn
      EXPECT_LT(black, 0.99);  // and it is drawn
    }
  }
  // Motions to the same cube are identical for the first 60 steps; motions to
  // different cubes differ by the last keyframe.
  EXPECT_TRUE(plan.request.candidates[0].clip[5] == plan.request.candidates[1].clip[5]);
  EXPECT_FALSE(plan.request.candidates[0].clip[5] == plan.request.candidates[3].clip[5]);
}

TEST(Clips, GroundTruthClipsAreTheDemonstrationFrames) {
  SceneFixture f({tasks::Split::kTest, "animal", 4});
  GwmMpcPolicy policy(MpcVariant::kGtMpc, MpcOptions{}, SceneProvider(),
                      std::make_unique<UniformBackend>());
  policy.BeginEpisode(f.context);
  EXPECT_EQ(policy.library()->name(), "test/animal");
  const Observation obs = f.Observe(0, true);
  const MpcPlan plan = policy.Plan(obs);
  ASSERT_EQ(plan.request.candidates.size(), 12u);
  for (const ScoringCandidate& c : plan.request.candidates) {
    ASSERT_EQ(c.clip.size(), 6u);
    // The demonstration's frame 0 is the same scene at the same reset state.
    EXPECT_TRUE(c.clip[0] == obs.main_rgb);
    for (const auto& image : c.clip) {
      EXPECT_EQ(image.width, 448);
      EXPECT_LT(BlackFraction(image), 0.05);  // the full scene, not robot-only
    }
  }
  EXPECT_FALSE(plan.request.candidates[0].clip[5] == plan.request.candidates[0].clip[0]);
}

TEST(Clips, NotRenderedForABackendThatNeverReadsThem) {
  // The oracle scores keyframe joints: GT-MPC renders nothing for it, and
  // says so in its parameters; a backend that reads clips still gets them.
  const tasks::TaskId id{tasks::Split::kTest, "animal", 5};
  SceneFixture f(id);
  GwmMpcPolicy oracle(MpcVariant::kGtMpc, MpcOptions{}, SceneProvider(),
                      std::make_unique<OracleBackend>());
  const PolicyInfo info = oracle.Start();
  EXPECT_EQ(info.parameters["clips_rendered"], false);
  EXPECT_EQ(info.parameters["planner"]["render_clips"], true);
  oracle.BeginEpisode(f.context);
  const MpcPlan plan = oracle.Plan(f.Observe(0, true));
  ASSERT_EQ(plan.request.candidates.size(), 12u);
  for (const ScoringCandidate& c : plan.request.candidates) {
    EXPECT_TRUE(c.clip.empty());
    EXPECT_EQ(c.keyframe_joints.size(), 6u);
  }
  EXPECT_EQ(oracle.library()->episodes()[plan.matches[plan.chosen].episode].motion() / 3,
            id.cube_slot());
  GwmMpcPolicy uniform(MpcVariant::kGtMpc, MpcOptions{}, SceneProvider(),
                       std::make_unique<UniformBackend>());
  EXPECT_EQ(uniform.Start().parameters["clips_rendered"], true);
}

// A backend that describes itself as a scorer trained here, with weights.
class TrainedHereBackend : public UniformBackend {
 public:
  nlohmann::json Describe() const override {
    return {{"backend", "stand-in"}, {"privileged", false}, {"trained_here", true},
            {"weights", "/some/folder/model.pt"}, {"weights_sha256", "sha256:abc"}};
  }
};

TEST(Planner, ATrainedHereScorerSitsBesideThePapersRowAndPinsItsWeights) {
  GwmMpcPolicy gt(MpcVariant::kGtMpc, MpcOptions{}, SceneProvider(),
                  std::make_unique<TrainedHereBackend>());
  const PolicyInfo info = gt.Start();
  EXPECT_EQ(info.parameters["compares_with"], "GWM ablation");
  EXPECT_EQ(info.weights, (nlohmann::json{{"model.pt", "sha256:abc"}}));
  GwmMpcPolicy gwm(MpcVariant::kGwmMpc, MpcOptions{}, TrainProvider(),
                   std::make_unique<TrainedHereBackend>());
  const PolicyInfo panda = gwm.Start();
  EXPECT_EQ(panda.parameters["compares_with"], "GWM-MPC");
  EXPECT_FALSE(panda.parameters.contains("robot"));
  // The same world model planning from another robot's library is the paper's
  // GWM-MPC-xArm6, an ablation; the run says which robot.
  LibraryProvider xarm6 = TrainProvider();
  xarm6.robot = "xarm6";
  GwmMpcPolicy other(MpcVariant::kGwmMpc, MpcOptions{}, xarm6,
                     std::make_unique<TrainedHereBackend>());
  const PolicyInfo other_info = other.Start();
  EXPECT_EQ(other_info.parameters["compares_with"], "GWM ablation");
  EXPECT_EQ(other_info.parameters["robot"], "xarm6");
  // Other scorers declare no comparison and no weights.
  GwmMpcPolicy uniform(MpcVariant::kGtMpc, MpcOptions{}, SceneProvider(),
                       std::make_unique<UniformBackend>());
  const PolicyInfo plain = uniform.Start();
  EXPECT_FALSE(plain.parameters.contains("compares_with"));
  EXPECT_TRUE(plain.weights.empty());
}

// ---------------------------------------------------------------- baselines

TEST(Baselines, RandomSkillIsDeterministicPerSeed) {
  SceneFixture f({tasks::Split::kTest, "animal", 0});
  RandomSkillPolicy a(TrainProvider()), b(TrainProvider());
  std::set<int> motions;
  for (std::uint64_t seed = 0; seed < 48; ++seed) {
    f.context.seed = seed;
    a.BeginEpisode(f.context);
    b.BeginEpisode(f.context);
    EXPECT_EQ(a.motion(), b.motion());
    motions.insert(a.motion());
  }
  EXPECT_GE(motions.size(), 10u);
  f.context.seed = 3;
  a.BeginEpisode(f.context);
  const LibraryEpisode& e = TrainLibrary()->episodes()[TrainLibrary()->FindMotion(a.motion())];
  EXPECT_EQ(a.Infer(f.Observe(0, false)).actions, e.actions);
  EXPECT_EQ(a.Infer(f.Observe(20, false)).actions.size(), 100u);
  EXPECT_EQ(a.Start().parameters["privileged"], false);
}

TEST(Baselines, InstructionRecallRetrievesTrainTasksAndNotTestTasks) {
  const auto corpus = std::make_shared<const InstructionCorpus>(TrainInstructions(Catalog()));
  ASSERT_EQ(corpus->instructions.size(), 288u);
  const auto index = std::make_shared<const TfidfIndex>(corpus->instructions);
  int right_motion_test = 0, test_tasks = 0;
  for (const tasks::Scene& scene : Catalog().scenes) {
    for (const tasks::Task& t : scene.tasks) {
      const TfidfIndex::Hit hit = index->Best(t.instruction);
      if (scene.split == tasks::Split::kTrain) {
        EXPECT_EQ(corpus->tasks[hit.document], t.id) << t.instruction;
        EXPECT_NEAR(hit.similarity, 1.0, 1e-12);
      } else {
        ++test_tasks;
        right_motion_test += corpus->tasks[hit.document].index == t.id.index;
      }
    }
  }
  // Language as a label: new phrasings recall the right motion rarely.
  EXPECT_LT(right_motion_test, test_tasks / 2) << right_motion_test << " of " << test_tasks;

  SceneFixture f({tasks::Split::kTrain, "animal", 7});
  InstructionRecallPolicy policy(TrainProvider(), corpus, index);
  policy.BeginEpisode(f.context);
  EXPECT_EQ(policy.retrieved(), f.task->id);
  const LibraryEpisode& e = TrainLibrary()->episodes()[TrainLibrary()->FindMotion(7)];
  EXPECT_EQ(policy.Infer(f.Observe(0, false)).actions, e.actions);
  EXPECT_EQ(WordTokens("Pick up the Blue-coloured cube, 2!"),
            (std::vector<std::string>{"pick", "up", "the", "blue", "coloured", "cube", "2"}));
}

TEST(Baselines, CliFactoryValidatesNamesAndCategories) {
  benchmark::BuiltinPolicyFlags flags;
  EXPECT_THROW(flags.Factory("gwm", Catalog(), PictureCache()), benchmark::UsageError);
  flags.options.library_category = "animls";
  try {
    flags.Factory("gwm-mpc", Catalog(), PictureCache());
    FAIL() << "no exception";
  } catch (const benchmark::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--library-category: unknown category 'animls'; valid: "
                                         "country, number, animal"),
              std::string::npos)
        << e.what();
  }
  flags.options.library_category.clear();
  // Shared libraries must be of the run's physics version.
  flags.options.physics_version = 1;
  EXPECT_THROW(flags.Factory("gt-mpc", Catalog(), PictureCache(),
                             std::make_shared<DemoLibraryCache>(Catalog(), PictureCache(), 2)),
               benchmark::UsageError);
  flags.options.physics_version = scenes::kLatestPhysicsVersion;
  flags.options.mpc.horizon = 30;
  EXPECT_EQ(flags.DefaultLabel("gt-mpc"), "GT-MPC (oracle, horizon 30)");
  EXPECT_EQ(flags.DefaultLabel("random-skill"), "random-skill");
}

// ---------------------------------------------------------------- end to end

// One episode through the runner, with the binary's shared libraries (a
// factory from BuiltinPolicyFlags would record its own).
nlohmann::json RunEpisode(MpcVariant variant, std::unique_ptr<ScoringBackend> backend,
                          const tasks::TaskId& id, std::uint64_t seed) {
  GwmMpcPolicy policy(variant, MpcOptions{},
                      variant == MpcVariant::kGtMpc ? SceneProvider() : TrainProvider(),
                      std::move(backend));
  const PolicyInfo info = policy.Start();
  benchmark::RunnerOptions options;
  options.picture_cache = PictureCache();
  options.replan_steps = *info.replan_steps;
  benchmark::EpisodeRunner runner(Catalog(), options);
  benchmark::EpisodeJob job;
  job.task = &Catalog().Find(id);
  job.seed = seed;
  return runner.Run(policy, info, job).ToJson();
}

TEST(EndToEnd, OracleGwmMpcSolvesTestTasks) {
  for (const int index : {0, 7}) {
    const tasks::TaskId id{tasks::Split::kTest, "animal", index};
    const nlohmann::json record =
        RunEpisode(MpcVariant::kGwmMpc, std::make_unique<OracleBackend>(), id, 11);
    EXPECT_EQ(record["outcome"], "success") << id.ToString() << ": " << record["metrics"].dump();
    EXPECT_EQ(record["queries"].size(), 6u);
    EXPECT_EQ(record["queries"][0]["rows"], 59);
    EXPECT_EQ(record["queries"][5]["timing"]["phase"], "place");
  }
}

TEST(EndToEnd, OracleGtMpcSolvesATestTask) {
  const nlohmann::json record = RunEpisode(MpcVariant::kGtMpc, std::make_unique<OracleBackend>(),
                                           {tasks::Split::kTest, "animal", 5}, 3);
  EXPECT_EQ(record["outcome"], "success") << record["metrics"].dump();
}

TEST(EndToEnd, UniformIsDeterministicPerSeed) {
  const tasks::TaskId id{tasks::Split::kTest, "animal", 2};
  const nlohmann::json a =
      RunEpisode(MpcVariant::kMpcNoGwm, std::make_unique<UniformBackend>(), id, 5);
  const nlohmann::json b =
      RunEpisode(MpcVariant::kMpcNoGwm, std::make_unique<UniformBackend>(), id, 5);
  EXPECT_EQ(a["actions"], b["actions"]);
  EXPECT_EQ(a["final_state_hash"], b["final_state_hash"]);
}

}  // namespace
}  // namespace wiser::policies
