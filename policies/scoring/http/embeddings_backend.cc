#include "policies/scoring/http/embeddings_backend.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/parallel_for.h"
#include "policies/scoring/http/http_client.h"
#include "policies/scoring/http/png_base64.h"

namespace wiser::policies {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kPath = "/v1/embeddings";

// common::ParallelFor over the jobs in [0, n), fn(job, worker), with an error
// per job instead of the first one thrown: an exception ends its job, is kept
// in errors[job], and stops the jobs not yet started (when one request fails
// after its retries, the others would most likely fail the same way, each
// after its own retries). The caller reports the failed job of the lowest
// index, so which error is reported does not depend on thread timing.
void ParallelForCollectingErrors(int n, int workers, const std::function<void(int, int)>& fn,
                                 std::vector<std::exception_ptr>& errors) {
  errors.assign(n, nullptr);
  std::atomic<bool> failed{false};
  common::ParallelFor(
      static_cast<std::size_t>(n), workers,
      [&](int worker, std::size_t job) {
        try {
          fn(static_cast<int>(job), worker);
        } catch (...) {
          errors[job] = std::current_exception();
          failed = true;
        }
      },
      &failed);
}

std::string ImageUrl(const scenes::ImageRgb8& image, double scale) {
  if (scale == 1.0 || image.width <= 0 || image.height <= 0 ||
      image.data.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    return PngDataUrl(image);  // unchanged, or EncodePng reports what is wrong
  }
  const int width = std::max(1, static_cast<int>(std::lround(image.width * scale)));
  const int height = std::max(1, static_cast<int>(std::lround(image.height * scale)));
  const cv::Mat source(image.height, image.width, CV_8UC3,
                       const_cast<std::uint8_t*>(image.data.data()));
  scenes::ImageRgb8 scaled;
  scaled.width = width;
  scaled.height = height;
  scaled.data.resize(static_cast<std::size_t>(width) * height * 3);
  cv::Mat target(height, width, CV_8UC3, scaled.data.data());
  cv::resize(source, target, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return PngDataUrl(scaled);
}

json TextItem(const std::string& text) {
  json item = json::object();
  item["type"] = "text";
  item["text"] = text;
  return item;
}

json Message(const std::string& role, json content) {
  json message = json::object();
  message["role"] = role;
  message["content"] = std::move(content);
  return message;
}

// One request body (see embeddings_backend.h).
std::string RequestBody(const EmbeddingsOptions& options, const std::string& system,
                        const std::vector<const scenes::ImageRgb8*>& images,
                        const std::string& text) {
  json user = json::array();
  for (const scenes::ImageRgb8* image : images) {
    json item = json::object();
    item["type"] = "image_url";
    item["image_url"] = json{{"url", ImageUrl(*image, options.image_scale)}};
    user.push_back(std::move(item));
  }
  if (!text.empty()) user.push_back(TextItem(text));
  json body = json::object();
  body["model"] = options.model;
  body["messages"] = json::array({Message("system", json::array({TextItem(system)})),
                                  Message("user", std::move(user)), Message("assistant", "")});
  body["continue_final_message"] = true;
  body["add_special_tokens"] = true;
  body["encoding_format"] = "float";
  return body.dump();
}

// data[0].embedding of a 200 answer; throws std::runtime_error naming what is wrong.
std::vector<double> ParseEmbedding(const HttpResponse& response) {
  if (response.status != 200) {
    throw std::runtime_error(std::string("POST ") + kPath + " answered HTTP " +
                             std::to_string(response.status) + ": " + BodySnippet(response.body));
  }
  json answer;
  try {
    answer = json::parse(response.body);
  } catch (const json::exception& e) {
    // Also where non-finite numbers end up: NaN and Infinity are not JSON,
    // and nlohmann rejects numbers that overflow a double.
    throw std::runtime_error("the answer is not JSON (" + JsonErrorText(e) +
                             "): " + BodySnippet(response.body));
  }
  const bool has_embedding =
      answer.is_object() && answer.contains("data") && answer["data"].is_array() &&
      !answer["data"].empty() && answer["data"][0].is_object() &&
      answer["data"][0].contains("embedding") && answer["data"][0]["embedding"].is_array();
  if (!has_embedding) {
    throw std::runtime_error(
        "the answer has no data[0].embedding (an array of numbers; expected "
        "{\"data\": [{\"embedding\": [...], \"index\": 0}], ...}): " +
        BodySnippet(response.body));
  }
  const json& values = answer["data"][0]["embedding"];
  if (values.empty()) throw std::runtime_error("data[0].embedding is empty");
  std::vector<double> embedding;
  embedding.reserve(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!values[i].is_number()) {
      throw std::runtime_error("data[0].embedding[" + std::to_string(i) +
                               "] is not a number: " + values[i].dump());
    }
    const double value = values[i].get<double>();
    if (!std::isfinite(value)) {
      throw std::runtime_error("data[0].embedding[" + std::to_string(i) + "] is not finite (" +
                               std::to_string(value) + ")");
    }
    embedding.push_back(value);
  }
  return embedding;
}

double Norm(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x * x;
  return std::sqrt(sum);
}

}  // namespace

