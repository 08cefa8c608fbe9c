// The mini backend (LibTorch) on stand-ins for wiser-mini that
// make_mini_stand_in.py scripts with Debian's python3-torch before these tests
// run (the CTest fixture scoring_mini_fixtures; WISER_MINI_FIXTURES names the
// folder). The stand-in's text embedding counts colour words, its clip
// embedding is the mean colour of the last keyframe (see the script), so the
// scores below are exact up to float32 rounding. The action-conditioned
// stand-in (GWM-MPC-AC's contract) embeds the last keyframe's joints and
// gripper command instead, and the planner renders no clips for it.
#include "policies/scoring/mini/mini_backend.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/solid_image.h"
#include <nlohmann/json.hpp>

#include "common/digest.h"
#include "policies/builtin/builtin_registry.h"
#include "policies/builtin/demo_library.h"
#include "policies/builtin/gwm_mpc_policy.h"

namespace wiser::policies {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kPick = "Pick up the red cube from the table";
constexpr const char* kPlace = "Place the grasped object to the blue picture on the table";

std::string Fixture(const std::string& name) {
  const char* folder = std::getenv("WISER_MINI_FIXTURES");
  if (folder == nullptr) {
    throw std::runtime_error(
        "WISER_MINI_FIXTURES is not set: run these tests through ctest, whose fixture "
        "scoring_mini_fixtures writes the stand-in modules");
  }
  return std::string(folder) + "/" + name;
}

// A path as Describe() records it: relative to the source tree when inside it.
std::string Recorded(const std::string& path) {
  const std::string source = std::string(WISER_SOURCE_DIR) + "/";
  return path.rfind(source, 0) == 0 ? path.substr(source.size()) : path;
}

MiniBackend Load(const std::string& name) {
  MiniOptions options;
  options.weights = Fixture(name);
  return MiniBackend(options);
}

using test_support::Solid;

struct Rgb {
  int r, g, b;
};

// One candidate per colour: two grey keyframes, a keyframe of the next
// colour in the list, then its own colour last (only the last one counts).
ScoringRequest MakeRequest(const std::vector<Rgb>& last_colours) {
  ScoringRequest request;
  request.phase = Phase::kPick;
  request.instruction = "Pick up the red cube and place it onto the blue picture";
  request.pick_prompt = kPick;
  request.place_prompt = kPlace;
  for (std::size_t i = 0; i < last_colours.size(); ++i) {
    const Rgb& own = last_colours[i];
    const Rgb& other = last_colours[(i + 1) % last_colours.size()];
    ScoringCandidate candidate;
    candidate.keyframe_offsets = {0, 11, 23, 35};
    candidate.clip = {Solid(448, 224, 128, 128, 128), Solid(448, 224, 128, 128, 128),
                      Solid(448, 224, other.r, other.g, other.b),
                      Solid(448, 224, own.r, own.g, own.b)};
    candidate.keyframe_joints.assign(4, scenes::JointVector{});
    candidate.keyframe_gripper.assign(4, 1.0);
    request.candidates.push_back(candidate);
  }
  return request;
}

constexpr Rgb kRed{255, 0, 0};
constexpr Rgb kBlue{0, 0, 255};
constexpr Rgb kGreen{0, 255, 0};
constexpr Rgb kMagenta{255, 0, 255};

template <typename Fn>
std::string PolicyFailure(Fn fn) {
  try {
    fn();
  } catch (const PolicyError& e) {
    EXPECT_EQ(e.reason(), ErrorReason::kPolicyFailed);
    return e.what();
  }
  ADD_FAILURE() << "no PolicyError";
  return "";
}

template <typename Fn>
std::string InvalidArgument(Fn fn) {
  try {
    fn();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument";
  return "";
}

TEST(MiniBackendTest, ScoresAreCosinesOfTheLastKeyframeAndThePrompt) {
  MiniBackend backend = Load("stand_in.pt");
  EXPECT_TRUE(backend.ReadsClips());
  ScoringRequest request = MakeRequest({kRed, kBlue, kMagenta, kGreen});
  request.pick_prompt = "Red";  // lowercased by the module: the text embedding is (1, 0, ...)
  const ScoringResult result = backend.Score(request);
  ASSERT_EQ(result.scores.size(), 4u);
  EXPECT_NEAR(result.scores[0], 1.0, 1e-6);
  EXPECT_EQ(result.scores[1], 0.0);  // blue last, red before it: only the last counts
  EXPECT_NEAR(result.scores[2], 1.0 / std::sqrt(2.0), 1e-6);
  EXPECT_EQ(result.scores[3], 0.0);
  EXPECT_EQ(result.diagnostics["embedding_dim"], 8);
  EXPECT_TRUE(backend.Score(MakeRequest({})).scores.empty());
}

TEST(MiniBackendTest, PicksThePromptOfThePhase) {
  MiniBackend backend = Load("stand_in.pt");
  ScoringRequest request = MakeRequest({kBlue, kRed, kGreen});
  const ScoringResult pick = backend.Score(request);
  ASSERT_EQ(pick.scores.size(), 3u);
  EXPECT_GT(pick.scores[1], 0.0);  // red, for "Pick up the red cube ..."
  EXPECT_EQ(pick.scores[0], 0.0);
  EXPECT_EQ(pick.scores[2], 0.0);

  request.phase = Phase::kPlace;
  const ScoringResult place = backend.Score(request);
  ASSERT_EQ(place.scores.size(), 3u);
  EXPECT_GT(place.scores[0], 0.0);  // blue, for "Place ... the blue picture ..."
  EXPECT_EQ(place.scores[1], 0.0);
  EXPECT_EQ(place.scores[2], 0.0);
}

TEST(MiniBackendTest, CachesTextEmbeddingsByPrompt) {
  MiniBackend backend = Load("stand_in.pt");
  ScoringRequest request = MakeRequest({kRed, kBlue});
  const ScoringResult first = backend.Score(request);
  EXPECT_EQ(first.diagnostics["text_cache_hit"], false);
  EXPECT_TRUE(first.diagnostics["text_ms"].is_number());
  EXPECT_TRUE(first.diagnostics["clip_ms"].is_number());
  const ScoringResult second = backend.Score(request);
  EXPECT_EQ(second.diagnostics["text_cache_hit"], true);
  EXPECT_EQ(second.scores, first.scores);  // bitwise
  request.phase = Phase::kPlace;
  EXPECT_EQ(backend.Score(request).diagnostics["text_cache_hit"], false);
  request.phase = Phase::kPick;
  EXPECT_EQ(backend.Score(request).diagnostics["text_cache_hit"], true);
}

TEST(MiniBackendTest, DescribesTheWeightsAndTheirManifest) {
  const MiniBackend backend = Load("stand_in.pt");
  const nlohmann::json d = backend.Describe();
  EXPECT_EQ(d["backend"], "mini");
  EXPECT_EQ(d["model"], "wiser-mini");
  EXPECT_EQ(d["weights"], Recorded(Fixture("stand_in.pt")));
  EXPECT_EQ(d["weights_sha256"], common::FileSha256Digest(Fixture("stand_in.pt")));
  EXPECT_THAT(d["weights_sha256"].get<std::string>(), HasSubstr("sha256:"));
  EXPECT_EQ(d["privileged"], false);
  EXPECT_EQ(d["trained_here"], true);
  EXPECT_EQ(d["threads"], 1);
  EXPECT_EQ(d["manifest"], Recorded(Fixture("stand_in.manifest.json")));
  EXPECT_EQ(d["revision"], "test-revision");
  EXPECT_EQ(d["seed"], 7);
  EXPECT_FALSE(d.contains("note"));  // only revision, seed and zero_shot are copied

  // Without WEIGHTS.manifest.json, manifest.json in the same folder.
  const nlohmann::json plain = Load("plain/stand_in.pt").Describe();
  EXPECT_EQ(plain["manifest"], Recorded(Fixture("plain/manifest.json")));
  EXPECT_EQ(plain["revision"], "plain-revision");
  EXPECT_FALSE(plain.contains("seed"));
  // Without either, no manifest fields.
  const nlohmann::json none = Load("nan.pt").Describe();
  EXPECT_FALSE(none.contains("manifest"));
  EXPECT_FALSE(none.contains("revision"));
}

TEST(MiniBackendTest, MissingWeightsNameThePathAndHowToMakeThem) {
  const std::string missing = Fixture("no_such_weights.pt");
  const std::string message = InvalidArgument([&] { Load("no_such_weights.pt"); });
  EXPECT_THAT(message, HasSubstr(missing));
  EXPECT_THAT(message, HasSubstr("does not exist"));
  EXPECT_THAT(message, HasSubstr("/usr/bin/python3 -m mini.train"));
  EXPECT_THAT(message, HasSubstr("docs/scoring.md"));
  // A folder is no weights file either.
  EXPECT_THAT(InvalidArgument([&] { Load("plain"); }),
              HasSubstr(Fixture("plain") + " is not a regular file"));

  // The default: the committed weights in the source tree.
  const std::string weights = DefaultMiniWeights();
  EXPECT_TRUE(std::filesystem::path(weights).is_absolute());
  EXPECT_THAT(weights, HasSubstr("/mini/weights/wiser-mini.pt"));
  if (!std::filesystem::exists(weights)) {
    EXPECT_THAT(InvalidArgument([] { MiniBackend backend{MiniOptions{}}; }), HasSubstr(weights));
  }
}

TEST(MiniBackendTest, RejectsFilesThatAreNotTheModule) {
  const std::string not_module = InvalidArgument([] { Load("not_torchscript.pt"); });
  EXPECT_THAT(not_module, HasSubstr(Fixture("not_torchscript.pt")));
  EXPECT_THAT(not_module, HasSubstr("is not a TorchScript module"));
  const std::string no_clips = InvalidArgument([] { Load("no_clips.pt"); });
  EXPECT_THAT(no_clips, HasSubstr("has no method encode_clips"));
  MiniOptions options;
  options.weights = Fixture("stand_in.pt");
  options.threads = 0;
  EXPECT_THAT(InvalidArgument([&] { MiniBackend backend(options); }),
              HasSubstr("threads must be >= 1, got 0"));
}

TEST(MiniBackendTest, RejectsBadClips) {
  MiniBackend backend = Load("stand_in.pt");
  ScoringRequest request = MakeRequest({kRed, kBlue});
  request.candidates[1].clip[2] = Solid(224, 112, 0, 0, 0);
  std::string message = PolicyFailure([&] { backend.Score(request); });
  EXPECT_THAT(message, HasSubstr("mini backend (" + Fixture("stand_in.pt") + ")"));
  EXPECT_THAT(message, HasSubstr("candidate 1 clip image 2 is 224 x 112"));
  EXPECT_THAT(message, HasSubstr("expected 448 x 224 RGB"));

  request = MakeRequest({kRed, kBlue});
  request.candidates[0].clip[0].data.pop_back();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("candidate 0 clip image 0 is 448 x 224 with 301055 bytes"));

  request = MakeRequest({kRed, kBlue});
  request.candidates[1].clip.clear();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("candidate 1 has no clip"));

