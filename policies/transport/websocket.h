// WebSocket connections for remote policies (Boost.Beast over plain TCP).
//
// openpi's convention (docs/policies.md, "Wire format"): one connection, one
// binary frame per msgpack document, a text frame for an error, no compression.
// These classes move frames only; the codec lives in msgpack_value.h /
// ndarray.h, and nothing here knows about simulators.
//
// Roles. WebSocketServer listens and hands out WebSockets to its slots (one
// slot per consumer, e.g. one per evaluation worker); WebSocket::Dial connects
// a client. Both ends are the same WebSocket class.
//
// Timeouts. Every call takes its own timeout and never blocks longer (plus the
// time a cancelled operation needs to unwind, normally microseconds; the one
// exception is Dial's lookup of a host name, which getaddrinfo does not let us
// interrupt). Each WebSocket owns its socket and a private asio::io_context: a
// call starts Beast's asynchronous operation and runs that io_context until the
// operation completes or the deadline passes (run_one_until). When a connection
// ends, we half-close and wait at most 250 ms for the peer's TCP close, within
// the call's timeout. Nothing runs in the background of a WebSocket, so pings
// from the peer are answered only while a Receive (or a Send while a Receive is
// pending) runs; Python's websockets closes a connection after 20 s without a
// pong by default.
//
// Limits. Incoming messages are limited to ConnectionOptions::max_message_bytes
// (default 64 MiB; openpi itself has no limit); a larger one fails with kTooLarge
// and Beast closes the connection with code 1009. Outgoing messages are not limited.
// permessage-deflate is never negotiated. TCP_NODELAY is set on every connection:
// the lock-step exchange (one request, one reply per control step) is latency-bound.
// Before a server-side connection is handed out, tighter limits hold (see
// ServerOptions): a client that is not yet known cannot make us allocate much.
//
// Failure semantics. Nothing a peer sends (garbage, a half-open connection, an
// oversized frame, malformed HTTP) crashes or hangs the process: it ends in a
// TransportError or, inside WebSocketServer, in that connection being closed
// (and reported through ServerOptions::on_event) while the server keeps
// serving. After a kTimeout from Receive the connection stays usable: the read
// stays pending and the next Receive resumes it. After any other error (a Send
// timeout included: a frame may be half written) the connection is unusable and
// every later Send/Receive throws kClosed repeating the first error; Close() and
// the destructor are always safe.
//
// Threading: a WebSocket is not thread-safe (one call at a time), but different
// WebSockets, from one server or not, may be used on different threads. A
// WebSocketServer is thread-safe: OpenSlot may be called from any thread, and
// each ServerSlot is used by one thread at a time. The WebSockets it hands out
// are independent of it and may outlive it.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace wiser::transport {

class TransportError : public std::runtime_error {
 public:
  enum class Kind {
    kConnect,    // refused, unreachable, DNS failure, bind failure
    kHandshake,  // the HTTP upgrade failed (e.g. the server answered 404)
    kTimeout,    // the call's timeout passed
    kClosed,     // the peer closed (close code and reason in the message) or reset
    kTooLarge,   // an incoming message exceeded max_message_bytes
    kProtocol,   // bad framing, invalid UTF-8 in a text frame, ...
  };
  TransportError(Kind kind, std::string message);
  Kind kind() const { return kind_; }
  // "connect", "handshake", "timeout", "closed", "too_large", "protocol".
  static const char* KindName(Kind kind);

 private:
  Kind kind_;
};

struct WsUrl {
  std::string host;  // name, IPv4, or IPv6 without brackets
  int port = 8000;   // openpi's default
  std::string target = "/";
};

// Parses "ws://host[:port][/path]" (scheme case-insensitive; IPv6 as "[::1]").
// Throws std::invalid_argument naming the URL and the valid form; "wss://" is
// rejected with a message saying TLS is not supported.
WsUrl ParseWsUrl(const std::string& url);

struct Message {
  bool text = false;  // openpi: text = error traceback, binary = msgpack data
  std::string payload;
};

struct ConnectionOptions {
  std::size_t max_message_bytes = 64 << 20;  // incoming messages; 64 MiB
  // Dial only: sent as `Authorization: Bearer <token>` in the upgrade request
  // when not empty (what a WebSocketServer with ServerOptions::token expects).
  std::string bearer_token;
};