EmbeddingsBackend::EmbeddingsBackend(EmbeddingsOptions options) : options_(std::move(options)) {
  const auto bad = [](const std::string& what) {
    return std::invalid_argument("embeddings backend: " + what);
  };
  if (options_.endpoint.empty()) throw bad("endpoint is empty; expected e.g. http://HOST:8000");
  if (options_.model.empty()) throw bad("model is empty; expected e.g. Qwen/Qwen3-VL-Embedding-8B");
  if (options_.max_concurrent_requests < 1) {
    throw bad("max_concurrent_requests " + std::to_string(options_.max_concurrent_requests) +
              "; valid: >= 1");
  }
  if (!(options_.image_scale > 0.0 && options_.image_scale <= 1.0)) {
    std::ostringstream value;
    value << options_.image_scale;
    throw bad("image_scale " + value.str() + "; valid: (0, 1]");
  }
  if (options_.embedding_dim < 0) {
    throw bad("embedding_dim " + std::to_string(options_.embedding_dim) +
              "; valid: 0 (any) or the model's length");
  }
  HttpClientOptions http;
  http.timeout = options_.timeout;
  http.retries = options_.retries;
  http.initial_backoff = options_.initial_backoff;
  try {
    for (int i = 0; i < options_.max_concurrent_requests; ++i) {
      clients_.push_back(std::make_unique<HttpClient>(options_.endpoint, http));
    }
  } catch (const std::invalid_argument& e) {
    throw bad(e.what());
  }
  endpoint_ = clients_.front()->base_url();
  expected_dim_ = options_.embedding_dim;
}

EmbeddingsBackend::~EmbeddingsBackend() = default;

std::string EmbeddingsBackend::Fail(const std::string& detail) const {
  return "embeddings backend at " + endpoint_ + ": " + detail;
}

const std::vector<double>* EmbeddingsBackend::CacheFind(const CacheKey& key) {
  const auto found = cache_index_.find(key);
  if (found == cache_index_.end()) return nullptr;
  cache_list_.splice(cache_list_.begin(), cache_list_, found->second);
  return &found->second->second;
}

void EmbeddingsBackend::CacheInsert(const CacheKey& key, const std::vector<double>& embedding) {
  if (options_.cache_entries == 0 || cache_index_.count(key) != 0) return;
  cache_list_.emplace_front(key, embedding);
  cache_index_[key] = cache_list_.begin();
  while (cache_list_.size() > options_.cache_entries) {
    cache_index_.erase(cache_list_.back().first);
    cache_list_.pop_back();
  }
}

// One embedding request of a Score call: job 0 embeds the task, job 1 + i
// candidate i.
struct EmbeddingsBackend::Job {
  std::string label;
  const std::string* system = nullptr;
  std::vector<const scenes::ImageRgb8*> images;
  const std::string* text = nullptr;
  std::string body;
  CacheKey key;
  std::vector<double> embedding;
  bool sent = false;
};

