#include "policies/socket_policy.h"

#include <algorithm>
#include <thread>

#include "common/stopwatch.h"
#include "common/text.h"
#include "policies/openpi_messages.h"
#include "tasks/control_modes.h"

namespace wiser::policies {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using transport::TransportError;
using transport::Value;

// Maps a transport failure during an exchange to the episode's error reason.
PolicyError FromTransport(const TransportError& e, milliseconds step_timeout) {
  switch (e.kind()) {
    case TransportError::Kind::kTimeout:
      return PolicyError(ErrorReason::kStepTimeout,
                         "no reply within the step timeout of " +
                             std::to_string(step_timeout.count() / 1000.0).substr(0, 6) + " s");
    case TransportError::Kind::kTooLarge:
      return PolicyError(ErrorReason::kMessageTooLarge, e.what());
    case TransportError::Kind::kConnect:
    case TransportError::Kind::kHandshake:
      return PolicyError(ErrorReason::kConnectFailed, e.what());
    case TransportError::Kind::kClosed:
    case TransportError::Kind::kProtocol:
      break;
  }
  return PolicyError(ErrorReason::kDisconnected, std::string("connection lost: ") + e.what());
}

std::string Limited(const std::string& text, size_t n = 2000) {
  return text.size() <= n ? text
                          : text.substr(0, n) + "... (" + std::to_string(text.size()) + " bytes)";
}

}  // namespace

SocketPolicy::SocketPolicy(std::string url, SocketOptions options)
    : url_(std::move(url)), options_(std::move(options)) {
  transport::ParseWsUrl(url_);  // validates
}

SocketPolicy::SocketPolicy(DialInServer* server, SocketOptions options)
    : server_(server), slot_(server->OpenSlot()), options_(std::move(options)) {
  url_ = "ws://" + server_->address() + " (dial-in)";
}

SocketPolicy::~SocketPolicy() { Drop(1000, "evaluation finished"); }

void SocketPolicy::Drop(std::uint16_t code, const std::string& reason) {
  if (socket_) {
    if (server_ != nullptr) server_->Log("closed", socket_->peer(), reason, code);
    if (adopted_) server_->Release();
    adopted_ = false;
    socket_->Close(code, reason);
    socket_.reset();
  }
}

