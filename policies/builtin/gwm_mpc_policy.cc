#include "policies/builtin/gwm_mpc_policy.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <map>
#include <regex>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "common/stopwatch.h"
#include "scenes/render/renderer.h"

namespace wiser::policies {
namespace {

const char* PhaseName(Phase phase) { return phase == Phase::kPick ? "pick" : "place"; }

}  // namespace

const char* MpcVariantName(MpcVariant variant) {
  switch (variant) {
    case MpcVariant::kGwmMpc:
      return "gwm-mpc";
    case MpcVariant::kMpcNoGwm:
      return "mpc-no-gwm";
    case MpcVariant::kGtMpc:
      return "gt-mpc";
  }
  return "?";
}

MpcVariant ParseMpcVariant(const std::string& name) {
  for (MpcVariant v : {MpcVariant::kGwmMpc, MpcVariant::kMpcNoGwm, MpcVariant::kGtMpc}) {
    if (name == MpcVariantName(v)) return v;
  }
  throw std::invalid_argument("unknown MPC variant '" + name +
                              "'; valid: gwm-mpc, mpc-no-gwm, gt-mpc");
}

void MpcOptions::Validate() const {
  const auto fail = [](const std::string& field, const std::string& value,
                       const std::string& valid) {
    throw std::invalid_argument("gwm-mpc: " + field + " " + value + " is invalid; valid: " + valid);
  };
  if (k < 1) fail("k", std::to_string(k), ">= 1");
  if (!(max_distance >= 0)) fail("max_distance", std::to_string(max_distance), ">= 0");
  if (horizon < 2) fail("horizon", std::to_string(horizon), ">= 2");
  if (keyframes < 2 || keyframes > horizon) {
    fail("keyframes", std::to_string(keyframes), "2..horizon (" + std::to_string(horizon) + ")");
  }
  if (!(temperature > 0) || !std::isfinite(temperature)) {
    fail("temperature", std::to_string(temperature), "> 0");
  }
  if (replan_steps < 1) fail("replan_steps", std::to_string(replan_steps), ">= 1");
  if (!(grasp_threshold_m > 0)) {
    fail("grasp_threshold_m", std::to_string(grasp_threshold_m), "> 0");
  }
  if (render_cache_frames < 0) {
    fail("render_cache_frames", std::to_string(render_cache_frames), ">= 0");
  }
}

nlohmann::json MpcOptions::ToJson() const {
  return {{"k", k},
          {"max_distance", max_distance},
          {"horizon", horizon},
          {"keyframes", keyframes},
          {"temperature", temperature},
          {"replan_steps", replan_steps},
          {"grasp_threshold_m", grasp_threshold_m},
          {"render_clips", render_clips},
          {"render_cache_frames", render_cache_frames}};
}

std::vector<int> KeyframeOffsets(int horizon, int count) {
  if (horizon < 2 || count < 2 || count > horizon) {
    throw std::invalid_argument("keyframe offsets: horizon " + std::to_string(horizon) +
                                " and count " + std::to_string(count) +
                                " are invalid; valid: horizon >= 2, 2 <= count <= horizon");
  }
  std::vector<int> offsets;
  for (int i = 0; i < count; ++i) {
    offsets.push_back(static_cast<int>(static_cast<long long>(i) * (horizon - 1) / (count - 1)));
  }
  return offsets;
}

SubTaskPrompts DecomposeInstruction(const std::string& instruction) {
  static const std::regex kTemplate(
      R"(^Pick up (?:the )?(.+) and place it onto (?:the )?(.+?)\.?$)");
  std::smatch m;
  if (!std::regex_match(instruction, m, kTemplate)) {
    throw std::invalid_argument("prompt decomposition: instruction '" + instruction +
                                "' does not follow the template 'Pick up the {X} and place it "
                                "onto the {Y}.'");
  }
  SubTaskPrompts p;
  p.cube = m[1].str();
  p.picture = m[2].str();
  p.pick = "Pick up the " + p.cube + " from the table";
  p.place = "Place the grasped object to the " + p.picture + " on the table";
  return p;
}

Phase GatePhase(const scenes::JointVector& q, double threshold_m) {
  return q[scenes::kNumJoints - 1] < threshold_m ? Phase::kPlace : Phase::kPick;
}

std::vector<double> Softmax(const std::vector<double>& scores, double temperature) {
  if (!(temperature > 0) || !std::isfinite(temperature)) {
    throw std::invalid_argument("softmax: temperature " + std::to_string(temperature) +
                                " is invalid; valid: > 0");
  }
  double top = -INFINITY;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!std::isfinite(scores[i])) {
      throw std::invalid_argument("softmax: score " + std::to_string(i) + " is " +
                                  std::to_string(scores[i]) + "; scores must be finite");
    }
    top = std::max(top, scores[i]);
  }
  std::vector<double> p(scores.size());
  double sum = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    p[i] = std::exp((scores[i] - top) / temperature);
    sum += p[i];
  }
  for (double& v : p) v /= sum;
  return p;
}