class WebSocket {
 public:
  // Connects and performs the client handshake, one attempt within `timeout`.
  // Throws TransportError: kConnect (refused, unreachable, DNS; with the reason),
  // kHandshake (the HTTP status the server answered, or why the reply was no
  // WebSocket upgrade), kTimeout; std::invalid_argument for a malformed URL.
  static std::unique_ptr<WebSocket> Dial(const std::string& url, std::chrono::milliseconds timeout,
                                         const ConnectionOptions& options = {});

  // Sends one message: a binary frame, or a text frame when `text` (the payload
  // must then be UTF-8). Throws TransportError (kTimeout, kClosed, kProtocol).
  void Send(std::string_view payload, bool text, std::chrono::milliseconds timeout);

  // The next complete message. Throws TransportError: kTimeout (no complete message
  // in time; the connection stays usable), kClosed (the peer closed: "peer closed
  // the connection: code 1011 (internal error), reason '...'", or the TCP
  // connection ended without a close frame / was reset), kTooLarge (names the
  // limit), kProtocol (bad framing).
  Message Receive(std::chrono::milliseconds timeout);

  // Sends a close frame with `code` and `reason` (at most 123 bytes), waits up to
  // `timeout` for the peer's close, then closes the socket. Idempotent; never throws.
  void Close(std::uint16_t code = 1000, std::string_view reason = "",
             std::chrono::milliseconds timeout = std::chrono::milliseconds(1000)) noexcept;

  // The peer's address, "127.0.0.1:54321" or "[::1]:54321".
  std::string peer() const;

  // Closes the socket without a close handshake if Close() was not called.
  ~WebSocket();

  WebSocket(const WebSocket&) = delete;
  WebSocket& operator=(const WebSocket&) = delete;

