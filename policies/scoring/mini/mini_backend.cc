#include "policies/scoring/mini/mini_backend.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <vector>

#include <ATen/Parallel.h>
#include <c10/core/InferenceMode.h>
#include <torch/script.h>

#include "common/digest.h"
#include "common/stopwatch.h"

namespace wiser::policies {
namespace {

using nlohmann::json;

constexpr int kClipWidth = 448;
constexpr int kClipHeight = 224;
// Distinct prompts are a few per task; past this the cache starts over.
constexpr std::size_t kTextCacheEntries = 4096;
// LibTorch's messages carry the TorchScript traceback; the first lines say what failed.
constexpr std::size_t kMaxErrorChars = 1000;

// Intra-op threads this thread's LibTorch work was last set to use. ATen's
// OpenMP backend sizes each parallel region by the calling thread's own OpenMP
// setting, so it is set per thread, not once per process.
thread_local int thread_intra_op_threads = 0;

std::string Shorten(std::string text) {
  if (text.size() > kMaxErrorChars) text = text.substr(0, kMaxErrorChars) + " ...";
  return text;
}

std::string Shape(const at::Tensor& t) {
  std::string shape = "[";
  for (int64_t i = 0; i < t.dim(); ++i) shape += (i ? ", " : "") + std::to_string(t.size(i));
  return shape + "]";
}

// The manifest beside `weights` (see Describe in mini_backend.h), or "".
std::string FindManifest(const std::filesystem::path& weights) {
  std::filesystem::path base = weights;
  if (base.extension() == ".pt") base.replace_extension();
  const std::filesystem::path beside = base.string() + ".manifest.json";
  const std::filesystem::path folder = weights.parent_path() / "manifest.json";
  for (const std::filesystem::path& p : {beside, folder}) {
    std::error_code error;
    if (std::filesystem::is_regular_file(p, error)) return p.string();
  }
  return "";
}

json ReadManifest(const std::string& path) {
  std::ifstream in(path);
  json manifest;
  try {
    manifest = json::parse(in);
  } catch (const json::exception& e) {
    throw std::invalid_argument("mini backend: the weights' manifest " + path +
                                " is not JSON: " + e.what());
  }
  if (!manifest.is_object()) {
    throw std::invalid_argument("mini backend: the weights' manifest " + path +
                                " is not a JSON object");
  }
  return manifest;
}

// An output that breaks the module contract (told apart from the module's own failures).
struct BadOutput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// `output` of `method` as a contiguous float32 [rows, dim] tensor (dim = 0:
// any D > 0). Throws BadOutput naming the method and what is wrong.
at::Tensor CheckEmbeddings(const c10::IValue& output, const std::string& method, int64_t rows,
                           int64_t dim) {
  if (!output.isTensor()) {
    throw BadOutput(method + " returned " + output.tagKind() + ", not a tensor");
  }
  at::Tensor t = output.toTensor();
  const std::string expected = "[" + std::to_string(rows) + ", " +
                               (dim > 0 ? std::to_string(dim) : std::string("D")) + "]";
  if (t.dim() != 2 || t.size(0) != rows || t.size(1) < 1 || (dim > 0 && t.size(1) != dim)) {
    throw BadOutput(method + " returned shape " + Shape(t) + "; expected " + expected +
                             (dim > 0 ? " (D from the other method)" : ""));
  }
  if (!t.is_floating_point()) {
    throw BadOutput(method + " returned " + std::string(c10::toString(t.scalar_type())) +
                             "; expected float32");
  }
  t = t.to(torch::kCPU, torch::kFloat).contiguous();
  if (!torch::isfinite(t).all().item<bool>()) {
    throw BadOutput(method + " returned non-finite values (NaN or infinity)");
  }
  return t;
}

// Throws PolicyError(kPolicyFailed, fail(...)) unless `image` is 448 x 224 RGB.
template <typename FailFn>
void CheckImage(const scenes::ImageRgb8& image, const std::string& who, const FailFn& fail) {
  const std::size_t image_bytes = static_cast<std::size_t>(kClipWidth) * kClipHeight * 3;
  if (image.width != kClipWidth || image.height != kClipHeight ||
      image.data.size() != image_bytes) {
    throw PolicyError(
        ErrorReason::kPolicyFailed,
        fail(who + " is " + std::to_string(image.width) + " x " + std::to_string(image.height) +
             " with " + std::to_string(image.data.size()) + " bytes; expected " +
             std::to_string(kClipWidth) + " x " + std::to_string(kClipHeight) + " RGB (" +
             std::to_string(image_bytes) + " bytes)"));
  }
}

// encode_clips' argument: the candidates' clips, uint8 [N, K, 224, 448, 3].
// Throws PolicyError for a candidate without a clip, clips of different
// lengths or an image that is not 448 x 224 RGB.
template <typename FailFn>
std::vector<c10::IValue> ClipInputs(const ScoringRequest& request, const FailFn& fail) {
  const int64_t n = static_cast<int64_t>(request.candidates.size());
  const int64_t k = static_cast<int64_t>(request.candidates[0].clip.size());
  for (int64_t i = 0; i < n; ++i) {
    const std::vector<scenes::ImageRgb8>& clip = request.candidates[i].clip;
    const std::string who = "candidate " + std::to_string(i);
    if (clip.empty()) {
      throw PolicyError(ErrorReason::kPolicyFailed,
                        fail(who + " has no clip (the planner must render clips for this "
                                   "backend)"));
    }
    if (static_cast<int64_t>(clip.size()) != k) {
      throw PolicyError(ErrorReason::kPolicyFailed,
                        fail(who + " has " + std::to_string(clip.size()) + " clip images, " +
                             "candidate 0 has " + std::to_string(k) + "; all must have the same"));
    }
    for (std::size_t j = 0; j < clip.size(); ++j) {
      CheckImage(clip[j], who + " clip image " + std::to_string(j), fail);
    }
  }
  const std::size_t image_bytes = static_cast<std::size_t>(kClipWidth) * kClipHeight * 3;
  at::Tensor clips = torch::empty({n, k, kClipHeight, kClipWidth, 3}, torch::kUInt8);
  std::uint8_t* data = clips.data_ptr<std::uint8_t>();
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < k; ++j) {
      std::memcpy(data + (i * k + j) * image_bytes, request.candidates[i].clip[j].data.data(),
                  image_bytes);
    }
  }
  return {clips};
}