  request = MakeRequest({kRed, kBlue});
  request.candidates[1].clip.pop_back();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("candidate 1 has 3 clip images, candidate 0 has 4"));

  request = MakeRequest({kRed, kBlue});
  request.pick_prompt.clear();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("the request's pick prompt is empty"));

  // A rejected request leaves the backend usable.
  EXPECT_EQ(backend.Score(MakeRequest({kRed, kBlue})).scores.size(), 2u);
}

TEST(MiniBackendTest, RejectsModulesThatBreakTheContract) {
  const ScoringRequest request = MakeRequest({kRed, kBlue});
  MiniBackend nan = Load("nan.pt");
  EXPECT_THAT(PolicyFailure([&] { nan.Score(request); }),
              HasSubstr("encode_clips returned non-finite values"));
  MiniBackend wrong_dim = Load("wrong_dim.pt");
  EXPECT_THAT(PolicyFailure([&] { wrong_dim.Score(request); }),
              HasSubstr("encode_clips returned shape [2, 4]; expected [2, 8]"));
  MiniBackend raises = Load("raises.pt");
  const std::string message = PolicyFailure([&] { raises.Score(request); });
  EXPECT_THAT(message, HasSubstr("the module failed"));
  EXPECT_THAT(message, HasSubstr("stand-in: deliberate failure"));
  EXPECT_THAT(message, Not(HasSubstr("Exception raised from")));  // no C++ backtrace
}

