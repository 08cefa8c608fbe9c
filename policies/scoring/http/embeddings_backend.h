// The `embeddings` scoring backend: GWM-MPC's semantic scorer without a learned
// world model, through any OpenAI-compatible /v1/embeddings server that takes
// multimodal chat messages (vLLM serving Qwen3-VL-Embedding with
// `--runner pooling`; see docs/scoring.md).
//
// Scoring one request (the paper's score function, appendix "Score Function
// Design"): the task embedding z_g = embed(system = task_system_prompt,
// user = [first_rgb, current_rgb, the phase's sub-task prompt]); each
// candidate's embedding z_n = embed(system = candidate_system_prompt,
// user = [the candidate's clip images, then candidate_text if not empty]);
// score_n = cos(z_n, z_g), both L2-normalised (in [-1, 1], higher is better).
// The planner applies the softmax and picks the phase.
//
// Requests. One POST /v1/embeddings per embedding, body
//   {"model": M, "messages": [system, user, {"role": "assistant", "content": ""}],
//    "continue_final_message": true, "add_special_tokens": true,
//    "encoding_format": "float"}
// (vLLM needs both flags for this model to match its reference embedder);
// images go as PNG data URLs. Up to max_concurrent_requests requests are in
// flight at once, each on its own kept-alive connection; with 1 they are sent
// in order on one connection (the paper embeds sequentially, and batching can
// change the server's numerics). An LRU cache keyed by a hash of the exact
// request body (64-bit std::hash plus the body length; a collision is
// astronomically unlikely at these sizes) keeps identical requests, within a
// call or across calls, from being sent twice.
//
// Errors: Score() throws PolicyError(kPolicyFailed, "embeddings backend at
// URL: ...") when the server is absent (after the retries), answers a status
// other than 200 (the message holds the status and the first 500 bytes of the
// body), answers something without data[0].embedding, an embedding whose
// length differs from the earlier ones (or from embedding_dim), a non-finite
// or all-zero embedding, or when the request itself is unusable (an empty
// prompt, image or clip).
//
// Threading: one caller at a time (ScoringBackend's contract). Score() runs
// its requests on up to max_concurrent_requests short-lived threads, each with
// its own HttpClient; results do not depend on which thread sent what.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <list>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "policies/scoring/scoring_backend.h"

namespace wiser::policies {

class HttpClient;

struct EmbeddingsOptions {
  // The paper's retrieval system prompt for the task embedding.
  static constexpr const char* kDefaultTaskSystemPrompt =
      "Retrieve the video which can best finish the manipulation task specified by the user, "
      "given the layout of the workspace and the current frame observation.";
  // Qwen3-VL-Embedding's default instruction, for the candidate clips.
  static constexpr const char* kDefaultCandidateSystemPrompt = "Represent the user's input.";

  // Server base URL; requests go to ENDPOINT/v1/embeddings.
  std::string endpoint = "http://127.0.0.1:8000";
  std::string model = "Qwen/Qwen3-VL-Embedding-8B";
  std::string task_system_prompt = kDefaultTaskSystemPrompt;
  std::string candidate_system_prompt = kDefaultCandidateSystemPrompt;
  // Text appended after a candidate's clip images; "" sends images only.
  std::string candidate_text;
  // Per attempt of one request (the first requests after a server start can
  // be slow while it warms up).
  std::chrono::milliseconds timeout{120000};
  // Retries per request on connect errors, timeouts and 5xx answers.
  int retries = 3;
  std::chrono::milliseconds initial_backoff{500};
  // Requests in flight at once (>= 1).
  int max_concurrent_requests = 1;
  // LRU cache capacity in embeddings (0 disables the cache; identical
  // requests within one Score call are still sent once).
  std::size_t cache_entries = 1024;
  // Factor applied to every image's width and height before encoding, in
  // (0, 1]; 1 sends images unchanged (448 x 224 main camera), 0.5 sends
  // 224 x 112 (OpenCV INTER_AREA).
  double image_scale = 1.0;
  // Expected embedding length (4096 for Qwen3-VL-Embedding-8B); 0 accepts the
  // length of the first answer and then requires it from every later one.
  int embedding_dim = 0;
};

class EmbeddingsBackend final : public ScoringBackend {
 public:
  // Connects lazily (the first Score). Throws std::invalid_argument naming the
  // option for an empty endpoint or model, a URL HttpClient rejects,
  // max_concurrent_requests < 1, retries < 0, a timeout <= 0,
  // image_scale outside (0, 1] or embedding_dim < 0.
  explicit EmbeddingsBackend(EmbeddingsOptions options);
  ~EmbeddingsBackend() override;