int ArgmaxBreakingTies(const std::vector<double>& values, std::mt19937_64& rng) {
  if (values.empty()) throw std::invalid_argument("argmax: no values");
  const double top = *std::max_element(values.begin(), values.end());
  std::vector<int> ties;
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i] == top) ties.push_back(static_cast<int>(i));
  }
  if (ties.size() == 1) return ties[0];
  return ties[rng() % ties.size()];
}

std::vector<std::vector<double>> CandidateActions(const LibraryEpisode& episode, int frame,
                                                  int horizon) {
  std::vector<std::vector<double>> actions;
  actions.reserve(horizon);
  for (int i = 0; i < horizon; ++i) actions.push_back(episode.ActionAt(frame + i));
  return actions;
}

// Renderer and kinematics for one library world, and the keyframe cache.
struct GwmMpcPolicy::Renderers {
  std::shared_ptr<const scenes::World> world;
  std::unique_ptr<scenes::Renderer> renderer;
  std::unique_ptr<scenes::RobotKinematics> kinematics;
  scenes::CameraSpec camera;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  // Rendered keyframes by content: the exact bytes of what is drawn (the
  // joint positions for robot-only renders, every body pose for demonstration
  // frames), so equal states of different episodes (motions to the same cube
  // agree until the carry) are rendered once.
  std::unordered_map<std::string, scenes::ImageRgb8> cache;
  std::deque<std::string> order;  // insertion order, for eviction
  scenes::ImageRgb8 scratch;      // the last render when nothing is cached
};

GwmMpcPolicy::GwmMpcPolicy(MpcVariant variant, MpcOptions options, LibraryProvider library,
                           std::unique_ptr<ScoringBackend> backend)
    : variant_(variant),
      options_(options),
      provider_(std::move(library)),
      backend_(std::move(backend)) {
  options_.Validate();
  offsets_ = KeyframeOffsets(options_.horizon, options_.keyframes);
  if (!provider_.get) throw std::invalid_argument("gwm-mpc: no library provider");
  if (!backend_) throw std::invalid_argument("gwm-mpc: no scoring backend");
  render_clips_ = options_.render_clips && backend_->ReadsClips();
}

GwmMpcPolicy::~GwmMpcPolicy() = default;

PolicyInfo GwmMpcPolicy::Start() {
  PolicyInfo info;
  info.name = MpcVariantName(variant_);
  info.protocol = "builtin";
  info.replan_steps = options_.replan_steps;
  info.observations.wrist_image = false;
  info.observations.first_image = true;
  const nlohmann::json backend = backend_->Describe();
  nlohmann::json planner = options_.ToJson();
  planner["keyframe_offsets"] = offsets_;
  info.parameters = {
      {"policy", info.name},
      {"variant", info.name},
      {"planner", planner},
      {"library", provider_.description},
      {"clip", variant_ == MpcVariant::kGtMpc ? "demonstration frames" : "rendered actions"},
      {"clips_rendered", render_clips_},
      {"backend", backend},
      {"privileged", backend.value("privileged", false)}};
  // A scorer trained here (mini) stands for the paper's model: the leaderboard
  // lists such a run beside the paper's row of its variant (its Table 1 group),
  // or of the group the scorer names itself (an ablation's world model, e.g.
  // GWM-MPC-AC's, is a "GWM ablation" under the gwm-mpc planner). A planner
  // whose library another robot demonstrated is the paper's GWM-MPC-xArm6: the
  // Panda-trained world model on another embodiment, a "GWM ablation" too.
  const bool other_robot = provider_.robot != "panda";
  if (other_robot) info.parameters["robot"] = provider_.robot;
  if (backend.value("trained_here", false)) {
    const auto named = backend.find("compares_with");
    info.parameters["compares_with"] =
        named != backend.end() && named->is_string()      ? named->get<std::string>()
        : variant_ == MpcVariant::kGwmMpc && !other_robot ? std::string("GWM-MPC")
                                                          : std::string("GWM ablation");
  }
  // A learned scorer's weights are part of the policy's identity.
  if (backend.contains("weights") && backend.contains("weights_sha256")) {
    info.weights[std::filesystem::path(backend["weights"].get<std::string>()).filename().string()] =
        backend["weights_sha256"];
  }
  return info;
}