scenes::JointVector Joints(double a, double b, double c) {
  scenes::JointVector q{};
  q[0] = a;
  q[1] = b;
  q[2] = c;
  return q;
}

// Candidates without clips whose last keyframe has the given first joints and
// gripper command (earlier keyframes: other joints, which do not count).
ScoringRequest ActionRequest(const std::vector<std::pair<scenes::JointVector, double>>& last) {
  ScoringRequest request = MakeRequest({});
  request.current_rgb = Solid(448, 224, 90, 90, 90);
  for (const auto& [q, gripper] : last) {
    ScoringCandidate candidate;
    candidate.keyframe_offsets = {0, 11, 23};
    candidate.keyframe_joints = {Joints(0, 0, 5), Joints(0, 7, 0), q};
    candidate.keyframe_gripper = {-1.0, -1.0, gripper};
    request.candidates.push_back(candidate);
  }
  return request;
}

TEST(MiniBackendTest, AnActionConditionedModuleScoresKeyframeJointsWithoutClips) {
  MiniBackend backend = Load("actions.pt");
  EXPECT_TRUE(backend.action_conditioned());
  EXPECT_FALSE(backend.ReadsClips());
  ScoringRequest request =
      ActionRequest({{Joints(1, 0, 0), 1.0}, {Joints(0, 1, 0), 1.0}, {Joints(1, 0, 0), -1.0}});
  request.pick_prompt = "Red";
  const ScoringResult result = backend.Score(request);
  ASSERT_EQ(result.scores.size(), 3u);
  EXPECT_NEAR(result.scores[0], 1.0, 1e-6);
  EXPECT_EQ(result.scores[1], 0.0);
  EXPECT_NEAR(result.scores[2], 1.0 / std::sqrt(5.0), 1e-6);  // closed: (1, 0, .., 2) / sqrt(5)
  EXPECT_TRUE(result.diagnostics["actions_ms"].is_number());
  EXPECT_FALSE(result.diagnostics.contains("clip_ms"));

  const nlohmann::json d = backend.Describe();
  EXPECT_EQ(d["action_input"], "keyframe joints and gripper");
  EXPECT_THAT(d["score"].get<std::string>(), HasSubstr("encode_actions(current frame"));
  EXPECT_EQ(d["model"], "stand-in GWM-AC");
  EXPECT_EQ(d["compares_with"], "GWM ablation");
  EXPECT_EQ(d["revision"], "ac-revision");
  EXPECT_FALSE(Load("stand_in.pt").Describe().contains("action_input"));
  EXPECT_FALSE(Load("stand_in.pt").Describe().contains("compares_with"));
}

