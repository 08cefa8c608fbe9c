#include "policies/scoring/http/embeddings_backend.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/solid_image.h"
#include <nlohmann/json.hpp>

#include "tests/policies/scoring/fake_server.h"

namespace wiser::policies {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using testing::FakeServer;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kPick = "Pick up the red cube from the table";
constexpr const char* kPlace = "Place the grasped object to the left of the dog on the table";

using test_support::Solid;

// Candidate i's clip: the current frame, then five frames of colour (10 + i, 0, 0):
// the fake server's key for it is "rgb:<10 + i>,0,0".
ScoringRequest MakeRequest(int candidates) {
  ScoringRequest request;
  request.phase = Phase::kPick;
  request.instruction = "Pick up the red cube and place it onto the left of the dog";
  request.pick_prompt = kPick;
  request.place_prompt = kPlace;
  request.first_rgb = Solid(448, 224, 1, 2, 3);
  request.current_rgb = Solid(448, 224, 4, 5, 6);
  for (int i = 0; i < candidates; ++i) {
    ScoringCandidate candidate;
    candidate.keyframe_offsets = {0, 11, 23, 35, 47, 59};
    candidate.clip.push_back(request.current_rgb);
    for (int k = 1; k < 6; ++k) candidate.clip.push_back(Solid(448, 224, 10 + i, 0, 0));
    candidate.keyframe_joints.assign(6, scenes::JointVector{});
    candidate.keyframe_gripper.assign(6, 1.0);
    request.candidates.push_back(candidate);
  }
  return request;
}

// Embeddings the fake server answers (4-d), so that the cosines are known.
const char* kTable = R"({
  "Pick up the red cube from the table": [1, 0, 0, 0],
  "Place the grasped object to the left of the dog on the table": [0, 1, 0, 0],
  "rgb:10,0,0": [2, 0, 0, 0],
  "rgb:11,0,0": [0, 3, 0, 0],
  "rgb:12,0,0": [-1, 1, 0, 0],
  "rgb:13,0,0": [3, 4, 0, 0]
})";

EmbeddingsOptions Options(const FakeServer& server) {
  EmbeddingsOptions options;
  options.endpoint = server.url();
  options.model = "fake/embedder";
  options.timeout = milliseconds(30000);
  options.retries = 0;
  options.initial_backoff = milliseconds(10);
  return options;
}

// The PolicyError message of backend.Score(request); checks the reason.
std::string ScoreError(EmbeddingsBackend& backend, const ScoringRequest& request) {
  try {
    backend.Score(request);
  } catch (const PolicyError& e) {
    EXPECT_EQ(e.reason(), ErrorReason::kPolicyFailed);
    return e.what();
  }
  return "(no PolicyError)";
}