  // Scores of request.candidates in order (empty when there are none).
  // diagnostics: {"requests_sent", "cache_hits", "embedding_dim",
  // "task_prompt", "http_ms"}. Throws PolicyError as described above.
  ScoringResult Score(const ScoringRequest& request) override;

  // {"backend": "embeddings", "endpoint", "model", "privileged": false,
  //  "system_prompts": {"task", "candidate"}, "candidate_text", "score",
  //  "request_flags", "image_scale", "max_concurrent_requests",
  //  "cache_entries", "timeout_ms", "retries", "embedding_dim"}.
  nlohmann::json Describe() const override;

  const EmbeddingsOptions& options() const { return options_; }

 private:
  struct CacheKey {
    std::uint64_t hash = 0;
    std::size_t size = 0;
    bool operator==(const CacheKey& o) const { return hash == o.hash && size == o.size; }
  };
  struct CacheKeyHash {
    std::size_t operator()(const CacheKey& k) const {
      return k.hash ^ (k.size * 0x9E3779B97F4A7C15ull);
    }
  };
  using CacheList = std::list<std::pair<CacheKey, std::vector<double>>>;

  struct Job;  // one embedding request of a Score call (embeddings_backend.cc)
  // What Embed did, for the diagnostics.
  struct Sent {
    int requests = 0;    // requests sent
    int cache_hits = 0;  // jobs answered by the cache or by an identical job
    double http_ms = 0;  // wall time of the requests
  };

  // The jobs of one request; throws PolicyError for a candidate without clip.
  std::vector<Job> MakeJobs(const ScoringRequest& request, const std::string& prompt,
                            const char* prompt_name) const;
  // Fills every job's embedding: request bodies, the cache, the requests, the
  // checks. Throws PolicyError naming the failed job of the lowest index.
  Sent Embed(std::vector<Job>& jobs);
  // Sends the jobs `to_send` (indices into jobs) and returns the wall time (ms).
  double Send(std::vector<Job>& jobs, const std::vector<int>& to_send);
  // Throws PolicyError for an embedding of the wrong length or all zeros; the
  // first embedding fixes the length when no embedding_dim was given.
  void CheckEmbedding(const Job& job);
  // Throws PolicyError for the lowest-index job with an error, if any.
  void RethrowFirst(const std::vector<Job>& jobs,
                    const std::vector<std::exception_ptr>& errors) const;
  const std::vector<double>* CacheFind(const CacheKey& key);
  void CacheInsert(const CacheKey& key, const std::vector<double>& embedding);
  std::string Fail(const std::string& detail) const;

  EmbeddingsOptions options_;
  std::string endpoint_;  // normalised base URL
  // One client (one connection) per concurrent request slot.
  std::vector<std::unique_ptr<HttpClient>> clients_;
  // Length every embedding must have; 0 until the first answer unless
  // options_.embedding_dim set it.
  int expected_dim_ = 0;
  // LRU cache: most recently used at the front. Touched only by the calling
  // thread (between the parallel phases of Score), so no mutex.
  CacheList cache_list_;
  std::unordered_map<CacheKey, CacheList::iterator, CacheKeyHash> cache_index_;
};

}  // namespace wiser::policies