ScoringResult EmbeddingsBackend::Score(const ScoringRequest& request) {
  ScoringResult result;
  const bool pick = request.phase == Phase::kPick;
  const std::string& prompt = pick ? request.pick_prompt : request.place_prompt;
  const char* prompt_name = pick ? "pick_prompt" : "place_prompt";
  if (request.candidates.empty()) {
    result.diagnostics = {{"requests_sent", 0}, {"cache_hits", 0}};
    return result;
  }
  if (prompt.empty()) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail(std::string("the request's ") + prompt_name + " is empty (phase " +
                           (pick ? "pick" : "place") + ")"));
  }

  for (const auto& [name, image] : {std::pair{"first_rgb", &request.first_rgb},
                                    std::pair{"current_rgb", &request.current_rgb}}) {
    if (image->width <= 0 || image->height <= 0) {
      throw PolicyError(
          ErrorReason::kPolicyFailed,
          Fail(std::string("the request's ") + name + " is empty (" + std::to_string(image->width) +
               " x " + std::to_string(image->height) + ")"));
    }
  }

  std::vector<Job> jobs = MakeJobs(request, prompt, prompt_name);
  const Sent sent = Embed(jobs);

  // Cosine similarity of each candidate to the task.
  const int n = static_cast<int>(jobs.size());
  const std::vector<double>& task = jobs[0].embedding;
  const double task_norm = Norm(task);
  result.scores.reserve(n - 1);
  for (int i = 1; i < n; ++i) {
    const std::vector<double>& z = jobs[i].embedding;
    double dot = 0;
    for (std::size_t k = 0; k < z.size(); ++k) dot += z[k] * task[k];
    result.scores.push_back(dot / (Norm(z) * task_norm));
  }
  result.diagnostics = {{"requests_sent", sent.requests},
                        {"cache_hits", sent.cache_hits},
                        {"embedding_dim", expected_dim_},
                        {"task_prompt", prompt},
                        {"http_ms", sent.http_ms}};
  return result;
}

std::vector<EmbeddingsBackend::Job> EmbeddingsBackend::MakeJobs(const ScoringRequest& request,
                                                                const std::string& prompt,
                                                                const char* prompt_name) const {
  const int n = static_cast<int>(request.candidates.size()) + 1;
  std::vector<Job> jobs(n);
  jobs[0].label = std::string("task embedding (") + prompt_name + ")";
  jobs[0].system = &options_.task_system_prompt;
  jobs[0].images = {&request.first_rgb, &request.current_rgb};
  jobs[0].text = &prompt;
  for (int i = 1; i < n; ++i) {
    const ScoringCandidate& candidate = request.candidates[i - 1];
    jobs[i].label = "candidate " + std::to_string(i - 1);
    if (candidate.clip.empty()) {
      throw PolicyError(ErrorReason::kPolicyFailed, Fail(jobs[i].label + " has an empty clip"));
    }
    jobs[i].system = &options_.candidate_system_prompt;
    for (const scenes::ImageRgb8& image : candidate.clip) jobs[i].images.push_back(&image);
    jobs[i].text = &options_.candidate_text;
  }
  return jobs;
}

void EmbeddingsBackend::RethrowFirst(const std::vector<Job>& jobs,
                                     const std::vector<std::exception_ptr>& errors) const {
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (errors[i] == nullptr) continue;
    try {
      std::rethrow_exception(errors[i]);
    } catch (const std::exception& e) {
      throw PolicyError(ErrorReason::kPolicyFailed, Fail(jobs[i].label + ": " + e.what()));
    }
  }
}