std::string OptionsError(const EmbeddingsOptions& options) {
  try {
    EmbeddingsBackend backend(options);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

const json& User(const json& record) { return record["body"]["messages"][1]["content"]; }

void ExpectPng(const json& item, int width, int height, std::vector<int> top_left) {
  ASSERT_EQ(item["type"], "image_url") << item.dump();
  const json& png = item["png"];
  EXPECT_EQ(png["width"], width);
  EXPECT_EQ(png["height"], height);
  EXPECT_EQ(png["bit_depth"], 8);
  EXPECT_EQ(png["color_type"], 2);
  EXPECT_EQ(png["top_left"].get<std::vector<int>>(), top_left);
}

TEST(EmbeddingsBackendTest, SendsTheDocumentedRequestsAndScoresByCosine) {
  FakeServer server({"--table", kTable});
  EmbeddingsBackend backend(Options(server));
  const ScoringResult result = backend.Score(MakeRequest(4));
  // cos with the pick task [1, 0, 0, 0].
  ASSERT_EQ(result.scores.size(), 4u);
  EXPECT_NEAR(result.scores[0], 1.0, 1e-12);
  EXPECT_NEAR(result.scores[1], 0.0, 1e-12);
  EXPECT_NEAR(result.scores[2], -1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(result.scores[3], 0.6, 1e-12);
  EXPECT_EQ(result.diagnostics["requests_sent"], 5);
  EXPECT_EQ(result.diagnostics["cache_hits"], 0);
  EXPECT_EQ(result.diagnostics["embedding_dim"], 4);
  EXPECT_EQ(result.diagnostics["task_prompt"], kPick);

  const json records = server.Requests();
  ASSERT_EQ(records.size(), 5u);
  std::set<int> ports;
  for (const json& r : records) {
    EXPECT_EQ(r["method"], "POST");
    EXPECT_EQ(r["path"], "/v1/embeddings");
    EXPECT_EQ(r["content_type"], "application/json");
    const json& body = r["body"];
    EXPECT_EQ(body["model"], "fake/embedder");
    EXPECT_EQ(body["continue_final_message"], true);
    EXPECT_EQ(body["add_special_tokens"], true);
    EXPECT_EQ(body["encoding_format"], "float");
    ASSERT_EQ(body["messages"].size(), 3u);
    EXPECT_EQ(body["messages"][0]["role"], "system");
    EXPECT_EQ(body["messages"][1]["role"], "user");
    EXPECT_EQ(body["messages"][2], json({{"role", "assistant"}, {"content", ""}}));
    ports.insert(r["client_port"].get<int>());
  }
  EXPECT_EQ(ports.size(), 1u);  // one kept-alive connection

  // The task request comes first (one connection, in order).
  const json& task = records[0]["body"];
  EXPECT_EQ(
      task["messages"][0]["content"],
      json::array({{{"type", "text"}, {"text", EmbeddingsOptions::kDefaultTaskSystemPrompt}}}));
  ASSERT_EQ(User(records[0]).size(), 3u);
  ExpectPng(User(records[0])[0], 448, 224, {1, 2, 3});
  ExpectPng(User(records[0])[1], 448, 224, {4, 5, 6});
  EXPECT_EQ(User(records[0])[2], json({{"type", "text"}, {"text", kPick}}));

  for (int i = 0; i < 4; ++i) {
    const json& record = records[1 + i];
    EXPECT_EQ(record["body"]["messages"][0]["content"][0]["text"], "Represent the user's input.");
    const json& user = User(record);
    ASSERT_EQ(user.size(), 6u) << "six clip images, no text";
    ExpectPng(user[0], 448, 224, {4, 5, 6});
    for (int k = 1; k < 6; ++k) ExpectPng(user[k], 448, 224, {10 + i, 0, 0});
  }
}

TEST(EmbeddingsBackendTest, PlacePhaseUsesThePlacePrompt) {
  FakeServer server({"--table", kTable});
  EmbeddingsBackend backend(Options(server));
  ScoringRequest request = MakeRequest(2);
  request.phase = Phase::kPlace;
  const ScoringResult result = backend.Score(request);
  EXPECT_NEAR(result.scores[0], 0.0, 1e-12);  // [2,0,0,0] vs [0,1,0,0]
  EXPECT_NEAR(result.scores[1], 1.0, 1e-12);  // [0,3,0,0]
  EXPECT_EQ(User(server.Requests()[0])[2]["text"], kPlace);
}

TEST(EmbeddingsBackendTest, SystemPromptsAndCandidateTextAreOptions) {
  FakeServer server;
  EmbeddingsOptions options = Options(server);
  options.task_system_prompt = "Find the clip.";
  options.candidate_system_prompt = "Embed the clip.";
  options.candidate_text = "What the robot does.";
  EmbeddingsBackend backend(options);
  backend.Score(MakeRequest(1));
  const json records = server.Requests();
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0]["body"]["messages"][0]["content"][0]["text"], "Find the clip.");
  EXPECT_EQ(records[1]["body"]["messages"][0]["content"][0]["text"], "Embed the clip.");
  ASSERT_EQ(User(records[1]).size(), 7u);
  EXPECT_EQ(User(records[1])[6], json({{"type", "text"}, {"text", "What the robot does."}}));
  const json description = backend.Describe();
  EXPECT_EQ(description["system_prompts"]["task"], "Find the clip.");
  EXPECT_EQ(description["system_prompts"]["candidate"], "Embed the clip.");
  EXPECT_EQ(description["candidate_text"], "What the robot does.");
}

TEST(EmbeddingsBackendTest, ImageScaleDownscalesEveryImage) {
  FakeServer server;
  EmbeddingsOptions options = Options(server);
  options.image_scale = 0.5;
  EmbeddingsBackend backend(options);
  backend.Score(MakeRequest(1));
  const json records = server.Requests();
  ASSERT_EQ(records.size(), 2u);
  ExpectPng(User(records[0])[0], 224, 112, {1, 2, 3});  // a solid colour survives INTER_AREA
  ExpectPng(User(records[1])[5], 224, 112, {10, 0, 0});
}

TEST(EmbeddingsBackendTest, CacheSendsIdenticalRequestsOnce) {
  FakeServer server({"--table", kTable});
  EmbeddingsBackend backend(Options(server));
  const ScoringRequest request = MakeRequest(3);
  const ScoringResult first = backend.Score(request);
  const ScoringResult second = backend.Score(request);
  EXPECT_EQ(first.scores, second.scores);  // bitwise
  EXPECT_EQ(second.diagnostics["requests_sent"], 0);
  EXPECT_EQ(second.diagnostics["cache_hits"], 4);
  EXPECT_EQ(server.Requests().size(), 4u);

  // Within one call: two identical candidates, one request.
  ScoringRequest twins = MakeRequest(2);
  twins.phase = Phase::kPlace;  // a new task request
  twins.candidates.push_back(twins.candidates[1]);
  const ScoringResult third = backend.Score(twins);
  EXPECT_EQ(third.diagnostics["requests_sent"], 1);  // only the place task
  EXPECT_EQ(third.diagnostics["cache_hits"], 3);
  EXPECT_EQ(third.scores[1], third.scores[2]);
  EXPECT_EQ(server.Requests().size(), 5u);
}

TEST(EmbeddingsBackendTest, CacheIsLeastRecentlyUsedAndCanBeDisabled) {
  FakeServer server;
  EmbeddingsOptions options = Options(server);
  options.cache_entries = 1;
  EmbeddingsBackend backend(options);
  const ScoringRequest request = MakeRequest(1);
  backend.Score(request);  // task, then candidate 0: the candidate evicts the task
  const ScoringResult again = backend.Score(request);
  EXPECT_EQ(again.diagnostics["requests_sent"], 1);
  EXPECT_EQ(again.diagnostics["cache_hits"], 1);
  const json records = server.Requests();
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[2]["body"], records[0]["body"]);  // the task, sent again

  FakeServer server2;
  EmbeddingsOptions no_cache = Options(server2);
  no_cache.cache_entries = 0;
  EmbeddingsBackend uncached(no_cache);
  uncached.Score(request);
  uncached.Score(request);
  EXPECT_EQ(server2.Requests().size(), 4u);
}