TEST(MiniBackendTest, AnActionConditionedModuleRejectsBadKeyframes) {
  MiniBackend backend = Load("actions.pt");
  ScoringRequest request = ActionRequest({{Joints(1, 0, 0), 1.0}, {Joints(0, 1, 0), 1.0}});
  request.current_rgb = {};
  std::string message = PolicyFailure([&] { backend.Score(request); });
  EXPECT_THAT(message, HasSubstr("mini backend (" + Fixture("actions.pt") + ")"));
  EXPECT_THAT(message, HasSubstr("the current frame is 0 x 0 with 0 bytes; expected 448 x 224"));

  request = ActionRequest({{Joints(1, 0, 0), 1.0}, {Joints(0, 1, 0), 1.0}});
  request.candidates[1].keyframe_joints.pop_back();
  request.candidates[1].keyframe_gripper.pop_back();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("candidate 1 has 2 keyframes, candidate 0 has 3"));

  request = ActionRequest({{Joints(1, 0, 0), 1.0}, {Joints(0, 1, 0), 1.0}});
  request.candidates[0].keyframe_gripper.pop_back();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("candidate 0 has 2 gripper commands for 3 keyframes"));

  request = ActionRequest({{Joints(1, 0, 0), 1.0}});
  request.candidates[0].keyframe_joints.clear();
  EXPECT_THAT(PolicyFailure([&] { backend.Score(request); }),
              HasSubstr("candidate 0 has no keyframe joints"));
  EXPECT_EQ(backend.Score(ActionRequest({{Joints(1, 0, 0), 1.0}})).scores.size(), 1u);
}

