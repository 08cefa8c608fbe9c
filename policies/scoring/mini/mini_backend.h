// The `mini` scoring backend: GWM-MPC's semantic scorer with wiser-mini, a
// small vision-language embedding model trained here (mini/train.py), exported
// from Python as TorchScript and run in-process with LibTorch: no server and
// no Python at evaluation time (docs/scoring.md, "The mini backend").
//
// The module (a TorchScript file, by default mini/weights/wiser-mini.pt in the
// source tree) has two methods:
//   encode_text(texts: List[str]) -> Tensor   float32 [N, D]
//   encode_clips(clips: Tensor) -> Tensor     uint8 [N, K, 224, 448, 3] -> float32 [N, D]
// whose rows are L2-normalised; `clips` holds the candidates' clip images
// (ScoringCandidate::clip: main camera RGB, rows top-down) as they are. D is
// taken from the outputs. An action-conditioned world model (mini/gwm.py
// --action-encoder, the paper's GWM-MPC-AC) has, in place of encode_clips,
//   encode_actions(now, joints, gripper) -> Tensor
//       now uint8 [224, 448, 3] (ScoringRequest::current_rgb), joints float32
//       [N, K, 9] and gripper float32 [N, K] (ScoringCandidate's
//       keyframe_joints and keyframe_gripper) -> float32 [N, D]
// and the backend then reads no clips (ReadsClips() is false), so the planner
// renders none. A module with encode_actions is scored through it.
//
// Scoring one request: z_g = encode_text([prompt])[0], with prompt the phase's
// sub-task prompt (pick_prompt in Phase::kPick, place_prompt in Phase::kPlace);
// z = encode_clips(the candidates' clips), or encode_actions(...); score_n =
// dot(z[n], z_g) (a cosine in [-1, 1], higher is better). Text embeddings are
// cached by prompt string: the prompts repeat every replan.
//
// Errors: Score() throws PolicyError(kPolicyFailed, "mini backend (PATH): ...")
// for an empty prompt, a candidate without a clip, clips of different lengths,
// an image that is not 448 x 224 RGB, (action-conditioned) a current frame
// that is not 448 x 224 RGB, a candidate without keyframe joints or with as
// many gripper commands as joints, keyframe counts that differ between
// candidates, a module that throws, or an output that is not float [N, D] as
// above, whose D differs between the methods, or that is not finite.
//
// Threading: one caller at a time (ScoringBackend's contract). Inference runs
// under c10::InferenceMode on the calling thread with `threads` intra-op
// threads: the harness runs one backend per worker thread and targets
// <= 100 ms per replan on one core.
#pragma once

#include <memory>
#include <string>

#include "policies/scoring/scoring_backend.h"

namespace wiser::policies {

struct MiniOptions {
  // TorchScript file; "" = DefaultMiniWeights().
  std::string weights;
  // Intra-op threads of the calling thread's LibTorch work (>= 1).
  int threads = 1;
};

// The committed weights, mini/weights/wiser-mini.pt in the source tree this
// build was configured from.
std::string DefaultMiniWeights();
// The committed grounded world model on wiser-mini (mini/gwm.py), the same
// module contract: encode_clips predicts the future embedding of a
// rendered-action clip. The default of `gwm-mpc --backend mini`.
std::string DefaultGwmWeights();

class MiniBackend final : public ScoringBackend {
 public:
  // Loads the module. Throws std::invalid_argument naming the path and how to
  // make the weights when the file is missing or unreadable, naming the path
  // and LibTorch's reason when it is not a TorchScript module or lacks
  // encode_text or both encode_clips and encode_actions, naming the manifest
  // when the manifest beside the weights is not a JSON object, and for
  // threads < 1.
  explicit MiniBackend(MiniOptions options);
  ~MiniBackend() override;

  // Scores of request.candidates in order (empty when there are none).
  // diagnostics: {"text_ms", "clip_ms" (or "actions_ms"), "text_cache_hit",
  // "embedding_dim"}.
  // Throws PolicyError as described above.
  ScoringResult Score(const ScoringRequest& request) override;

  // {"backend": "mini", "model": "wiser-mini", "weights": path,
  //  "weights_sha256": common::FileSha256Digest(path), "privileged": false,
  //  "trained_here": true, "threads", "score"}, for an action-conditioned
  //  module "action_input": "keyframe joints and gripper", plus "revision", "seed",
  //  "zero_shot", "mini_weights_sha256", "demos_sha256", "compares_with" and
  //  "model" from the weights' manifest (WEIGHTS-without-.pt.manifest.json,
  //  else manifest.json in the same folder) where it has them, and "manifest"
  //  (its path) where there is one. The planner declares a "compares_with" it
  //  finds here as its own (gwm_mpc_policy.h).
  nlohmann::json Describe() const override;

  // False for an action-conditioned module (encode_actions).
  bool ReadsClips() const override { return !action_conditioned_; }
  bool action_conditioned() const { return action_conditioned_; }

  const MiniOptions& options() const { return options_; }

 private:
  struct Model;  // the TorchScript module and the text cache (keeps torch out of this header)

  std::string Fail(const std::string& detail) const;

  MiniOptions options_;  // weights resolved
  bool action_conditioned_ = false;  // the module has encode_actions
  nlohmann::json description_;
  std::unique_ptr<Model> model_;
};

}  // namespace wiser::policies