TEST(EmbeddingsBackendTest, ConcurrentRequestsGiveTheSameScoresOnAtMostNConnections) {
  FakeServer server;
  EmbeddingsOptions options = Options(server);
  options.cache_entries = 0;
  EmbeddingsBackend sequential(options);
  options.max_concurrent_requests = 4;
  EmbeddingsBackend concurrent(options);
  const ScoringRequest request = MakeRequest(12);
  const ScoringResult a = sequential.Score(request);
  const json sequential_records = server.Requests();
  const ScoringResult b = concurrent.Score(request);
  EXPECT_EQ(a.scores, b.scores);  // bitwise: the fake server is deterministic
  EXPECT_EQ(b.diagnostics["requests_sent"], 13);
  const json records = server.Requests();
  ASSERT_EQ(records.size(), 26u);
  std::set<int> ports;
  std::multiset<std::string> sent_bodies, concurrent_bodies;
  for (std::size_t i = 0; i < 13; ++i) sent_bodies.insert(records[i]["body"].dump());
  for (std::size_t i = 13; i < 26; ++i) {
    ports.insert(records[i]["client_port"].get<int>());
    concurrent_bodies.insert(records[i]["body"].dump());
  }
  EXPECT_LE(ports.size(), 4u);
  EXPECT_EQ(sent_bodies, concurrent_bodies);
}

TEST(EmbeddingsBackendTest, RetriesOn503ThenSucceeds) {
  FakeServer server({"--table", kTable, "--fail-first", "2", "--fail-status", "503"});
  EmbeddingsOptions options = Options(server);
  options.retries = 3;
  EmbeddingsBackend backend(options);
  const ScoringResult result = backend.Score(MakeRequest(1));
  EXPECT_NEAR(result.scores[0], 1.0, 1e-12);
  const json records = server.Requests();
  ASSERT_EQ(records.size(), 4u);  // the task three times, then the candidate
  EXPECT_EQ(records[0]["body"], records[1]["body"]);
  EXPECT_EQ(records[0]["body"], records[2]["body"]);
  EXPECT_NE(records[2]["body"], records[3]["body"]);
}