// encode_actions' arguments: the current frame uint8 [224, 448, 3], the
// candidates' keyframe joints float32 [N, K, 9] and gripper commands [N, K].
// Throws PolicyError for a current frame that is not 448 x 224 RGB, a
// candidate without keyframe joints, keyframe counts that differ between
// candidates, or gripper commands that are not one per keyframe.
template <typename FailFn>
std::vector<c10::IValue> ActionInputs(const ScoringRequest& request, const FailFn& fail) {
  CheckImage(request.current_rgb, "the current frame", fail);
  const int64_t n = static_cast<int64_t>(request.candidates.size());
  const int64_t k = static_cast<int64_t>(request.candidates[0].keyframe_joints.size());
  for (int64_t i = 0; i < n; ++i) {
    const ScoringCandidate& c = request.candidates[i];
    const std::string who = "candidate " + std::to_string(i);
    if (c.keyframe_joints.empty()) {
      throw PolicyError(ErrorReason::kPolicyFailed, fail(who + " has no keyframe joints"));
    }
    if (static_cast<int64_t>(c.keyframe_joints.size()) != k) {
      throw PolicyError(
          ErrorReason::kPolicyFailed,
          fail(who + " has " + std::to_string(c.keyframe_joints.size()) +
               " keyframes, candidate 0 has " + std::to_string(k) + "; all must have the same"));
    }
    if (c.keyframe_gripper.size() != c.keyframe_joints.size()) {
      throw PolicyError(ErrorReason::kPolicyFailed,
                        fail(who + " has " + std::to_string(c.keyframe_gripper.size()) +
                             " gripper commands for " + std::to_string(c.keyframe_joints.size()) +
                             " keyframes; expected one per keyframe"));
    }
  }
  at::Tensor now = torch::empty({kClipHeight, kClipWidth, 3}, torch::kUInt8);
  std::memcpy(now.data_ptr<std::uint8_t>(), request.current_rgb.data.data(),
              request.current_rgb.data.size());
  at::Tensor joints = torch::empty({n, k, scenes::kNumJoints}, torch::kFloat);
  at::Tensor gripper = torch::empty({n, k}, torch::kFloat);
  float* q = joints.data_ptr<float>();
  float* g = gripper.data_ptr<float>();
  for (int64_t i = 0; i < n; ++i) {
    const ScoringCandidate& c = request.candidates[i];
    for (int64_t j = 0; j < k; ++j) {
      for (int d = 0; d < scenes::kNumJoints; ++d) {
        *q++ = static_cast<float>(c.keyframe_joints[j][d]);
      }
      *g++ = static_cast<float>(c.keyframe_gripper[j]);
    }
  }
  return {now, joints, gripper};
}

}  // namespace

