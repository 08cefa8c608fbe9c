// The listening side of `wiser serve`: policies dial in to a WebSocketServer,
// prove themselves with a bearer token, send their metadata map, and are
// handed to the evaluation's workers, one connection per worker (SocketPolicy
// with a DialInServer).
//
// A connection that fails the handshake (not a WebSocket, a wrong or missing
// token, metadata that is not a valid map, no metadata in time, every worker
// busy) is closed with the fitting code and logged, never recorded as an
// episode: the run goes on waiting for a valid policy. The metadata a resumed
// run pinned, else that of the first policy a worker takes, is the run's; a later connection whose
// metadata differs is refused (close kCloseOtherPolicy, 4008), so one run evaluates one policy.
//
// Log. Every connection's fate is one JSON line in `connections_log` (appended,
// flushed per line; fields: time, event, peer, and where they apply
// http_status, close_code, detail) and, for refusals and for what workers do
// with a connection (connected, closed), a line on the `log` function (stderr
// in `wiser serve`). The token is never logged.
//
// Threading: thread-safe. The transport calls back from its own threads; the
// log file and `log` are used under one mutex.
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "policies/transport/websocket.h"

namespace wiser::policies {

// The close code of a connection refused because its metadata differs from
// that of the policy the run evaluates (the application range of RFC 6455).
// Its close frame's reason is short (kOtherPolicyReason: reasons are cut at
// 123 bytes); wiser_policy.py maps the code to the full message with the ways
// out, and the server logs the metadata of both.
constexpr std::uint16_t kCloseOtherPolicy = 4008;
inline constexpr const char* kOtherPolicyReason =
    "metadata differs from the policy this run evaluates";

// The log line of such a refusal: both metadata maps and the ways out.
std::string OtherPolicyMessage(const std::string& metadata, const std::string& run_metadata);

struct DialInOptions {
  std::string host = "0.0.0.0";
  int port = 8000;  // 0: any free port
  // Required of every client (`Authorization: Bearer <token>`); empty: none.
  std::string token;
  // Listening beyond loopback without a token is refused unless this is set.
  bool allow_without_token = false;
  std::chrono::milliseconds handshake_timeout{10000};  // per connection
  std::size_t max_message_bytes = 64u << 20;           // once handed to a worker
  std::string connections_log;                         // JSON lines; "" for none
  // The metadata the run already pinned (a resumed run); none: the first
  // policy a worker takes fixes it.
  std::optional<nlohmann::json> run_metadata;
  std::function<void(const std::string&)> log;  // one line per event; may be empty
};

// Reads the token `wiser serve` requires: from `token_file` if not empty (the
// file's first line, surrounding white space removed), else from the
// environment variable WISER_TOKEN, else "". Throws std::invalid_argument
// naming the file or variable when the file cannot be read, or the token is
// empty there or holds characters other than visible ASCII (no spaces).
std::string ReadToken(const std::string& token_file);

class DialInServer {
 public:
  // Binds and listens. Throws std::invalid_argument when `host` is not a
  // loopback address, `token` is empty and allow_without_token is not set
  // (the message says what to do); transport::TransportError kConnect when
  // binding fails; std::runtime_error when connections_log cannot be opened.
  explicit DialInServer(DialInOptions options);
  ~DialInServer();

  DialInServer(const DialInServer&) = delete;
  DialInServer& operator=(const DialInServer&) = delete;

  int port() const;
  std::string address() const;  // as bound: "0.0.0.0:8765"
  bool requires_token() const { return !options_.token.empty(); }

  // A claim on one policy connection (see transport::WebSocketServer).
  std::unique_ptr<transport::ServerSlot> OpenSlot();

  // Whether a worker may evaluate a policy with `metadata`: the first call
  // fixes the run's metadata; later ones must match it. When they do not, the
  // connection from `peer` is logged as refused.
  bool Adopt(const nlohmann::json& metadata, const std::string& peer);
  // The connection of a policy Adopt accepted has ended.
  void Release();
  // Whether fewer policies are under evaluation now than once were at the
  // same time: a policy that was evaluated went away (it may dial in again,
  // or its client gave up). A worker then waits only the reconnect timeout.
  bool PolicyWentAway();
  // The connections refused so far, by why: "2 for metadata differs from the
  // policy this run evaluates (close 4008), 1 for unauthorized (HTTP 401)";
  // "" if none was.
  std::string Refusals();

  // A line for the log: `event` ("connected", "closed", ...) of `peer`.
  void Log(const std::string& event, const std::string& peer, const std::string& detail,
           int close_code = 0);

 private:
  std::optional<transport::Rejection> CheckMetadata(const transport::Message& first);
  void Write(const nlohmann::json& line, const std::string& human);
  void OnEvent(const transport::ConnectionEvent& event);

  const DialInOptions options_;
  std::mutex mutex_;  // guards log_, run_metadata_, live_, peak_ and the log function
  std::FILE* log_ = nullptr;
  std::optional<nlohmann::json> run_metadata_;
  int live_ = 0;  // policies adopted and not yet released
  int peak_ = 0;  // the most there were at once
  std::map<std::string, int> refusals_;  // why -> how many
  // Last: destroyed first, so no transport callback outlives what it uses.
  std::unique_ptr<transport::WebSocketServer> server_;
};

}  // namespace wiser::policies