TEST(EmbeddingsBackendTest, ReportsTheStatusWhenRetriesAreSpent) {
  FakeServer server({"--fail-first", "100", "--fail-status", "503"});
  EmbeddingsOptions options = Options(server);
  options.retries = 2;
  EmbeddingsBackend backend(options);
  EXPECT_THAT(ScoreError(backend, MakeRequest(1)),
              HasSubstr("embeddings backend at " + server.url() +
                        ": task embedding (pick_prompt): POST /v1/embeddings answered HTTP 503: "
                        "fake failure 3"));
  EXPECT_EQ(server.Requests().size(), 3u);
}

TEST(EmbeddingsBackendTest, ServerAbsent) {
  EmbeddingsOptions options;
  options.endpoint = "http://127.0.0.1:" + std::to_string(testing::UnusedPort());
  options.retries = 1;
  options.initial_backoff = milliseconds(10);
  EmbeddingsBackend backend(options);
  const std::string message = ScoreError(backend, MakeRequest(1));
  EXPECT_THAT(message, HasSubstr("embeddings backend at " + options.endpoint + ": "));
  EXPECT_THAT(message, HasSubstr("connect: Connection refused (2 attempts)"));
  EXPECT_THAT(message, HasSubstr("vllm serve Qwen/Qwen3-VL-Embedding-8B --runner pooling"));
}

TEST(EmbeddingsBackendTest, Status500ShowsTheFirst500BytesOfTheBody) {
  FakeServer server({"--fault", "status500"});
  EmbeddingsBackend backend(Options(server));
  const std::string message = ScoreError(backend, MakeRequest(1));
  EXPECT_THAT(message, HasSubstr("answered HTTP 500: internal error: xxxx"));
  EXPECT_THAT(message, HasSubstr("... (620 bytes in all)"));
  EXPECT_THAT(message, Not(HasSubstr("END")));
}

TEST(EmbeddingsBackendTest, MalformedAnswers) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad-json",
       "task embedding (pick_prompt): the answer is not JSON (parse error at line 1, column 3: "
       "syntax error while parsing object key - invalid literal; last read: '{no'; expected "
       "string literal): {not json"},
      {"nan",
       "the answer is not JSON (parse error at line 1, column 67: syntax error while parsing "
       "value - invalid literal; last read: '\"embedding\": [N'): "},
      {"missing-field", "the answer has no data[0].embedding"},
      {"inf", "the answer is not JSON (number overflow parsing '1e999'): "},
      {"zero", "task embedding (pick_prompt): embedding is all zeros"},
  };
  for (const auto& [fault, expected] : cases) {
    FakeServer server({"--fault", fault});
    EmbeddingsBackend backend(Options(server));
    const std::string message = ScoreError(backend, MakeRequest(1));
    EXPECT_THAT(message, HasSubstr("embeddings backend at " + server.url() + ": ")) << fault;
    EXPECT_THAT(message, HasSubstr(expected)) << fault;
  }
}

TEST(EmbeddingsBackendTest, MismatchedLengthsWithinOneCall) {
  FakeServer server({"--grow-dims-after", "1"});
  EmbeddingsBackend backend(Options(server));
  EXPECT_THAT(ScoreError(backend, MakeRequest(1)),
              HasSubstr("candidate 0: embedding has 9 values; expected 8 (the length of "
                        "earlier embeddings)"));
}

TEST(EmbeddingsBackendTest, MismatchedLengthsAcrossCalls) {
  FakeServer server({"--grow-dims-after", "2"});
  EmbeddingsBackend backend(Options(server));
  backend.Score(MakeRequest(1));
  ScoringRequest place = MakeRequest(1);
  place.phase = Phase::kPlace;
  EXPECT_THAT(ScoreError(backend, place),
              HasSubstr("task embedding (place_prompt): embedding has 9 values; expected 8 (the "
                        "length of earlier embeddings)"));
}

TEST(EmbeddingsBackendTest, EmbeddingDimOptionIsChecked) {
  FakeServer server;
  EmbeddingsOptions options = Options(server);
  options.embedding_dim = 4096;
  EmbeddingsBackend backend(options);
  EXPECT_THAT(ScoreError(backend, MakeRequest(1)),
              HasSubstr("embedding has 8 values; expected 4096 (embedding_dim option)"));
}

TEST(EmbeddingsBackendTest, Timeout) {
  FakeServer server({"--fault", "slow", "--slow-s", "30"});
  EmbeddingsOptions options = Options(server);
  options.timeout = milliseconds(300);
  options.retries = 1;
  EmbeddingsBackend backend(options);
  const std::string message = ScoreError(backend, MakeRequest(1));
  EXPECT_THAT(message, HasSubstr("no complete answer within 300 ms (2 attempts)"));
  EXPECT_THAT(message, HasSubstr("raise the timeout (300 ms)"));
}

