#include "policies/scoring/http/gwm_server_backend.h"

#include <chrono>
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

using test_support::Solid;

ScoringRequest MakeRequest(int candidates) {
  ScoringRequest request;
  request.instruction = "Pick up the red cube and place it onto the left of the dog";
  request.pick_prompt = "Pick up the red cube from the table";
  request.place_prompt = "Place the grasped object to the left of the dog on the table";
  request.first_rgb = Solid(448, 224, 1, 2, 3);
  request.current_rgb = Solid(448, 224, 7, 8, 9);
  request.intrinsics << 300, 0, 224, 0, 310, 112, 0, 0, 1;
  request.X_WC = Eigen::Translation3d(0.5, -0.25, 1.0) *
                 Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 1).normalized());
  for (int i = 0; i < candidates; ++i) {
    ScoringCandidate candidate;
    candidate.keyframe_offsets = {0, 11, 23, 35, 47, 59};
    for (int k = 0; k < 6; ++k) {
      scenes::JointVector q{};
      for (int j = 0; j < 9; ++j) q[j] = 0.01 * (100 * i + 10 * k + j);
      candidate.keyframe_joints.push_back(q);
      candidate.keyframe_gripper.push_back(k < 3 ? 1.0 : -1.0);
    }
    candidate.clip.push_back(request.current_rgb);
    request.candidates.push_back(candidate);
  }
  return request;
}

GwmServerOptions Options(const FakeServer& server) {
  GwmServerOptions options;
  options.endpoint = server.url();
  options.timeout = milliseconds(30000);
  options.retries = 0;
  options.initial_backoff = milliseconds(10);
  return options;
}

std::string ScoreError(GwmServerBackend& backend, const ScoringRequest& request) {
  try {
    backend.Score(request);
  } catch (const PolicyError& e) {
    EXPECT_EQ(e.reason(), ErrorReason::kPolicyFailed);
    return e.what();
  }
  return "(no PolicyError)";
}

std::string ConstructionError(const GwmServerOptions& options) {
  try {
    GwmServerBackend backend(options);
  } catch (const PolicyError& e) {
    EXPECT_EQ(e.reason(), ErrorReason::kPolicyFailed);
    return e.what();
  }
  return "(no PolicyError)";
}

TEST(GwmServerBackendTest, ChecksHealthAndDescribesTheServer) {
  FakeServer server;
  GwmServerBackend backend(Options(server));
  const json records = server.Requests();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0]["method"], "GET");
  EXPECT_EQ(records[0]["path"], "/health");
  const json d = backend.Describe();
  EXPECT_EQ(d["backend"], "gwm-server");
  EXPECT_EQ(d["endpoint"], server.url());
  EXPECT_EQ(d["privileged"], false);
  EXPECT_EQ(d["model"], "fake-gwm");
  EXPECT_EQ(d["health"], json({{"status", "ok"}, {"model", "fake-gwm"}}));
}

TEST(GwmServerBackendTest, SendsTheDocumentedRequestAndReturnsTheScores) {
  FakeServer server({"--scores", "0.1,0.7,0.2"});
  GwmServerBackend backend(Options(server));
  const ScoringRequest request = MakeRequest(3);
  const ScoringResult result = backend.Score(request);
  EXPECT_EQ(result.scores, (std::vector<double>{0.1, 0.7, 0.2}));
  EXPECT_EQ(result.diagnostics["argmax"], 1);
  EXPECT_EQ(result.diagnostics["attempts"], 1);
  ASSERT_EQ(result.diagnostics["softmax"].size(), 3u);

  const json records = server.Requests("/score");
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0]["method"], "POST");
  EXPECT_EQ(records[0]["content_type"], "application/json");
  const json& body = records[0]["body"];
  EXPECT_EQ(body["rgb_png"]["width"], 448);
  EXPECT_EQ(body["rgb_png"]["height"], 224);
  EXPECT_EQ(body["rgb_png"]["top_left"], json::array({7, 8, 9}));
  EXPECT_EQ(body["instruction"], request.instruction);
  ASSERT_EQ(body["intrinsics"].size(), 3u);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(body["intrinsics"][r][c], request.intrinsics(r, c));
  }
  const Eigen::Matrix4d X_WC = request.X_WC.matrix();
  ASSERT_EQ(body["world_from_cam"].size(), 4u);
  for (int r = 0; r < 4; ++r) {
    ASSERT_EQ(body["world_from_cam"][r].size(), 4u);
    for (int c = 0; c < 4; ++c) EXPECT_EQ(body["world_from_cam"][r][c], X_WC(r, c));
  }
  ASSERT_EQ(body["candidates"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const json& candidate = body["candidates"][i];
    EXPECT_EQ(candidate["t"], json::array({0, 11, 23, 35, 47, 59}));
    EXPECT_EQ(candidate["gripper"], json::array({1.0, 1.0, 1.0, -1.0, -1.0, -1.0}));
    ASSERT_EQ(candidate["positions"].size(), 6u);
    for (int k = 0; k < 6; ++k) {
      ASSERT_EQ(candidate["positions"][k].size(), 7u) << "arm joints only";
      for (int j = 0; j < 7; ++j) {
        EXPECT_EQ(candidate["positions"][k][j], request.candidates[i].keyframe_joints[k][j]);
      }
    }
  }
}

