// A policy on the other end of a WebSocket, speaking the openpi convention
// (openpi_messages.h). Two ways to connect, same messages afterwards:
//   dial:    wiser connects to the policy server at ws://HOST:PORT (the
//            server sends its metadata map on connect);
//   dial-in: the policy connects to wiser's WebSocketServer (`wiser serve`)
//            and sends its metadata map first.
// In both, wiser then sends one observation map per query and waits (up to
// the step timeout) for one reply. If the connection drops, the episode ends
// in error and the next episode connects again (dial: retries with backoff
// up to the connect timeout; dial-in: waits that long for the client).
// One SocketPolicy holds one connection; use it from one thread.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "policies/policy.h"
#include "policies/transport/msgpack_value.h"
#include "policies/transport/websocket.h"

namespace wiser::policies {

struct SocketOptions {
  std::chrono::milliseconds step_timeout{30000};     // per reply
  std::chrono::milliseconds connect_timeout{60000};  // all dial attempts / waiting for a client
  std::size_t max_message_bytes = 64u << 20;
  // Progress and warnings (retries, reconnects); may be empty.
  std::function<void(const std::string&)> log;
};

class SocketPolicy : public Policy {
 public:
  // Dials `url` (ws://host[:port][/path]). Throws std::invalid_argument for a
  // bad URL.
  SocketPolicy(std::string url, SocketOptions options);
  // Waits for clients on `server` (not owned; must outlive this policy).
  SocketPolicy(transport::WebSocketServer* server, SocketOptions options);
  ~SocketPolicy() override;

  PolicyInfo Start() override;
  void BeginEpisode(const EpisodeContext& context) override;
  ActionChunk Infer(const Observation& observation) override;
  void EndEpisode(bool errored) override;

  // For `wiser bench socket`: time of the last Infer spent encoding the
  // observation and decoding the reply (ms), excluding the wait.
  double last_codec_ms() const { return last_codec_ms_; }

 private:
  void EnsureConnected();
  void Drop(std::uint16_t code, const std::string& reason);
  transport::Value Exchange(const transport::Value& request, double* wait_ms);

  std::string url_;
  transport::WebSocketServer* server_ = nullptr;
  SocketOptions options_;
  std::unique_ptr<transport::WebSocket> socket_;
  std::optional<PolicyInfo> info_;  // from the first handshake
  double last_codec_ms_ = 0;
};

}  // namespace wiser::policies