TEST(EmbeddingsBackendTest, SurvivesServersThatCloseConnections) {
  for (const char* fault : {"close", "drop-idle"}) {
    FakeServer server({"--table", kTable, "--fault", fault});
    EmbeddingsBackend backend(Options(server));
    const ScoringResult result = backend.Score(MakeRequest(4));
    EXPECT_NEAR(result.scores[3], 0.6, 1e-12) << fault;
    EXPECT_EQ(server.Requests().size(), 5u) << fault;
  }
}

TEST(EmbeddingsBackendTest, UnusableRequests) {
  FakeServer server;
  EmbeddingsBackend backend(Options(server));
  ScoringRequest no_prompt = MakeRequest(1);
  no_prompt.pick_prompt.clear();
  EXPECT_THAT(ScoreError(backend, no_prompt),
              HasSubstr("the request's pick_prompt is empty (phase pick)"));
  ScoringRequest no_first = MakeRequest(1);
  no_first.first_rgb = {};
  EXPECT_THAT(ScoreError(backend, no_first), HasSubstr("the request's first_rgb is empty (0 x 0)"));
  ScoringRequest empty_clip = MakeRequest(2);
  empty_clip.candidates[1].clip.clear();
  EXPECT_THAT(ScoreError(backend, empty_clip), HasSubstr("candidate 1 has an empty clip"));
  ScoringRequest bad_image = MakeRequest(2);
  bad_image.candidates[1].clip[3].data.pop_back();
  EXPECT_THAT(ScoreError(backend, bad_image),
              HasSubstr("candidate 1: png: image of 448 x 224 holds 301055 bytes"));
  EXPECT_TRUE(server.Requests().empty());

  const ScoringResult none = backend.Score(MakeRequest(0));
  EXPECT_TRUE(none.scores.empty());
  EXPECT_TRUE(server.Requests().empty());
}

TEST(EmbeddingsBackendTest, RejectsInvalidOptions) {
  EmbeddingsOptions options;
  options.max_concurrent_requests = 0;
  EXPECT_THAT(OptionsError(options), HasSubstr("max_concurrent_requests 0; valid: >= 1"));
  options = {};
  options.image_scale = 0;
  EXPECT_THAT(OptionsError(options), HasSubstr("image_scale 0; valid: (0, 1]"));
  options.image_scale = 1.5;
  EXPECT_THAT(OptionsError(options), HasSubstr("valid: (0, 1]"));
  options = {};
  options.endpoint = "https://example.com";
  EXPECT_THAT(OptionsError(options), HasSubstr("embeddings backend: http client: URL"));
  options = {};
  options.endpoint = "";
  EXPECT_THAT(OptionsError(options), HasSubstr("endpoint is empty"));
  options = {};
  options.model = "";
  EXPECT_THAT(OptionsError(options), HasSubstr("model is empty"));
  options = {};
  options.retries = -1;
  EXPECT_THAT(OptionsError(options), HasSubstr("retries -1; valid: >= 0"));
  options = {};
  options.embedding_dim = -1;
  EXPECT_THAT(OptionsError(options), HasSubstr("embedding_dim -1"));
}

TEST(EmbeddingsBackendTest, Describe) {
  EmbeddingsOptions options;
  options.endpoint = "http://gpu-host:8000/";
  const json d = EmbeddingsBackend(options).Describe();
  EXPECT_EQ(d["backend"], "embeddings");
  EXPECT_EQ(d["endpoint"], "http://gpu-host:8000");
  EXPECT_EQ(d["model"], "Qwen/Qwen3-VL-Embedding-8B");
  EXPECT_EQ(d["privileged"], false);
  EXPECT_EQ(d["system_prompts"]["task"], EmbeddingsOptions::kDefaultTaskSystemPrompt);
  EXPECT_EQ(d["system_prompts"]["candidate"], "Represent the user's input.");
  EXPECT_EQ(d["request_flags"]["continue_final_message"], true);
  EXPECT_EQ(d["request_flags"]["add_special_tokens"], true);
  EXPECT_EQ(d["request_flags"]["encoding_format"], "float");
  EXPECT_EQ(d["max_concurrent_requests"], 1);
  EXPECT_EQ(d["cache_entries"], 1024);
  EXPECT_EQ(d["image_scale"], 1.0);
}

}  // namespace
}  // namespace wiser::policies
