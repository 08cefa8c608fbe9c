#include "policies/scoring/http/gwm_server_backend.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "policies/scoring/http/http_client.h"
#include "policies/scoring/http/png_base64.h"

namespace wiser::policies {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr double kSoftmaxSumTolerance = 1e-3;
constexpr const char* kAnswerShape =
    "expected {\"scores\": [N numbers], \"softmax\": [N numbers], \"argmax\": int}";

std::string Number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

// `answer[name]` as N finite numbers; throws std::runtime_error otherwise.
std::vector<double> FiniteArray(const json& answer, const char* name, std::size_t n) {
  if (!answer.contains(name)) {
    throw std::runtime_error(std::string("the answer lacks '") + name + "' (" + kAnswerShape + ")");
  }
  const json& values = answer[name];
  if (!values.is_array()) {
    throw std::runtime_error(std::string("'") + name +
                             "' is not an array: " + BodySnippet(values.dump()));
  }
  if (values.size() != n) {
    throw std::runtime_error(std::string("'") + name + "' has " + std::to_string(values.size()) +
                             " values for " + std::to_string(n) + " candidates");
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (!values[i].is_number()) {
      throw std::runtime_error(std::string("'") + name + "'[" + std::to_string(i) +
                               "] is not a number: " + values[i].dump());
    }
    const double value = values[i].get<double>();
    if (!std::isfinite(value)) {
      throw std::runtime_error(std::string("'") + name + "'[" + std::to_string(i) +
                               "] is not finite (" + Number(value) + ")");
    }
    out.push_back(value);
  }
  return out;
}

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

json Rows(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

GwmServerBackend::GwmServerBackend(GwmServerOptions options) : options_(std::move(options)) {
  if (options_.endpoint.empty()) {
    throw std::invalid_argument(
        "gwm-server backend: endpoint is empty; expected e.g. http://HOST:PORT");
  }
  HttpClientOptions http;
  http.timeout = options_.timeout;
  http.retries = options_.retries;
  http.initial_backoff = options_.initial_backoff;
  try {
    client_ = std::make_unique<HttpClient>(options_.endpoint, http);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("gwm-server backend: ") + e.what());
  }
  endpoint_ = client_->base_url();

  HttpResponse health;
  try {
    health = client_->Get("/health");
  } catch (const HttpError& e) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail(std::string("no answer to the health check: ") + e.what() +
                           "; start the scoring server from the paper's code release and pass "
                           "its URL (docs/scoring.md)"));
  }
  if (health.status != 200) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail("GET /health answered HTTP " + std::to_string(health.status) +
                           " (not ready): " + BodySnippet(health.body)));
  }
  health_ = json::parse(health.body, nullptr, /*allow_exceptions=*/false);
  if (health_.is_discarded()) health_ = nullptr;
}

GwmServerBackend::~GwmServerBackend() = default;

std::string GwmServerBackend::Fail(const std::string& detail) const {
  return "gwm-server backend at " + endpoint_ + ": " + detail;
}

json GwmServerBackend::ScoreRequestJson(const ScoringRequest& request) const {
  const auto fail = [&](const std::string& detail) {
    return PolicyError(ErrorReason::kPolicyFailed, Fail(detail));
  };
  if (request.instruction.empty()) throw fail("the request's instruction is empty");
  if (!AllFinite(request.intrinsics) || !AllFinite(request.X_WC.matrix())) {
    throw fail("the request's intrinsics or X_WC hold non-finite values");
  }
  json body = json::object();
  try {
    body["rgb_png_b64"] = Base64Encode(EncodePng(request.current_rgb));
  } catch (const std::exception& e) {
    throw fail(std::string("the request's current_rgb: ") + e.what());
  }
  body["intrinsics"] = Rows(request.intrinsics);
  body["world_from_cam"] = Rows(request.X_WC.matrix());
  body["instruction"] = request.instruction;
  json candidates = json::array();
  for (std::size_t i = 0; i < request.candidates.size(); ++i) {
    const ScoringCandidate& candidate = request.candidates[i];
    const std::string label = "candidate " + std::to_string(i);
    const std::size_t t = candidate.keyframe_offsets.size();
    if (t == 0 || candidate.keyframe_joints.size() != t || candidate.keyframe_gripper.size() != t) {
      throw fail(label + " has " + std::to_string(t) + " keyframe offsets, " +
                 std::to_string(candidate.keyframe_joints.size()) + " keyframe joint vectors and " +
                 std::to_string(candidate.keyframe_gripper.size()) +
                 " gripper values; they must be equal and > 0");
    }
    json positions = json::array();
    for (const scenes::JointVector& q : candidate.keyframe_joints) {
      json arm = json::array();
      for (int j = 0; j < 7; ++j) {
        if (!std::isfinite(q[j])) throw fail(label + " has a non-finite joint position");
        arm.push_back(q[j]);
      }
      positions.push_back(std::move(arm));
    }
    for (double g : candidate.keyframe_gripper) {
      if (!std::isfinite(g)) throw fail(label + " has a non-finite gripper value");
    }
    json entry = json::object();
    entry["positions"] = std::move(positions);
    entry["t"] = candidate.keyframe_offsets;
    entry["gripper"] = candidate.keyframe_gripper;
    candidates.push_back(std::move(entry));
  }
  body["candidates"] = std::move(candidates);
  return body;
}

