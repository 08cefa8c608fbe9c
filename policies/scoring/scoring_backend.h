// The semantic scorer of GWM-MPC, as a backend: given the candidates of one
// replan (each a short future of the robot), say how well each one serves the
// current sub-task. Backends: `embeddings` (an OpenAI-compatible
// /v1/embeddings server such as vLLM serving Qwen3-VL-Embedding), `gwm-server`
// (the paper's HTTP scoring service), `oracle` (simulator truth; privileged),
// `uniform` (equal scores; sanity check).
//
// A backend is used by one planner (one thread) at a time; HTTP backends own
// their connections. Score() throws policies::PolicyError (policy.h) with
// reason kPolicyFailed and a message naming the endpoint and what went wrong
// when a server is absent or answers something else.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "policies/policy.h"
#include "scenes/image.h"
#include "scenes/layout.h"

namespace wiser::policies {

enum class Phase { kPick, kPlace };

struct ScoringCandidate {
  // Keyframe offsets from the current step (e.g. 0, 11, 23, 35, 47, 59).
  std::vector<int> keyframe_offsets;
  // Joint positions (7 arm + 2 fingers) the candidate reaches at each keyframe
  // (from the library trajectory it was retrieved from).
  std::vector<scenes::JointVector> keyframe_joints;
  // The clip the scorer looks at, one image per keyframe (main camera,
  // 448 x 224): GWM-MPC / MPC w/o GWM: [current RGB, robot-only renders of
  // the candidate at the later keyframes]; GT-MPC: the retrieved
  // demonstration's real future frames at the keyframes.
  std::vector<scenes::ImageRgb8> clip;
  // Gripper command (-1 closed .. +1 open) of the candidate at each keyframe.
  std::vector<double> keyframe_gripper;
};

struct ScoringRequest {
  Phase phase = Phase::kPick;
  std::string instruction;        // the full task instruction
  std::string pick_prompt;        // "Pick up the {X} from the table"
  std::string place_prompt;       // "Place the grasped object to the {Y} on the table"
  scenes::ImageRgb8 first_rgb;    // main camera at step 0
  scenes::ImageRgb8 current_rgb;  // main camera now
  // Main camera: pinhole intrinsics (pixels) and pose (OpenCV convention).
  Eigen::Matrix3d intrinsics = Eigen::Matrix3d::Identity();
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  std::vector<ScoringCandidate> candidates;
  // Simulator truth, for the privileged oracle only.
  const EpisodeContext* episode = nullptr;
};

struct ScoringResult {
  std::vector<double> scores;                             // one per candidate, higher is better
  nlohmann::json diagnostics = nlohmann::json::object();  // e.g. server timing, cache hits
};

class ScoringBackend {
 public:
  virtual ~ScoringBackend() = default;
  virtual ScoringResult Score(const ScoringRequest& request) = 0;
  // Provenance recorded with every run: {"backend": "embeddings", "model": ...,
  // "endpoint": ..., "privileged": false, ...}.
  virtual nlohmann::json Describe() const = 0;
  // Whether Score() reads the candidates' clips. The planners render clips
  // only for a backend that does (rendering is most of a GT-MPC replan).
  virtual bool ReadsClips() const { return true; }
};

}  // namespace wiser::policies