void GwmMpcPolicy::BeginEpisode(const EpisodeContext& context) {
  try {
    prompts_ = DecomposeInstruction(context.task->instruction);
  } catch (const std::invalid_argument& e) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      MpcVariantName(variant_) + std::string(": ") + e.what());
  }
  instruction_ = context.task->instruction;
  std::shared_ptr<const DemoLibrary> library;
  try {
    library = provider_.get(*context.task);
  } catch (const std::exception& e) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      MpcVariantName(variant_) + std::string(": library: ") + e.what());
  }
  if (!library) {
    throw PolicyError(
        ErrorReason::kPolicyFailed,
        MpcVariantName(variant_) + std::string(": no library for ") + context.task->id.ToString());
  }
  if (library != library_) {
    library_ = library;
    renderers_.reset();
  }
  // Made here, not in the first Infer, so replan timings hold rendering only.
  if (render_clips_ && !renderers_) MakeRenderers();
  rng_.seed(context.seed);
}

void GwmMpcPolicy::MakeRenderers() {
  if (!library_->world()) {
    throw PolicyError(ErrorReason::kPolicyFailed, std::string(MpcVariantName(variant_)) +
                                                      ": library '" + library_->name() +
                                                      "' has no world to render clips in");
  }
  auto r = std::make_unique<Renderers>();
  r->world = library_->world();
  try {
    r->renderer = std::make_unique<scenes::Renderer>(r->world->visuals());
  } catch (const std::exception& e) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      std::string(MpcVariantName(variant_)) + ": clip renderer: " + e.what());
  }
  r->kinematics = std::make_unique<scenes::RobotKinematics>(r->world);
  r->camera = r->world->main_camera();
  r->X_WC = r->world->X_WMainCamera();
  renderers_ = std::move(r);
}

const scenes::ImageRgb8& GwmMpcPolicy::Keyframe(int episode, int frame) {
  const LibraryEpisode& e = library_->episodes()[episode];
  frame = std::clamp(frame, 0, e.frames());
  if (!renderers_) MakeRenderers();
  Renderers& r = *renderers_;
  const bool gt = variant_ == MpcVariant::kGtMpc;
  if (gt && e.visual_poses.empty()) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      "gt-mpc: library '" + library_->name() +
                          "' holds no body poses to render demonstration frames from");
  }
  std::string key;
  if (gt) {
    for (const Eigen::Isometry3d& X : e.visual_poses[frame]) {
      key.append(reinterpret_cast<const char*>(X.matrix().data()), 16 * sizeof(double));
    }
  } else {
    key.assign(reinterpret_cast<const char*>(e.joints[frame].data()),
               scenes::kNumJoints * sizeof(double));
  }
  if (auto it = r.cache.find(key); it != r.cache.end()) return it->second;
  scenes::RenderRequest request;
  std::vector<Eigen::Isometry3d> poses;
  if (gt) {
    poses = e.visual_poses[frame];
  } else {
    request.mode = scenes::RenderMode::kRobotOnly;
    r.kinematics->SetJoints(e.joints[frame]);
    poses = r.kinematics->VisualPoses();
  }
  scenes::ImageRgb8 image;
  try {
    image = r.renderer->Render(r.camera, r.X_WC, poses, request).rgb;
  } catch (const std::exception& ex) {
    throw PolicyError(ErrorReason::kPolicyFailed, std::string(MpcVariantName(variant_)) +
                                                      ": rendering a keyframe: " + ex.what());
  }
  if (options_.render_cache_frames == 0) {
    r.scratch = std::move(image);
    return r.scratch;
  }
  while (!r.order.empty() && static_cast<int>(r.order.size()) >= options_.render_cache_frames) {
    r.cache.erase(r.order.front());
    r.order.pop_front();
  }
  r.order.push_back(key);
  return r.cache.emplace(std::move(key), std::move(image)).first->second;
}