ScoringResult GwmServerBackend::Score(const ScoringRequest& request) {
  ScoringResult result;
  const std::size_t n = request.candidates.size();
  if (n == 0) return result;
  std::string body = ScoreRequestJson(request).dump();

  const Clock::time_point start = Clock::now();
  HttpResponse response;
  try {
    response = client_->Post("/score", std::move(body));
  } catch (const HttpError& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, Fail(e.what()));
  }
  const double http_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (response.status != 200) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail("POST /score answered HTTP " + std::to_string(response.status) + ": " +
                           BodySnippet(response.body)));
  }
  json answer;
  std::string parse_error;
  try {
    answer = json::parse(response.body);
  } catch (const json::exception& e) {
    // Also where non-finite numbers end up: NaN and Infinity are not JSON,
    // and nlohmann rejects numbers that overflow a double.
    parse_error = JsonErrorText(e);
  }
  if (!parse_error.empty() || !answer.is_object()) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      Fail(std::string("the answer to POST /score is not a JSON object (") +
                           (parse_error.empty() ? "" : parse_error + "; ") + kAnswerShape +
                           "): " + BodySnippet(response.body)));
  }
  try {
    std::vector<double> scores = FiniteArray(answer, "scores", n);
    const std::vector<double> softmax = FiniteArray(answer, "softmax", n);
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (softmax[i] < 0.0 || softmax[i] > 1.0) {
        throw std::runtime_error("'softmax'[" + std::to_string(i) + "] = " + Number(softmax[i]) +
                                 " is outside [0, 1]");
      }
      sum += softmax[i];
    }
    if (std::abs(sum - 1.0) > kSoftmaxSumTolerance) {
      throw std::runtime_error("'softmax' sums to " + Number(sum) + "; expected 1 (within " +
                               Number(kSoftmaxSumTolerance) + ")");
    }
    if (!answer.contains("argmax")) {
      throw std::runtime_error(std::string("the answer lacks 'argmax' (") + kAnswerShape + ")");
    }
    const json& argmax_json = answer["argmax"];
    if (!argmax_json.is_number_integer()) {
      throw std::runtime_error("'argmax' is not an integer: " + argmax_json.dump());
    }
    const long long argmax = argmax_json.get<long long>();
    if (argmax < 0 || argmax >= static_cast<long long>(n)) {
      throw std::runtime_error("'argmax' " + std::to_string(argmax) +
                               " is out of range; valid: 0.." + std::to_string(n - 1));
    }
    const std::size_t best =
        static_cast<std::size_t>(std::max_element(scores.begin(), scores.end()) - scores.begin());
    if (scores[argmax] < scores[best]) {
      throw std::runtime_error("'argmax' " + std::to_string(argmax) +
                               " is not at a highest score (scores[" + std::to_string(argmax) +
                               "] = " + Number(scores[argmax]) + " < scores[" +
                               std::to_string(best) + "] = " + Number(scores[best]) + ")");
    }
    result.scores = std::move(scores);
    result.diagnostics = {{"softmax", softmax},
                          {"argmax", argmax},
                          {"http_ms", http_ms},
                          {"attempts", response.attempts}};
  } catch (const std::runtime_error& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, Fail(e.what()));
  }
  return result;
}

nlohmann::json GwmServerBackend::Describe() const {
  json description = {{"backend", "gwm-server"},     {"endpoint", endpoint_},
                      {"privileged", false},         {"timeout_ms", options_.timeout.count()},
                      {"retries", options_.retries}, {"health", health_}};
  if (health_.is_object() && health_.contains("model")) description["model"] = health_["model"];
  return description;
}

}  // namespace wiser::policies