struct MiniBackend::Model {
  torch::jit::Module module;
  // Prompt -> float32 [D] embedding. Touched by the calling thread only.
  std::unordered_map<std::string, at::Tensor> text_cache;
  int64_t dim = 0;  // D, once an output has shown it
};

std::string DefaultMiniWeights() {
  return std::string(WISER_SOURCE_DIR) + "/mini/weights/wiser-mini.pt";
}

std::string DefaultGwmWeights() {
  return std::string(WISER_SOURCE_DIR) + "/mini/weights/gwm/wiser-gwm.pt";
}

MiniBackend::MiniBackend(MiniOptions options) : options_(std::move(options)) {
  if (options_.weights.empty()) options_.weights = DefaultMiniWeights();
  if (options_.threads < 1) {
    throw std::invalid_argument("mini backend: threads must be >= 1, got " +
                                std::to_string(options_.threads));
  }
  const std::string& path = options_.weights;
  std::error_code error;
  const bool exists = std::filesystem::exists(path, error);
  const bool is_file = std::filesystem::is_regular_file(path, error);
  if (!is_file || !std::ifstream(path, std::ios::binary).good()) {
    throw std::invalid_argument(
        "mini backend: the weights file " + path +
        (!exists ? " does not exist" : is_file ? " cannot be read" : " is not a regular file") +
        "; make it with `/usr/bin/python3 -m mini.train` (wiser-mini) or `-m mini.gwm` (its "
        "world model; docs/scoring.md, \"The mini backend\"), or pass another TorchScript file "
        "with --backend-weights PATH");
  }
  model_ = std::make_unique<Model>();
  try {
    model_->module = torch::jit::load(path, torch::kCPU);
  } catch (const c10::Error& e) {
    throw std::invalid_argument("mini backend: " + path + " is not a TorchScript module: " +
                                Shorten(e.what_without_backtrace()));
  } catch (const std::exception& e) {
    throw std::invalid_argument("mini backend: " + path +
                                " is not a TorchScript module: " + Shorten(e.what()));
  }
  // An action-conditioned world model (GWM-MPC-AC) has encode_actions in
  // place of encode_clips.
  action_conditioned_ = model_->module.find_method("encode_actions").has_value();
  const std::vector<std::string> methods = {
      "encode_text", action_conditioned_ ? "encode_actions" : "encode_clips"};
  for (const std::string& method : methods) {
    if (!model_->module.find_method(method)) {
      throw std::invalid_argument("mini backend: the TorchScript module " + path +
                                  " has no method " + method +
                                  "; expected encode_text(texts: List[str]) and "
                                  "encode_clips(clips: Tensor), or encode_actions(now: Tensor, "
                                  "joints: Tensor, gripper: Tensor) (docs/scoring.md)");
    }
  }
  model_->module.eval();

  // Inside the source tree the path is recorded relative to it, so that runs
  // made from two checkouts describe the committed weights alike.
  const std::string source_dir = std::string(WISER_SOURCE_DIR) + "/";
  const std::string recorded =
      path.rfind(source_dir, 0) == 0 ? path.substr(source_dir.size()) : path;
  description_ = {
      {"backend", "mini"},
      {"model", "wiser-mini"},
      {"weights", recorded},
      {"weights_sha256", common::FileSha256Digest(path)},
      {"privileged", false},
      {"trained_here", true},
      {"threads", options_.threads},
      {"score", action_conditioned_ ? "dot(encode_actions(current frame, keyframe joints, keyframe "
                                      "gripper), encode_text([phase prompt]))"
                                    : "dot(encode_clips(clip), encode_text([phase prompt]))"}};
  // Only an action-conditioned module says so: a clip module's description
  // (and so the identity of the runs made with one) is as it was.
  if (action_conditioned_) description_["action_input"] = "keyframe joints and gripper";
  const std::string manifest_path = FindManifest(path);
  if (!manifest_path.empty()) {
    const json manifest = ReadManifest(manifest_path);
    description_["manifest"] = manifest_path.rfind(source_dir, 0) == 0
                                   ? manifest_path.substr(source_dir.size())
                                   : manifest_path;
    // zero_shot: mini/probe.py's retrieval figures on the catalog, where the
    // manifest has them (the leaderboard shows them with the run).
    // compares_with: the paper's group a world model stands for (mini/gwm.py writes it for
    // an ablation); the planner declares it.
    for (const char* key : {"revision", "seed", "zero_shot", "mini_weights_sha256", "demos_sha256",
                            "compares_with"}) {
      if (manifest.contains(key)) description_[key] = manifest[key];
    }
    // A GWM export names itself ("wiser-mini GWM (z-direct)").
    if (manifest.contains("model") && manifest["model"].is_string()) {
      description_["model"] = manifest["model"];
    }
  }
}