transport::Message SocketPolicy::AcceptDialIn(Clock::time_point deadline, bool went_away) {
  const auto left =
      std::max(milliseconds(0), std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
  std::optional<transport::AcceptedConnection> c = slot_->Accept(left);
  if (!c && went_away) {
    throw PolicyError(
        ErrorReason::kConnectFailed,
        "the policy went away and none dialed in again on port " + std::to_string(server_->port()) +
            " within the reconnect timeout of " +
            common::ShortNumber(static_cast<double>(options_.reconnect_timeout.count()) / 1e3) +
            " s: its client most likely gave up (wiser_policy.dial_in stops after "
            "max_reconnects); start it again and resume the run");
  }
  if (!c) {
    const std::string timeout = " within the connect timeout of " +
                                std::to_string(options_.connect_timeout.count() / 1000) + " s";
    const std::string refused = server_->Refusals();
    throw PolicyError(ErrorReason::kConnectFailed,
                      refused.empty()
                          ? "no policy dialed in on port " + std::to_string(server_->port()) +
                                (server_->requires_token() ? " with the right token" : "") +
                                timeout + " (refused connections are in the connections log)"
                          : "no policy was taken on port " + std::to_string(server_->port()) +
                                timeout + "; connections refused: " + refused +
                                " (the connections log has each)");
  }
  socket_ = std::move(c->socket);
  return std::move(*c->first);
}

void SocketPolicy::EnsureConnected() {
  if (socket_) return;
  auto deadline = Clock::now() + options_.connect_timeout;
  bool went_away = false;
  if (server_ != nullptr) {
    went_away = options_.reconnect_timeout.count() > 0 &&
                options_.reconnect_timeout < options_.connect_timeout && server_->PolicyWentAway();
    const milliseconds wait = went_away ? options_.reconnect_timeout : options_.connect_timeout;
    deadline = Clock::now() + wait;
    if (options_.log) {
      const std::string seconds = common::ShortNumber(static_cast<double>(wait.count()) / 1e3);
      options_.log(went_away ? "the policy went away; waiting up to " + seconds +
                                   " s (--reconnect-timeout) for it to dial in again on port " +
                                   std::to_string(server_->port())
                             : "waiting up to " + seconds +
                                   " s (--connect-timeout) for a policy to dial in on port " +
                                   std::to_string(server_->port()));
    }
  }
  for (;;) {
    const transport::Message first =
        server_ != nullptr ? AcceptDialIn(deadline, went_away) : Dial(deadline);
    if (first.text) {
      Drop(1002, "handshake failed");
      throw PolicyError(ErrorReason::kHandshakeInvalid,
                        "handshake: the policy sent a text frame instead of its metadata map: " +
                            Limited(first.payload));
    }
    PolicyInfo info;
    try {
      info = ParseMetadata(transport::Unpack(first.payload), options_.adapter_flags);
    } catch (const transport::DecodeError& e) {
      Drop(1002, "handshake failed");
      throw PolicyError(ErrorReason::kHandshakeInvalid,
                        std::string("handshake: metadata is not msgpack: ") + e.what());
    } catch (const PolicyError&) {
      Drop(1002, "handshake failed");
      throw;
    }
    if (!options_.control_mode.empty()) {
      if (info.control_mode && *info.control_mode != options_.control_mode) {
        Drop(1002, "handshake failed");
        throw PolicyError(ErrorReason::kHandshakeInvalid,
                          "handshake: metadata control_mode \"" + *info.control_mode +
                              "\" disagrees with --control-mode " + options_.control_mode +
                              "; drop the flag (the policy's declaration is used) or give " +
                              *info.control_mode);
      }
      info.control_mode = options_.control_mode;
    }
    info.endpoint = server_ ? "dial-in:" + socket_->peer() : url_;
    if (server_ != nullptr) {
      // Another policy than the one this run evaluates (its metadata differs):
      // refused without an episode; wait for the right one.
      if (!server_->Adopt(info.metadata, socket_->peer())) {
        socket_->Close(kCloseOtherPolicy, kOtherPolicyReason);
        socket_.reset();
        continue;
      }
      adopted_ = true;
      server_->Log("connected", socket_->peer(), "evaluating");
    }
    if (info_) {
      // A reconnect must not change what the run was started with (compared as
      // text: a NaN in the metadata equals itself there).
      constexpr auto kReplace = nlohmann::json::error_handler_t::replace;
      if (info.metadata.dump(-1, ' ', false, kReplace) !=
          info_->metadata.dump(-1, ' ', false, kReplace)) {
        Drop(1002, "metadata changed");
        throw PolicyError(ErrorReason::kHandshakeInvalid,
                          "handshake: the policy's metadata changed on reconnect: was " +
                              info_->metadata.dump(-1, ' ', false, kReplace) + ", now " +
                              info.metadata.dump(-1, ' ', false, kReplace));
      }
      if (options_.log) options_.log("policy connected again: " + socket_->peer());
    } else {
      info_ = info;
    }
    return;
  }
}

transport::Message SocketPolicy::Dial(Clock::time_point deadline) {
  transport::ConnectionOptions connection;
  connection.max_message_bytes = options_.max_message_bytes;
  milliseconds backoff{250};
  int attempts = 0;
  std::string last_error;
  for (;;) {
    ++attempts;
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
    try {
      socket_ = transport::WebSocket::Dial(
          url_, std::clamp(left, milliseconds(100), milliseconds(10000)), connection);
      break;
    } catch (const TransportError& e) {
      last_error = e.what();
    }
    if (Clock::now() + backoff >= deadline) {
      throw PolicyError(
          ErrorReason::kConnectFailed,
          "cannot connect to " + url_ + " after " + std::to_string(attempts) + " attempts over " +
              std::to_string(options_.connect_timeout.count() / 1000) + " s: " + last_error);
    }
    if (options_.log) {
      // The first line says how long the retries go on and how to change
      // that: a wrong port otherwise costs the whole timeout in silence.
      std::string line = "cannot connect to " + url_ + " (" + last_error + "); retrying in " +
                         std::to_string(backoff.count()) + " ms";
      if (attempts == 1) {
        line += ", for up to " + std::to_string(options_.connect_timeout.count() / 1000) +
                " s (--connect-timeout SECONDS changes that; check the port if the policy "
                "server is already up)";
      }
      options_.log(line);
    }
    std::this_thread::sleep_for(backoff);
    backoff = std::min(backoff * 2, milliseconds(4000));
  }
  // The policy server's metadata map comes first.
  try {
    return socket_->Receive(std::max(options_.step_timeout, milliseconds(1000)));
  } catch (const TransportError& e) {
    Drop(1002, "handshake failed");
    throw PolicyError(ErrorReason::kHandshakeInvalid,
                      std::string("handshake: no metadata map from the policy: ") + e.what());
  }
}

PolicyInfo SocketPolicy::Start() {
  EnsureConnected();
  return *info_;
}

Value SocketPolicy::Exchange(const Value& request, double* wait_ms) {
  const common::Stopwatch t0;
  const std::string bytes = transport::Pack(request);
  const double pack_ms = t0.milliseconds();
  transport::Message reply;
  const common::Stopwatch t1;
  try {
    socket_->Send(bytes, false, options_.step_timeout);
    reply = socket_->Receive(options_.step_timeout);
  } catch (const TransportError& e) {
    Drop(1001, "connection error");
    throw FromTransport(e, options_.step_timeout);
  }
  *wait_ms = t1.milliseconds();
  if (reply.text) {
    Drop(1000, "server error");
    throw PolicyError(ErrorReason::kServerError, "policy server error: " + Limited(reply.payload));
  }
  const common::Stopwatch t2;
  Value value;
  try {
    value = transport::Unpack(reply.payload);
  } catch (const transport::DecodeError& e) {
    Drop(1003, "reply is not msgpack");
    throw PolicyError(ErrorReason::kReplyNotMsgpack,
                      std::string("reply is not a msgpack document: ") + e.what());
  }
  last_codec_ms_ = pack_ms + t2.milliseconds();
  return value;
}

void SocketPolicy::BeginEpisode(const EpisodeContext& context) {
  EnsureConnected();
  if (!info_->episode_events) return;
  double wait_ms = 0;
  const Value reply = Exchange(EncodeResetEvent(context), &wait_ms);
  if (reply.type() != Value::Type::kMap) {
    throw PolicyError(ErrorReason::kReplyNotMsgpack,
                      "reply to the reset event must be a map, got " + reply.TypeName());
  }
}

ActionChunk SocketPolicy::Infer(const Observation& observation) {
  EnsureConnected();
  const common::Stopwatch t0;
  const Value request = EncodeObservation(observation, *info_);
  const double encode_ms = t0.milliseconds();
  double wait_ms = 0;
  const Value reply = Exchange(request, &wait_ms);
  const common::Stopwatch t1;
  ActionChunk chunk;
  try {
    chunk = DecodeActionReply(
        reply,
        tasks::ActionSize(tasks::ParseControlMode(info_->control_mode.value_or("pd_joint_pos")),
                          scenes::RobotByName(observation.robot)),
        info_->adapter);
  } catch (const PolicyError&) {
    Drop(1003, "bad reply");
    throw;
  }
  last_codec_ms_ += encode_ms + t1.milliseconds();
  chunk.latency_ms = wait_ms;
  return chunk;
}

void SocketPolicy::EndEpisode(bool errored) {
  if (errored) Drop(1011, "episode ended in error");
}

}  // namespace wiser::policies
