#include "tasks/rollout.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tasks/expert.h"
#include "tasks/scene_setup.h"
#include "tests/support/test_world.h"

namespace wiser::tasks {
namespace {

using Actions = std::vector<std::vector<double>>;

// Hands out a fixed plan `chunk` rows at a time and logs every call.
class ChunkedSource : public ActionSource {
 public:
  ChunkedSource(Actions plan, int chunk, std::vector<std::string>* log)
      : plan_(std::move(plan)), chunk_(chunk), log_(*log) {}
  void Begin(const scenes::JointVector&, const scenes::Simulation&) override {
    log_.push_back("begin");
  }
  Actions Next(int step, int max_rows, const scenes::Simulation&) override {
    log_.push_back("next " + std::to_string(step) + " max " + std::to_string(max_rows));
    const int n = std::min(chunk_, max_rows);
    return Actions(plan_.begin() + step, plan_.begin() + step + n);
  }

 private:
  Actions plan_;
  int chunk_;
  std::vector<std::string>& log_;
};

class LoggingObserver : public RolloutObserver {
 public:
  explicit LoggingObserver(std::vector<std::string>* log) : log_(*log) {}
  void BeforeStep(int step, bool query, const scenes::Simulation&) override {
    log_.push_back("before " + std::to_string(step) + (query ? " query" : ""));
  }
  void AfterStep(int step, const std::vector<double>&, const scenes::Simulation&,
                 const StepMetrics&) override {
    log_.push_back("after " + std::to_string(step));
  }

 private:
  std::vector<std::string>& log_;
};

Actions ExpertPlan(const std::shared_ptr<const scenes::World>& world, scenes::Simulation& sim) {
  const scenes::JointVector start(scenes::kResetJoints);
  sim.Reset(start);
  return PlanExpert(world, 1, 2, start, sim.CubePoses()[1].translation());
}

// The rollout is the hand-written loop (reset, step, metrics): same state
// bytes and metrics, whatever the chunk size.
TEST(Rollout, MatchesTheHandWrittenLoopBitwise) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  const Actions plan = ExpertPlan(world, sim);
  sim.Reset(scenes::JointVector(scenes::kResetJoints));
  EpisodeMetricsAccumulator expected(1, 2);
  for (const auto& action : plan) {
    sim.Step(action);
    expected.Add(MetricInputFrom(sim));
  }
  const std::string expected_state = sim.StateBytes();
  for (const int chunk : {1, 7, scenes::kEpisodeSteps}) {
    std::vector<std::string> log;
    ChunkedSource source(plan, chunk, &log);
    Rollout rollout(sim, 1, 2);
    rollout.Run(scenes::JointVector(scenes::kResetJoints), scenes::kEpisodeSteps, source);
    EXPECT_EQ(sim.StateBytes(), expected_state) << "chunk " << chunk;
    EXPECT_EQ(rollout.metrics().steps, expected.result().steps);
    EXPECT_EQ(rollout.metrics().success, expected.result().success);
    EXPECT_EQ(rollout.metrics().cube_to_goal_m, expected.result().cube_to_goal_m);
    EXPECT_EQ(rollout.metrics().first_grasp_step, expected.result().first_grasp_step);
  }
}

// Reset() and Step() are Run()'s halves: the same actions give the same
// states and metrics; Step() before Reset() and a second Reset() are refused.
TEST(Rollout, StepwiseMatchesRunBitwise) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  const Actions plan = ExpertPlan(world, sim);
  FixedActions fixed(plan);
  Rollout closed(sim, 1, 2);
  closed.Run(scenes::JointVector(scenes::kResetJoints), scenes::kEpisodeSteps, fixed);
  const std::string expected_state = sim.StateBytes();
  const EpisodeMetrics expected = closed.metrics();

  Rollout open(sim, 1, 2);
  EXPECT_THROW(open.Step(plan[0]), std::logic_error);
  open.Reset(scenes::JointVector(scenes::kResetJoints));
  EXPECT_THROW(open.Reset(scenes::JointVector(scenes::kResetJoints)), std::logic_error);
  for (const auto& action : plan) {
    const StepMetrics& m = open.Step(action);
    EXPECT_EQ(&m, &open.metrics().per_step.back());
  }
  EXPECT_EQ(open.steps(), scenes::kEpisodeSteps);
  EXPECT_EQ(sim.StateBytes(), expected_state);
  EXPECT_EQ(open.metrics().success, expected.success);
  EXPECT_EQ(open.metrics().grasp, expected.grasp);
  EXPECT_EQ(open.metrics().cube_to_goal_m, expected.cube_to_goal_m);
  EXPECT_EQ(open.metrics().first_grasp_step, expected.first_grasp_step);
}