TEST(GwmServerBackendTest, RetriesA503ThenSucceeds) {
  FakeServer server({"--scores", "0.3,0.1", "--fail-first", "1", "--fail-status", "503"});
  GwmServerOptions options = Options(server);
  options.retries = 2;
  GwmServerBackend backend(options);
  const ScoringResult result = backend.Score(MakeRequest(2));
  EXPECT_EQ(result.scores, (std::vector<double>{0.3, 0.1}));
  EXPECT_EQ(result.diagnostics["attempts"], 2);
  EXPECT_EQ(server.Requests("/score").size(), 2u);
}

TEST(GwmServerBackendTest, ServerAbsent) {
  GwmServerOptions options;
  options.endpoint = "http://127.0.0.1:" + std::to_string(testing::UnusedPort());
  options.retries = 1;
  options.initial_backoff = milliseconds(10);
  const std::string message = ConstructionError(options);
  EXPECT_THAT(message, HasSubstr("gwm-server backend at " + options.endpoint +
                                 ": no answer to the health check: GET " + options.endpoint +
                                 "/health: connect: Connection refused (2 attempts)"));
  EXPECT_THAT(message, HasSubstr("start the scoring server from the paper's code release"));
}

TEST(GwmServerBackendTest, ServerNotReady) {
  FakeServer server({"--fault", "unhealthy"});
  GwmServerOptions options = Options(server);
  options.retries = 1;
  EXPECT_THAT(ConstructionError(options),
              HasSubstr("gwm-server backend at " + server.url() +
                        ": GET /health answered HTTP 503 (not ready): {\"status\": \"loading\"}"));
  EXPECT_EQ(server.Requests("/health").size(), 2u);
}

TEST(GwmServerBackendTest, InvalidAnswers) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"status500", "POST /score answered HTTP 500: internal error: xxx"},
      {"bad-json", "the answer to POST /score is not a JSON object"},
      {"gwm-wrong-length", "'scores' has 2 values for 3 candidates"},
      {"gwm-bad-argmax",
       "'argmax' 0 is not at a highest score (scores[0] = 0.1 < scores[1] = 0.7)"},
      {"gwm-argmax-range", "'argmax' 3 is out of range; valid: 0..2"},
      {"gwm-nonfinite", "not a JSON object (number overflow parsing '1e999'; expected"},
      {"gwm-missing", "the answer lacks 'softmax'"},
      {"gwm-bad-softmax", "'softmax' sums to 2; expected 1 (within 0.001)"},
  };
  for (const auto& [fault, expected] : cases) {
    FakeServer server({"--scores", "0.1,0.7,0.2", "--fault", fault});
    GwmServerBackend backend(Options(server));
    const std::string message = ScoreError(backend, MakeRequest(3));
    EXPECT_THAT(message, HasSubstr("gwm-server backend at " + server.url() + ": ")) << fault;
    EXPECT_THAT(message, HasSubstr(expected)) << fault;
  }
}

TEST(GwmServerBackendTest, UnusableRequests) {
  FakeServer server;
  GwmServerBackend backend(Options(server));
  ScoringRequest no_instruction = MakeRequest(1);
  no_instruction.instruction.clear();
  EXPECT_THAT(ScoreError(backend, no_instruction), HasSubstr("the request's instruction is empty"));
  ScoringRequest no_image = MakeRequest(1);
  no_image.current_rgb = {};
  EXPECT_THAT(ScoreError(backend, no_image),
              HasSubstr("the request's current_rgb: png: cannot encode an empty image"));
  ScoringRequest mismatched = MakeRequest(2);
  mismatched.candidates[1].keyframe_joints.pop_back();
  EXPECT_THAT(ScoreError(backend, mismatched),
              HasSubstr("candidate 1 has 6 keyframe offsets, 5 keyframe joint vectors and 6 "
                        "gripper values; they must be equal and > 0"));
  ScoringRequest nan_joint = MakeRequest(1);
  nan_joint.candidates[0].keyframe_joints[2][3] = std::nan("");
  EXPECT_THAT(ScoreError(backend, nan_joint),
              HasSubstr("candidate 0 has a non-finite joint position"));
  EXPECT_TRUE(server.Requests("/score").empty());

  EXPECT_TRUE(backend.Score(MakeRequest(0)).scores.empty());
  EXPECT_TRUE(server.Requests("/score").empty());
}

TEST(GwmServerBackendTest, RejectsInvalidOptions) {
  GwmServerOptions options;
  options.endpoint = "";
  EXPECT_THROW(GwmServerBackend{options}, std::invalid_argument);
  options.endpoint = "https://gpu-host:9000";
  try {
    GwmServerBackend backend(options);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("gwm-server backend: http client: URL 'https://gpu-host:9000'"));
  }
}

}  // namespace
}  // namespace wiser::policies