MiniBackend::~MiniBackend() = default;

std::string MiniBackend::Fail(const std::string& detail) const {
  return "mini backend (" + options_.weights + "): " + detail;
}

ScoringResult MiniBackend::Score(const ScoringRequest& request) {
  ScoringResult result;
  if (request.candidates.empty()) return result;
  const bool pick = request.phase == Phase::kPick;
  const std::string& prompt = pick ? request.pick_prompt : request.place_prompt;
  if (prompt.empty()) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail(std::string("the request's ") + (pick ? "pick" : "place") +
                           " prompt is empty"));
  }
  const int64_t n = static_cast<int64_t>(request.candidates.size());
  const auto fail = [this](const std::string& detail) { return Fail(detail); };
  const char* method = action_conditioned_ ? "encode_actions" : "encode_clips";
  std::vector<c10::IValue> inputs =
      action_conditioned_ ? ActionInputs(request, fail) : ClipInputs(request, fail);

  if (thread_intra_op_threads != options_.threads) {
    at::set_num_threads(options_.threads);
    thread_intra_op_threads = options_.threads;
  }
  bool cache_hit = false;
  double text_ms = 0;
  double clip_ms = 0;
  try {
    c10::InferenceMode inference;
    common::Stopwatch stopwatch;
    at::Tensor text;
    const auto cached = model_->text_cache.find(prompt);
    if (cached != model_->text_cache.end()) {
      cache_hit = true;
      text = cached->second;
    } else {
      c10::List<std::string> texts;
      texts.push_back(prompt);
      const at::Tensor out = CheckEmbeddings(model_->module.run_method("encode_text", texts),
                                             "encode_text", 1, model_->dim);
      model_->dim = out.size(1);
      text = out[0].clone();
      if (model_->text_cache.size() >= kTextCacheEntries) model_->text_cache.clear();
      model_->text_cache.emplace(prompt, text);
    }
    text_ms = stopwatch.milliseconds();

    stopwatch.Restart();
    const at::Tensor z = CheckEmbeddings(model_->module.get_method(method)(std::move(inputs)),
                                         method, n, model_->dim);
    model_->dim = z.size(1);
    const at::Tensor scores = z.matmul(text).contiguous();
    const float* values = scores.data_ptr<float>();
    result.scores.assign(values, values + n);
    clip_ms = stopwatch.milliseconds();
  } catch (const BadOutput& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, Fail(e.what()));
  } catch (const c10::Error& e) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail("the module failed: " + Shorten(e.what_without_backtrace())));
  } catch (const std::exception& e) {  // TorchScript's raise: torch::jit::JITException
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail("the module failed: " + Shorten(e.what())));
  }
  result.diagnostics = {{"text_ms", text_ms},
                        {action_conditioned_ ? "actions_ms" : "clip_ms", clip_ms},
                        {"text_cache_hit", cache_hit},
                        {"embedding_dim", model_->dim}};
  return result;
}

json MiniBackend::Describe() const { return description_; }

}  // namespace wiser::policies