  struct Impl;  // websocket_impl.h
  explicit WebSocket(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

// Constant-time comparison of a secret the peer sent with the expected one:
// the time taken depends on the length of `expected` only, never on where the
// two differ. False when the lengths differ.
bool TokensEqual(std::string_view sent, std::string_view expected);

// One connection the server dealt with, for logs. `detail` never holds the
// token or any header value.
struct ConnectionEvent {
  enum class Kind {
    kHealth,        // answered GET/HEAD /healthz or /health with 200
    kHttp,          // plain HTTP that is no upgrade: answered 426 or 404
    kUnauthorized,  // an upgrade without the right bearer token: answered 401
    kBadRequest,    // not HTTP, a header over the limit, a failed upgrade, ...: dropped
    kTimeout,       // the handshake (request, upgrade, first message) took too long
    kRejected,      // the first message was refused (close code and reason)
    kFull,          // every slot was taken: closed with 1013
    kTooMany,       // too many connections in their handshake: closed at once
    kAccepted,      // handed to a slot
  };
  Kind kind = Kind::kAccepted;
  std::string peer;     // "127.0.0.1:54321"
  int http_status = 0;  // the status answered, if one was
  int close_code = 0;   // the WebSocket close code sent, if one was
  std::string detail;   // why, in words
  // "health", "http", "unauthorized", "bad_request", "timeout", "rejected",
  // "full", "too_many", "accepted".
  static const char* KindName(Kind kind);
};

// What a check of the first message decides when it refuses the connection.
struct Rejection {
  Rejection(std::uint16_t code, std::string why, std::string logged = "")
      : close_code(code), reason(std::move(why)), detail(std::move(logged)) {}
  std::uint16_t close_code;  // RFC 6455: 1002 protocol error, 1008 policy violation; 4000+ own
  std::string reason;        // sent in the close frame (first 123 bytes)
  std::string detail;        // logged instead of `reason` when not empty (any length)
};

struct ServerOptions {
  // For connections once handed out (max_message_bytes).
  ConnectionOptions connection;
  // Required in the upgrade request as `Authorization: Bearer <token>` when not
  // empty; a missing or wrong one is answered 401 before the upgrade. Compared
  // with TokensEqual.
  std::string token;
  // From TCP accept to the end of the handshake: the HTTP request, the
  // upgrade and, with check_first_message, the first message.
  std::chrono::milliseconds handshake_timeout{10000};
  // Limits that hold until a connection is handed out.
  std::size_t max_header_bytes = 8 * 1024;        // the HTTP request
  std::size_t max_first_message_bytes = 1 << 20;  // the first message
  std::size_t max_handshakes = 64;                // connections in their handshake
  std::size_t max_handshakes_per_address = 16;    // of those, from one IP address
  // When set, the handshake includes the client's first message: it must
  // arrive within handshake_timeout and be accepted by this check (an empty
  // result accepts; a text frame is refused without calling it). Called on
  // the server's handshake threads, possibly several at once.
  std::function<std::optional<Rejection>(const Message& first)> check_first_message;
  // Every connection's fate. Calls are serialized (never two at once), from
  // the server's threads; keep them short. May be empty.
  std::function<void(const ConnectionEvent&)> on_event;
};

struct AcceptedConnection {
  std::unique_ptr<WebSocket> socket;
  std::optional<Message> first;  // with ServerOptions::check_first_message
};

class ServerSlot;

// Whether `host`, resolved as WebSocketServer resolves it, is a loopback
// address (127.0.0.0/8 or ::1). Throws TransportError kConnect naming the host
// when it does not resolve.
bool IsLoopbackHost(const std::string& host);

class WebSocketServer {
 public:
  // Listens on host:port; port 0 picks a free port (see port()). A host name is
  // resolved and its first address used ("localhost" may mean ::1 only; pass
  // "127.0.0.1" or "0.0.0.0" to be explicit). Throws TransportError kConnect
  // naming the address if resolving or binding fails. Connections wait in the
  // kernel's backlog until the first slot is opened.
  WebSocketServer(const std::string& host, int port, ServerOptions options = {});
  // Closes connections still in their handshake or waiting in a slot (1000,
  // "server shutting down"); those handed out stay open.
  ~WebSocketServer();

  WebSocketServer(const WebSocketServer&) = delete;
  WebSocketServer& operator=(const WebSocketServer&) = delete;

  // The port actually bound.
  int port() const;
  // The address actually bound, "0.0.0.0:8000".
  std::string address() const;

  // A claim on one connection (see ServerSlot). The first call starts the
  // server: from then on, a background thread accepts and answers clients
  // whether or not anyone waits in ServerSlot::Accept. It answers plain HTTP
  // itself (GET or HEAD /healthz and /health -> 200 "ok", another GET -> 426
  // Upgrade Required, any other method -> 404), answers an upgrade without the
  // token with 401, and performs each connection's handshake under its own
  // deadline on a thread of its own (at most max_handshakes at once; more are
  // closed at once). A connection that completes it goes to a free slot, where
  // it waits for that slot's Accept; when every slot holds or awaits a
  // connection, it is closed with 1013 (try again later). A released slot
  // returns to a pool that later OpenSlot calls draw from, so the number of
  // slots is the largest number ever owned at once.
  std::unique_ptr<ServerSlot> OpenSlot();

  // For one consumer at a time: opens a slot, waits up to `timeout` on it and
  // releases it again; the connection returned keeps the slot until closed.
  // nullptr on timeout. Never throws for a client's misbehaviour.
  std::unique_ptr<WebSocket> Accept(std::chrono::milliseconds timeout);

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// One consumer's claim on a server connection. Its connection (when one is
// handed out) counts against the slot until that WebSocket is closed or
// destroyed; then the slot is free for the next client. Use from one thread;
// may outlive its server (Accept then returns nothing at once).
class ServerSlot {
 public:
  ~ServerSlot();  // back to the server's pool
  ServerSlot(const ServerSlot&) = delete;
  ServerSlot& operator=(const ServerSlot&) = delete;

  // Waits up to `timeout` for a client to complete its handshake into this
  // slot. Returns nothing on timeout or once the server is gone. If this
  // slot's previous connection is still open, waits for it to close first.
  std::optional<AcceptedConnection> Accept(std::chrono::milliseconds timeout);

  struct State;
  explicit ServerSlot(std::shared_ptr<State> state);

 private:
  std::shared_ptr<State> state_;
};

}  // namespace wiser::transport