// A library episode whose every state has first joints q (and the fingers
// open), 80 frames long, for the planner below.
LibraryEpisode ConstantEpisode(int motion, const scenes::JointVector& q) {
  LibraryEpisode e;
  e.task = tasks::TaskId{tasks::Split::kTrain, "synthetic", motion};
  e.instruction = "synthetic";
  scenes::JointVector state = q;
  state[scenes::kNumJoints - 2] = state[scenes::kNumJoints - 1] = 0.04;
  e.joints.assign(81, state);
  e.actions.assign(80, std::vector<double>(scenes::kActionSize, 1.0));  // gripper open
  return e;
}

TEST(MiniBackendTest, ThePlannerRendersNoClipsForAnActionConditionedModule) {
  // The library has no world: rendering a clip would fail, so a plan shows
  // that none was rendered; the stand-in scores the "red" direction, which
  // only episode 1's joints point along.
  auto library = std::make_shared<const DemoLibrary>(
      std::vector<LibraryEpisode>{ConstantEpisode(0, Joints(0, 1, 0)),
                                  ConstantEpisode(1, Joints(1, 0, 0))},
      nullptr, "synthetic");
  const LibraryProvider provider{[library](const tasks::Task&) { return library; }, "synthetic"};
  MiniOptions options;
  options.weights = Fixture("actions.pt");
  MpcOptions planner;
  planner.max_distance = 100;  // keep both episodes as candidates
  GwmMpcPolicy policy(MpcVariant::kGwmMpc, planner, provider,
                      std::make_unique<MiniBackend>(options));
  const PolicyInfo info = policy.Start();
  EXPECT_EQ(info.parameters["clips_rendered"], false);
  EXPECT_EQ(info.parameters["compares_with"], "GWM ablation");
  EXPECT_EQ(info.parameters["backend"]["action_input"], "keyframe joints and gripper");

  tasks::Task task;
  task.id = tasks::TaskId{tasks::Split::kTest, "synthetic", 0};
  task.instruction = "Pick up the red cube and place it onto the blue picture.";
  EpisodeContext context;
  context.task = &task;
  context.seed = 3;
  policy.BeginEpisode(context);
  Observation observation;
  observation.episode = &context;
  observation.main_rgb = Solid(448, 224, 90, 90, 90);
  observation.joint_positions = library->episodes()[0].joints[0];
  const MpcPlan plan = policy.Plan(observation);
  ASSERT_EQ(plan.request.candidates.size(), 2u);
  for (const ScoringCandidate& c : plan.request.candidates) {
    EXPECT_TRUE(c.clip.empty());
    EXPECT_EQ(c.keyframe_joints.size(), 6u);
  }
  EXPECT_EQ(plan.phase, Phase::kPick);
  EXPECT_EQ(plan.matches[plan.chosen].episode, 1);
  EXPECT_EQ(plan.result.scores[plan.chosen == 0 ? 1 : 0], 0.0);
}

TEST(MiniBackendTest, IsRegisteredWithItsWeightsFlag) {
  const ScoringBackendEntry* entry = nullptr;
  for (const ScoringBackendEntry& e : ScoringBackends()) {
    if (e.name == "mini") entry = &e;
  }
  ASSERT_NE(entry, nullptr);
  EXPECT_EQ(entry->help, "mini (wiser-mini, trained here, LibTorch)");
  BuiltinOptions options;
  options.backend = "mini";
  options.backend_weights = Fixture("stand_in.pt");
  const std::unique_ptr<ScoringBackend> backend = entry->make(options);
  EXPECT_EQ(backend->Describe()["weights"], Recorded(Fixture("stand_in.pt")));
  options.backend_weights = Fixture("no_such_weights.pt");
  EXPECT_THAT(InvalidArgument([&] { entry->make(options); }),
              HasSubstr(Fixture("no_such_weights.pt")));
}

}  // namespace
}  // namespace wiser::policies
