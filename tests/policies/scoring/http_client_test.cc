#include "policies/scoring/http/http_client.h"

#include <chrono>
#include <set>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/policies/scoring/fake_server.h"

namespace wiser::policies {
namespace {

using std::chrono::milliseconds;
using testing::FakeServer;
using ::testing::HasSubstr;
using ::testing::Not;

HttpClientOptions FastRetries(int retries) {
  HttpClientOptions options;
  options.timeout = milliseconds(20000);
  options.retries = retries;
  options.initial_backoff = milliseconds(10);
  options.max_backoff = milliseconds(40);
  return options;
}

std::string InvalidUrlError(const std::string& url) {
  try {
    HttpClient client(url);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(HttpClientTest, KeepAliveReusesOneConnection) {
  FakeServer server;
  HttpClient client(server.url(), FastRetries(0));
  for (int i = 0; i < 3; ++i) {
    const HttpResponse response = client.Get("/health");
    EXPECT_EQ(response.status, 200);
    EXPECT_EQ(response.attempts, 1);
    EXPECT_EQ(response.content_type, "application/json");
    EXPECT_EQ(nlohmann::json::parse(response.body)["model"], "fake-gwm");
  }
  EXPECT_EQ(client.connections_opened(), 1);
  const nlohmann::json records = server.Requests("/health");
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[0]["client_port"], records[2]["client_port"]);
}

TEST(HttpClientTest, PostSendsBodyAndContentType) {
  FakeServer server;
  HttpClient client(server.url(), FastRetries(0));
  const HttpResponse response = client.Post("/echo", R"({"a": [1, 2]})");
  EXPECT_EQ(response.status, 404);  // the fake server knows no /echo, but recorded it
  const nlohmann::json records = server.Requests("/echo");
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0]["method"], "POST");
  EXPECT_EQ(records[0]["content_type"], "application/json");
  EXPECT_EQ(records[0]["body"], nlohmann::json::parse(R"({"a": [1, 2]})"));
}

TEST(HttpClientTest, ResendsOnAFreshConnectionWhenTheServerDroppedTheIdleOne) {
  // The server closes each connection after its answer without saying so:
  // each later request finds a dead kept-alive connection.
  FakeServer server({"--fault", "drop-idle"});
  HttpClient client(server.url(), FastRetries(0));
  for (int i = 0; i < 3; ++i) {
    const HttpResponse response = client.Post("/v1/embeddings", R"({"messages": []})");
    EXPECT_EQ(response.status, 400);  // no user message: the fake's own 400
    EXPECT_EQ(response.attempts, 1);  // the re-send is not a retry
  }
  EXPECT_EQ(client.connections_opened(), 3);
  EXPECT_EQ(server.Requests("/v1/embeddings").size(), 3u);
}

TEST(HttpClientTest, ConnectionCloseHeaderMakesTheNextRequestReconnect) {
  FakeServer server({"--fault", "close"});
  HttpClient client(server.url(), FastRetries(0));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(client.Get("/health").status, 200);
  EXPECT_EQ(client.connections_opened(), 3);
  std::set<int> ports;
  for (const nlohmann::json& r : server.Requests("/health"))
    ports.insert(r["client_port"].get<int>());
  EXPECT_EQ(ports.size(), 3u);
}

TEST(HttpClientTest, RetriesA503ThenSucceeds) {
  FakeServer server({"--fail-first", "2", "--fail-status", "503"});
  HttpClient client(server.url(), FastRetries(3));
  const HttpResponse response = client.Post("/score", R"({"candidates": [{}, {}]})");
  EXPECT_EQ(response.status, 200);
  EXPECT_EQ(response.attempts, 3);
  EXPECT_EQ(server.Requests("/score").size(), 3u);
}

TEST(HttpClientTest, ReturnsTheLast5xxWhenRetriesAreSpent) {
  FakeServer server({"--fail-first", "10", "--fail-status", "502"});
  HttpClient client(server.url(), FastRetries(2));
  const HttpResponse response = client.Post("/score", "{}");
  EXPECT_EQ(response.status, 502);
  EXPECT_EQ(response.attempts, 3);
  EXPECT_EQ(response.body, "fake failure 3");
}

TEST(HttpClientTest, DoesNotRetry4xx) {
  FakeServer server;
  HttpClient client(server.url(), FastRetries(3));
  const HttpResponse response = client.Get("/nothing-here");
  EXPECT_EQ(response.status, 404);
  EXPECT_EQ(response.attempts, 1);
  EXPECT_EQ(server.Requests("/nothing-here").size(), 1u);
}

TEST(HttpClientTest, ConnectionRefusedThrowsAfterRetries) {
  const std::string url = "http://127.0.0.1:" + std::to_string(testing::UnusedPort());
  HttpClient client(url, FastRetries(2));
  try {
    client.Get("/health");
    FAIL() << "no HttpError";
  } catch (const HttpError& e) {
    EXPECT_EQ(e.kind(), HttpError::Kind::kConnect);
    EXPECT_THAT(e.what(), HasSubstr("GET " + url + "/health: connect: Connection refused"));
    EXPECT_THAT(e.what(), HasSubstr("(3 attempts)"));
  }
}

TEST(HttpClientTest, TimeoutThrowsAfterRetries) {
  FakeServer server({"--fault", "slow", "--slow-s", "30"});
  HttpClientOptions options = FastRetries(1);
  options.timeout = milliseconds(300);
  HttpClient client(server.url(), options);
  try {
    client.Post("/score", "{}");
    FAIL() << "no HttpError";
  } catch (const HttpError& e) {
    EXPECT_EQ(e.kind(), HttpError::Kind::kTimeout);
    EXPECT_THAT(e.what(), HasSubstr("POST " + server.url() + "/score"));
    EXPECT_THAT(e.what(), HasSubstr("no complete answer within 300 ms (2 attempts)"));
  }
  EXPECT_EQ(server.Requests("/score").size(), 2u);
}

TEST(HttpClientTest, OversizedAnswerIsAProtocolError) {
  FakeServer server;
  HttpClientOptions options = FastRetries(3);
  options.max_response_bytes = 10;
  HttpClient client(server.url(), options);
  try {
    client.Get("/health");
    FAIL() << "no HttpError";
  } catch (const HttpError& e) {
    EXPECT_EQ(e.kind(), HttpError::Kind::kProtocol);
    EXPECT_THAT(e.what(), HasSubstr("answer larger than 10 bytes"));
  }
  EXPECT_EQ(server.Requests("/health").size(), 1u);  // not retried
}

TEST(HttpClientTest, PathPrefixAndNormalisedBaseUrl) {
  FakeServer server;
  HttpClient client(server.url() + "/api/", FastRetries(0));
  EXPECT_EQ(client.base_url(), server.url() + "/api");
  EXPECT_EQ(client.Get("/health").status, 404);
  EXPECT_EQ(server.Requests("/api/health").size(), 1u);
  EXPECT_EQ(HttpClient("http://127.0.0.1:8000/").base_url(), "http://127.0.0.1:8000");
  EXPECT_EQ(HttpClient("http://localhost").base_url(), "http://localhost");
}

TEST(HttpClientTest, RejectsInvalidUrlsAndOptions) {
  EXPECT_THAT(InvalidUrlError("https://example.com"), HasSubstr("must start with http://"));
  EXPECT_THAT(InvalidUrlError("127.0.0.1:8000"), HasSubstr("must start with http://"));
  EXPECT_THAT(InvalidUrlError("http://"), HasSubstr("has no host"));
  EXPECT_THAT(InvalidUrlError("http://:80"), HasSubstr("has no host"));
  EXPECT_THAT(InvalidUrlError("http://host:0"), HasSubstr("port '0'; valid: 1..65535"));
  EXPECT_THAT(InvalidUrlError("http://host:99999"), HasSubstr("port '99999'"));
  EXPECT_THAT(InvalidUrlError("http://host:8a"), HasSubstr("port '8a'"));
  EXPECT_THAT(InvalidUrlError("http://[::1"), HasSubstr("unclosed '['"));
  EXPECT_THAT(InvalidUrlError("http://[::1]:8000"), Not(HasSubstr("port")));
  HttpClientOptions negative;
  negative.retries = -1;
  EXPECT_THROW(HttpClient("http://h", negative), std::invalid_argument);
  HttpClientOptions zero;
  zero.timeout = milliseconds(0);
  EXPECT_THROW(HttpClient("http://h", zero), std::invalid_argument);
  HttpClient client("http://h");
  EXPECT_THROW(client.Get("health"), std::invalid_argument);
}

}  // namespace
}  // namespace wiser::policies
