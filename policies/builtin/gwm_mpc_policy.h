// GWM-MPC, the seed paper's planner, and its variants as built-in policies:
//
//   gwm-mpc     candidates shown as rendered-action tokens (RAT): the clip is
//               [current main RGB, robot-only renders of the candidate at the
//               later keyframes]; meant for the `gwm-server` backend, whose
//               world model predicts the future embedding from that clip.
//   mpc-no-gwm  the same RAT clips, meant for the `embeddings` backend, which
//               embeds the clip itself (the paper's "MPC w/o GWM" check).
//   gt-mpc      the clip is the retrieved demonstration's real frames at the
//               keyframes (full-scene renders of its recorded body poses), so
//               the library is the clean demonstrations of the evaluated
//               category and split (the paper's upper bound).
//
// One replan (at step 0 and every replan_steps):
//  1. Proposals: KNN over the 9-d joint state in the library (demo_library.h):
//     best frame per episode, top k, drop distance > max_distance (fall back
//     to all k). A candidate is the `horizon` actions from the matched frame,
//     padded with the episode's last action.
//  2. Keyframes at KeyframeOffsets(horizon, keyframes) from the matched frame:
//     their joint positions and gripper commands, and the clip.
//  3. The backend scores the candidates for the current phase: pick while not
//     grasping, place while grasping (last finger joint < 0.02 m), with the
//     sub-task prompts "Pick up the {X} from the table" and "Place the
//     grasped object to the {Y} on the table" parsed from the instruction.
//  4. Softmax over the candidates (temperature 1) and argmax; exact ties are
//     broken by a generator seeded from the episode seed, so a run is
//     deterministic.
//  5. The chunk returned is the chosen candidate's actions 1..horizon-1
//     (horizon-1 rows). Our reading of the original's "execute candidate
//     actions 1..20": action 0 is the one the demonstration took from the
//     matched state, which the current state has (approximately) already
//     reached, so execution starts one action later; the runner executes the
//     first replan_steps rows (20 by default: candidate actions 1..20).
//
// Threading: a policy is used by one runner thread at a time. It owns its
// backend, its renderers (one OSMesa context per library world) and a cache
// of rendered keyframes; the libraries it gets from its LibraryProvider are
// shared and immutable.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "policies/builtin/demo_library.h"
#include "policies/policy.h"
#include "policies/scoring/scoring_backend.h"

namespace wiser::policies {

enum class MpcVariant { kGwmMpc, kMpcNoGwm, kGtMpc };
// "gwm-mpc", "mpc-no-gwm", "gt-mpc".
const char* MpcVariantName(MpcVariant variant);
// Throws std::invalid_argument naming the value and the valid names.
MpcVariant ParseMpcVariant(const std::string& name);

// Every planner parameter, with the paper's defaults.
struct MpcOptions {
  int k = 12;                       // candidates (library episodes) per replan
  double max_distance = 0.04;       // KNN distance cut (mean squared scaled difference)
  int horizon = 60;                 // actions per candidate
  int keyframes = 6;                // clip images per candidate
  double temperature = 1.0;         // softmax temperature
  int replan_steps = 20;            // declared to the runner (PolicyInfo::replan_steps)
  double grasp_threshold_m = 0.02;  // last finger joint below this: grasping (place phase)
  // Render clips (off: candidates carry keyframe joints and gripper only; for
  // scorers that never look at images, and the bench). A backend whose
  // ReadsClips() is false (the oracle) gets none either way.
  bool render_clips = true;
  // Rendered keyframes kept per policy (each 448 x 224 RGB, 0.3 MB), keyed
  // by what is drawn: the library is fixed, so each distinct state is
  // rendered once. 0 renders every keyframe afresh.
  int render_cache_frames = 512;