// Observers see the state before the step (and whether the source is asked),
// the source is asked only when its rows are used up, then the step's
// AfterStep follows.
TEST(Rollout, CallsSourceAndObserversInOrder) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  const Actions plan = ExpertPlan(world, sim);
  std::vector<std::string> log;
  ChunkedSource source(plan, 2, &log);
  LoggingObserver observer(&log);
  Rollout rollout(sim, 1, 2);
  rollout.Run(scenes::JointVector(scenes::kResetJoints), 3, source, {&observer});
  EXPECT_THAT(
      log, ::testing::ElementsAre("begin", "before 0 query", "next 0 max 3", "after 0", "before 1",
                                  "after 1", "before 2 query", "next 2 max 1", "after 2"));
  EXPECT_EQ(rollout.metrics().steps, 3);
  EXPECT_EQ(rollout.metrics().per_step.size(), 3u);
}

TEST(Rollout, RejectsNoRowsAndTooManyRows) {
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  const Actions plan = ExpertPlan(world, sim);
  {
    FixedActions too_many(plan);
    Rollout rollout(sim, 1, 2);
    EXPECT_THAT([&] { rollout.Run(scenes::JointVector(scenes::kResetJoints), 4, too_many); },
                ::testing::ThrowsMessage<std::logic_error>(::testing::StrEq(
                    "rollout: the action source returned 120 rows at step 0; valid: 1..4")));
  }
  {
    FixedActions none(Actions{});
    Rollout rollout(sim, 1, 2);
    EXPECT_THAT([&] { rollout.Run(scenes::JointVector(scenes::kResetJoints), 4, none); },
                ::testing::ThrowsMessage<std::logic_error>(::testing::StrEq(
                    "rollout: the action source returned 0 rows at step 0; valid: 1..4")));
  }
  {
    FixedActions few(Actions(plan.begin(), plan.begin() + 2));
    Rollout rollout(sim, 1, 2);
    EXPECT_THAT([&] { rollout.Run(scenes::JointVector(scenes::kResetJoints), 4, few); },
                ::testing::ThrowsMessage<std::logic_error>(
                    ::testing::HasSubstr("rollout: fixed actions asked again at step 2")));
    EXPECT_EQ(rollout.metrics().steps, 2);  // the steps taken before the failure
  }
}

// A physics failure reaches the source with its step; the source may replace
// the exception, otherwise the physics' own propagates.
TEST(Rollout, ReportsPhysicsFailuresToTheSource) {
  class Failing : public ActionSource {
   public:
    explicit Failing(bool replace) : replace_(replace) {}
    Actions Next(int step, int, const scenes::Simulation&) override {
      return {step == 1 ? std::vector<double>(7, 0.0) : std::vector<double>(8, 0.0)};
    }
    void OnStepFailed(int step, const std::exception& error) override {
      failed_step = step;
      if (replace_) throw std::runtime_error("step " + std::to_string(step) + ": " + error.what());
    }
    int failed_step = -1;

   private:
    bool replace_;
  };
  const auto world = testing::DefaultTestWorld();
  scenes::Simulation sim(world);
  Failing replacing(true), passing(false);
  Rollout a(sim, 0, 0), b(sim, 0, 0);
  EXPECT_THAT([&] { a.Run(scenes::JointVector(scenes::kResetJoints), 3, replacing); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  ::testing::StartsWith("step 1: action: got 7 numbers; valid: 8")));
  EXPECT_EQ(replacing.failed_step, 1);
  EXPECT_THROW(b.Run(scenes::JointVector(scenes::kResetJoints), 3, passing), std::invalid_argument);
  EXPECT_EQ(passing.failed_step, 1);
  EXPECT_EQ(b.metrics().steps, 1);
}

// BuildWorld is DescribeScene plus the options; unset options keep the
// description's defaults.
TEST(BuildWorld, AppliesTheOptionsToTheSceneDescription) {
  const Catalog catalog = LoadCatalog(BundledCatalogPath());
  const Scene& scene = catalog.scenes.front();
  const std::string cache = testing::TestAssetDir() + "/pictures";
  WorldOptions options;
  options.picture_cache = cache;
  const auto plain = BuildWorld(scene, options);
  const scenes::SceneDescription described = DescribeScene(scene, cache);
  EXPECT_EQ(plain->description().wrist_width, described.wrist_width);
  EXPECT_EQ(plain->description().wrist_height, described.wrist_height);
  EXPECT_EQ(plain->description().physics.Canonical(), described.physics.Canonical());
  ASSERT_EQ(plain->description().pictures.size(), described.pictures.size());
  for (size_t i = 0; i < described.pictures.size(); ++i) {
    EXPECT_EQ(plain->description().pictures[i].name, described.pictures[i].name);
  }
  options.wrist_size = 64;
  options.physics = scenes::PhysicsOptions::ForVersion(1);
  const auto chosen = BuildWorld(scene, options);
  EXPECT_EQ(chosen->description().wrist_width, 64);
  EXPECT_EQ(chosen->description().wrist_height, 64);
  EXPECT_EQ(chosen->description().physics.version, 1);
  EXPECT_EQ(chosen->wrist_camera().width, 64);
}

}  // namespace
}  // namespace wiser::tasks
