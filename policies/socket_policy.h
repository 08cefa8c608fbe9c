// A policy on the other end of a WebSocket, speaking the openpi convention
// (openpi_messages.h). Two ways to connect, same messages afterwards:
//   dial:    wiser connects to the policy server at ws://HOST:PORT (the
//            server sends its metadata map on connect);
//   dial-in: the policy connects to wiser's DialInServer (`wiser serve`) and
//            sends its metadata map first; the server checks the token and
//            the metadata before this policy sees the connection.
// In both, wiser then sends one observation map per query and waits (up to
// the step timeout) for one reply. If the connection drops, the episode ends
// in error and the next episode connects again (dial: retries with backoff
// up to the connect timeout; dial-in: waits that long for a valid client).
// One SocketPolicy holds one connection (dial-in: one slot of the server);
// use it from one thread.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "policies/dial_in_server.h"
#include "policies/policy.h"
#include "policies/transport/msgpack_value.h"
#include "policies/transport/websocket.h"

namespace wiser::policies {

struct SocketOptions {
  std::chrono::milliseconds step_timeout{30000};     // per reply
  std::chrono::milliseconds connect_timeout{60000};  // all dial attempts / waiting for a client
  // Dial-in: how long a worker waits once a policy that was evaluated went
  // away (DialInServer::PolicyWentAway) before the run ends in
  // connect_failed, so a run whose client gave up does not wait out
  // connect_timeout. 0: connect_timeout.
  std::chrono::milliseconds reconnect_timeout{0};
  // --control-mode: the control mode of a policy whose metadata declares
  // none (canonical name; "" = pd_joint_pos). A policy that declares another
  // is refused at the handshake (handshake_invalid).
  std::string control_mode;
  std::size_t max_message_bytes = 64u << 20;
  // The --adapter, --image-size and --gripper flags: over the metadata's
  // choice, field by field (adapters.h).
  AdapterChoice adapter_flags;
  // Progress and warnings (retries, reconnects); may be empty.
  std::function<void(const std::string&)> log;
};

class SocketPolicy : public Policy {
 public:
  // Dials `url` (ws://host[:port][/path]). Throws std::invalid_argument for a
  // bad URL.
  SocketPolicy(std::string url, SocketOptions options);
  // Takes a slot of `server` (not owned; must outlive this policy) and waits
  // there for a policy to dial in.
  SocketPolicy(DialInServer* server, SocketOptions options);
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
  // Dial-in: the next connection a valid policy completed into this slot,
  // with its metadata frame; throws kConnectFailed when none came in time.
  // `went_away`: the wait is the reconnect timeout (a policy went away).
  transport::Message AcceptDialIn(std::chrono::steady_clock::time_point deadline, bool went_away);
  // Dial: connects (retrying with backoff until `deadline`) and reads the
  // policy server's metadata frame.
  transport::Message Dial(std::chrono::steady_clock::time_point deadline);
  void Drop(std::uint16_t code, const std::string& reason);
  transport::Value Exchange(const transport::Value& request, double* wait_ms);

  std::string url_;
  DialInServer* server_ = nullptr;
  std::unique_ptr<transport::ServerSlot> slot_;
  SocketOptions options_;
  std::unique_ptr<transport::WebSocket> socket_;
  std::optional<PolicyInfo> info_;  // from the first handshake
  bool adopted_ = false;            // dial-in: socket_ holds a policy the server adopted
  double last_codec_ms_ = 0;
};

}  // namespace wiser::policies