  // Throws std::invalid_argument naming the field, its value and what is
  // valid: k >= 1, max_distance >= 0, horizon >= 2, 2 <= keyframes <=
  // horizon, temperature > 0, replan_steps >= 1, grasp_threshold_m > 0,
  // render_cache_frames >= 0.
  void Validate() const;
  nlohmann::json ToJson() const;  // every field, for provenance
};

// Keyframe offsets from the matched frame: floor(linspace(0, horizon - 1,
// count)) in exact integer arithmetic, i.e. floor(i * (horizon - 1) /
// (count - 1)). For the defaults (60, 6): [0, 11, 23, 35, 47, 59], the
// original's offsets (rounding would give [0, 12, 24, 35, 47, 59]).
// Throws std::invalid_argument unless horizon >= 2 and 2 <= count <= horizon.
std::vector<int> KeyframeOffsets(int horizon, int count);

// The paper's prompt decomposition of "Pick up the {X} and place it onto the
// {Y}." (our instruction template; "the " is optional before X and Y).
struct SubTaskPrompts {
  std::string cube;     // X, e.g. "red cube", "cube just right of the leftmost one"
  std::string picture;  // Y, e.g. "image of a giraffe"
  std::string pick;     // "Pick up the {X} from the table"
  std::string place;    // "Place the grasped object to the {Y} on the table"
};
// Throws std::invalid_argument quoting the instruction and the template when
// it does not match.
SubTaskPrompts DecomposeInstruction(const std::string& instruction);

// The gate: kPlace if the last finger joint is below threshold_m, else kPick.
Phase GatePhase(const scenes::JointVector& q, double threshold_m);

// softmax(scores / temperature), computed stably (max subtracted). Throws
// std::invalid_argument for temperature <= 0 or a non-finite score.
std::vector<double> Softmax(const std::vector<double>& scores, double temperature);

// Index of the largest value; among exactly equal maxima, the one at
// position rng() % ties (the generator advances only when there is a tie).
// Throws std::invalid_argument for an empty vector.
int ArgmaxBreakingTies(const std::vector<double>& values, std::mt19937_64& rng);

// `horizon` actions of `episode` from `frame`, padded with its last action.
std::vector<std::vector<double>> CandidateActions(const LibraryEpisode& episode, int frame,
                                                  int horizon);

// Where a policy gets its library for an episode: the same library for every
// task (gwm-mpc, mpc-no-gwm, baselines) or the evaluated scene's (gt-mpc).
struct LibraryProvider {
  std::function<std::shared_ptr<const DemoLibrary>(const tasks::Task&)> get;
  std::string description;      // for provenance, e.g. "train/country"
  std::string robot = "panda";  // the robot that demonstrated it (scenes::RobotSpec::name)
};

// What one replan did (Plan()); Infer() returns `actions` and a summary.
struct MpcPlan {
  Phase phase = Phase::kPick;
  std::vector<LibraryMatch> matches;         // one per candidate, in candidate order
  ScoringRequest request;                    // as sent to the backend (candidates, clips)
  ScoringResult result;                      // as returned
  std::vector<double> probabilities;         // softmax of the scores
  int chosen = 0;                            // index into matches / candidates
  std::vector<std::vector<double>> actions;  // the chunk: candidate actions 1..horizon-1
  double proposal_ms = 0, render_ms = 0, score_ms = 0, select_ms = 0;
};

class GwmMpcPolicy : public Policy {
 public:
  // Throws std::invalid_argument for invalid options, an empty provider or a
  // null backend.
  GwmMpcPolicy(MpcVariant variant, MpcOptions options, LibraryProvider library,
               std::unique_ptr<ScoringBackend> backend);
  ~GwmMpcPolicy() override;

  // name = the variant, replan_steps = options.replan_steps, observations:
  // the first image, no wrist image. parameters: {"policy", "variant",
  // "planner": MpcOptions::ToJson() plus "keyframe_offsets", "library",
  // "backend": the backend's Describe(), "privileged": the backend's}, and for
  // a backend trained here "compares_with": the one its Describe() names, else
  // "GWM-MPC" for gwm-mpc and "GWM ablation" for the other variants.
  PolicyInfo Start() override;
  // Gets the episode's library (and, when it changes, makes the clip
  // renderer for its world) and decomposes the instruction; seeds the
  // tie-break generator from context.seed. Throws PolicyError(kPolicyFailed)
  // for an instruction off the template, a library that cannot be built or a
  // renderer that cannot be made.
  void BeginEpisode(const EpisodeContext& context) override;
  // Plan() as an action chunk; chunk.timing holds the replan's times (ms),
  // phase, chosen candidate and the backend's diagnostics. Throws PolicyError.
  ActionChunk Infer(const Observation& observation) override;

  // One replan from `observation` (BeginEpisode must have run). Throws
  // PolicyError(kPolicyFailed) when the backend fails or answers the wrong
  // number of (or non-finite) scores, or a clip cannot be rendered.
  MpcPlan Plan(const Observation& observation);

  MpcVariant variant() const { return variant_; }
  const MpcOptions& options() const { return options_; }
  const SubTaskPrompts& prompts() const { return prompts_; }
  // The library of the current episode (null before BeginEpisode).
  const std::shared_ptr<const DemoLibrary>& library() const { return library_; }

 private:
  struct Renderers;
  void MakeRenderers();  // for library_->world(); throws PolicyError
  const scenes::ImageRgb8& Keyframe(int episode, int frame);

  MpcVariant variant_;
  MpcOptions options_;
  std::vector<int> offsets_;
  LibraryProvider provider_;
  std::unique_ptr<ScoringBackend> backend_;
  bool render_clips_ = true;  // options_.render_clips and the backend reads clips
  std::shared_ptr<const DemoLibrary> library_;
  std::unique_ptr<Renderers> renderers_;  // for library_->world(); made on first use
  SubTaskPrompts prompts_;
  std::string instruction_;
  std::mt19937_64 rng_;
};

}  // namespace wiser::policies