EmbeddingsBackend::Sent EmbeddingsBackend::Embed(std::vector<Job>& jobs) {
  const int n = static_cast<int>(jobs.size());
  const int workers = static_cast<int>(clients_.size());
  std::vector<std::exception_ptr> errors;

  // 1. Request bodies (PNG encoding dominates: in parallel).
  ParallelForCollectingErrors(
      n, workers,
      [&](int i, int) {
        Job& job = jobs[i];
        job.body = RequestBody(options_, *job.system, job.images, *job.text);
        job.key = {std::hash<std::string>{}(job.body), job.body.size()};
      },
      errors);
  RethrowFirst(jobs, errors);

  // 2. The cache, and duplicates within this call.
  Sent sent;
  std::vector<int> to_send;
  std::vector<int> duplicate_of(n, -1);
  std::unordered_map<CacheKey, int, CacheKeyHash> first_with_key;
  for (int i = 0; i < n; ++i) {
    if (const std::vector<double>* cached = CacheFind(jobs[i].key)) {
      jobs[i].embedding = *cached;
      ++sent.cache_hits;
    } else if (const auto [it, inserted] = first_with_key.emplace(jobs[i].key, i); !inserted) {
      duplicate_of[i] = it->second;
      ++sent.cache_hits;
    } else {
      to_send.push_back(i);
    }
  }

  // 3. The requests.
  sent.requests = static_cast<int>(to_send.size());
  sent.http_ms = Send(jobs, to_send);

  // 4. Check lengths in job order (deterministic whichever thread answered
  // first), then fill duplicates and the cache.
  for (int i = 0; i < n; ++i) {
    if (duplicate_of[i] >= 0) continue;
    CheckEmbedding(jobs[i]);
  }
  for (int i = 0; i < n; ++i) {
    if (duplicate_of[i] >= 0) jobs[i].embedding = jobs[duplicate_of[i]].embedding;
    if (jobs[i].sent) CacheInsert(jobs[i].key, jobs[i].embedding);
  }
  return sent;
}

double EmbeddingsBackend::Send(std::vector<Job>& jobs, const std::vector<int>& to_send) {
  // Up to `workers` requests at once, each worker on its own client.
  const int workers = static_cast<int>(clients_.size());
  const Clock::time_point http_start = Clock::now();
  std::vector<std::exception_ptr> send_errors;
  ParallelForCollectingErrors(
      static_cast<int>(to_send.size()), workers,
      [&](int k, int worker) {
        Job& job = jobs[to_send[k]];
        std::string body = std::move(job.body);
        try {
          job.embedding = ParseEmbedding(clients_[worker]->Post(kPath, std::move(body)));
        } catch (const HttpError& e) {
          std::string hint;
          if (e.kind() == HttpError::Kind::kConnect) {
            hint = "; is the embeddings server running? start one with `vllm serve " +
                   options_.model + " --runner pooling` (docs/scoring.md)";
          } else if (e.kind() == HttpError::Kind::kTimeout) {
            hint = "; raise the timeout (" + std::to_string(options_.timeout.count()) +
                   " ms) if the server is just slow";
          }
          throw std::runtime_error(e.what() + hint);
        }
        job.sent = true;
      },
      send_errors);
  const double http_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - http_start).count();
  std::vector<std::exception_ptr> errors(jobs.size(), nullptr);
  for (std::size_t k = 0; k < to_send.size(); ++k) errors[to_send[k]] = send_errors[k];
  RethrowFirst(jobs, errors);
  return http_ms;
}

void EmbeddingsBackend::CheckEmbedding(const Job& job) {
  const int dim = static_cast<int>(job.embedding.size());
  if (expected_dim_ == 0) expected_dim_ = dim;
  if (dim != expected_dim_) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail(job.label + ": embedding has " + std::to_string(dim) +
                           " values; expected " + std::to_string(expected_dim_) +
                           (options_.embedding_dim > 0 ? " (embedding_dim option)"
                                                       : " (the length of earlier embeddings)")));
  }
  if (Norm(job.embedding) == 0.0) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail(job.label + ": embedding is all zeros (cannot normalise)"));
  }
}

nlohmann::json EmbeddingsBackend::Describe() const {
  return {
      {"backend", "embeddings"},
      {"endpoint", endpoint_},
      {"model", options_.model},
      {"privileged", false},
      {"system_prompts",
       {{"task", options_.task_system_prompt}, {"candidate", options_.candidate_system_prompt}}},
      {"candidate_text", options_.candidate_text},
      {"score", "cosine(candidate embedding, task embedding)"},
      {"request_flags",
       {{"continue_final_message", true},
        {"add_special_tokens", true},
        {"encoding_format", "float"}}},
      {"image_scale", options_.image_scale},
      {"max_concurrent_requests", options_.max_concurrent_requests},
      {"cache_entries", options_.cache_entries},
      {"timeout_ms", options_.timeout.count()},
      {"retries", options_.retries},
      {"embedding_dim", options_.embedding_dim}};
}

}  // namespace wiser::policies