MpcPlan GwmMpcPolicy::Plan(const Observation& observation) {
  if (!library_) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      std::string(MpcVariantName(variant_)) + ": Infer before BeginEpisode");
  }
  const std::string who = MpcVariantName(variant_);
  MpcPlan plan;
  common::Stopwatch t;
  plan.matches = library_->Nearest(observation.joint_positions, options_.k, options_.max_distance);
  plan.phase = GatePhase(observation.joint_positions, options_.grasp_threshold_m);
  ScoringRequest& request = plan.request;
  request.phase = plan.phase;
  request.instruction = instruction_;
  request.pick_prompt = prompts_.pick;
  request.place_prompt = prompts_.place;
  request.first_rgb = observation.first_rgb;
  request.current_rgb = observation.main_rgb;
  request.episode = observation.episode;
  if (library_->world()) {
    const scenes::CameraSpec camera = library_->world()->main_camera();
    request.intrinsics << camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1;
    request.X_WC = library_->world()->X_WMainCamera();
  }
  for (const LibraryMatch& m : plan.matches) {
    const LibraryEpisode& e = library_->episodes()[m.episode];
    ScoringCandidate c;
    c.keyframe_offsets = offsets_;
    for (int o : offsets_) {
      c.keyframe_joints.push_back(e.JointsAt(m.frame + o));
      c.keyframe_gripper.push_back(e.ActionAt(m.frame + o).back());
    }
    request.candidates.push_back(std::move(c));
  }
  plan.proposal_ms = t.milliseconds();

  t.Restart();
  if (render_clips_) {
    for (size_t i = 0; i < plan.matches.size(); ++i) {
      const LibraryMatch& m = plan.matches[i];
      std::vector<scenes::ImageRgb8>& clip = request.candidates[i].clip;
      for (size_t j = 0; j < offsets_.size(); ++j) {
        if (j == 0 && variant_ != MpcVariant::kGtMpc) {
          clip.push_back(observation.main_rgb);
        } else {
          clip.push_back(Keyframe(m.episode, m.frame + offsets_[j]));
        }
      }
    }
  }
  plan.render_ms = t.milliseconds();

  t.Restart();
  try {
    plan.result = backend_->Score(request);
  } catch (const PolicyError&) {
    throw;
  } catch (const std::exception& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, who + ": scoring backend: " + e.what());
  }
  plan.score_ms = t.milliseconds();

  t.Restart();
  if (plan.result.scores.size() != plan.matches.size()) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      who + ": the scoring backend answered " +
                          std::to_string(plan.result.scores.size()) + " scores for " +
                          std::to_string(plan.matches.size()) + " candidates");
  }
  try {
    plan.probabilities = Softmax(plan.result.scores, options_.temperature);
  } catch (const std::invalid_argument& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, who + ": scoring backend: " + e.what());
  }
  plan.chosen = ArgmaxBreakingTies(plan.probabilities, rng_);
  const LibraryMatch& chosen = plan.matches[plan.chosen];
  std::vector<std::vector<double>> actions =
      CandidateActions(library_->episodes()[chosen.episode], chosen.frame, options_.horizon);
  plan.actions.assign(std::make_move_iterator(actions.begin() + 1),
                      std::make_move_iterator(actions.end()));
  plan.select_ms = t.milliseconds();
  return plan;
}

ActionChunk GwmMpcPolicy::Infer(const Observation& observation) {
  const common::Stopwatch t0;
  MpcPlan plan = Plan(observation);
  const LibraryMatch& chosen = plan.matches[plan.chosen];
  ActionChunk chunk;
  chunk.actions = std::move(plan.actions);
  chunk.latency_ms = t0.milliseconds();
  chunk.timing = {{"proposal_ms", plan.proposal_ms},
                  {"render_ms", plan.render_ms},
                  {"score_ms", plan.score_ms},
                  {"select_ms", plan.select_ms},
                  {"phase", PhaseName(plan.phase)},
                  {"candidates", plan.matches.size()},
                  {"chosen_motion", library_->episodes()[chosen.episode].motion()},
                  {"chosen_frame", chosen.frame},
                  {"chosen_distance", chosen.distance},
                  {"chosen_probability", plan.probabilities[plan.chosen]}};
  if (!plan.result.diagnostics.empty()) chunk.timing["backend"] = plan.result.diagnostics;
  return chunk;
}

}  // namespace wiser::policies
