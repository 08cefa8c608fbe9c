// WebSocket connections for remote policies (Boost.Beast over plain TCP).
//
// openpi's convention (policy-protocols.md): one connection, one binary frame per
// msgpack document, a text frame for an error, no compression. These classes move
// frames only; the codec lives in msgpack_value.h / ndarray.h, and nothing here
// knows about simulators.
//
// Roles. WebSocketServer listens and hands out one WebSocket per accepted client;
// WebSocket::Dial connects a client. Both ends are the same WebSocket class.
//
// Timeouts. Every call takes its own timeout and never blocks longer (plus the
// time a cancelled operation needs to unwind, normally microseconds; the one
// exception is Dial's lookup of a host name, which getaddrinfo does not let us
// interrupt). Each WebSocket owns its socket and a private asio::io_context: a
// call starts Beast's asynchronous operation and runs that io_context until the
// operation completes or the deadline passes (run_one_until). When a connection
// ends, we half-close and wait at most 250 ms for the peer's TCP close, within
// the call's timeout. Nothing runs in the background, so pings from the peer are
// answered only while a Receive (or a Send while a Receive is pending) runs;
// Python's websockets closes a connection after 20 s without a pong by default.
//
// Limits. Incoming messages are limited to ConnectionOptions::max_message_bytes
// (default 64 MiB; openpi itself has no limit); a larger one fails with kTooLarge
// and Beast closes the connection with code 1009. Outgoing messages are not limited.
// permessage-deflate is never negotiated. TCP_NODELAY is set on every connection:
// the lock-step exchange (one request, one reply per control step) is latency-bound.
//
// Failure semantics. Nothing a peer sends (garbage, a half-open connection, an
// oversized frame, malformed HTTP) crashes or hangs the process: it ends in a
// TransportError or, inside WebSocketServer::Accept, in that connection being
// dropped while Accept keeps waiting. After a kTimeout from Receive the connection
// stays usable: the read stays pending and the next Receive resumes it. After any
// other error (a Send timeout included: a frame may be half written) the
// connection is unusable and every later Send/Receive throws kClosed repeating
// the first error; Close() and the destructor are always safe.
//
// Threading: a WebSocket is not thread-safe (one call at a time), but different
// WebSockets, from one server or not, may be used on different threads. A
// WebSocketServer is not thread-safe either; the WebSockets it returns are
// independent of it and may outlive it.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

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

class WebSocketServer {
 public:
  // Listens on host:port; port 0 picks a free port (see port()). A host name is
  // resolved and its first address used ("localhost" may mean ::1 only; pass
  // "127.0.0.1" or "0.0.0.0" to be explicit). Throws TransportError kConnect
  // naming the address if resolving or binding fails.
  WebSocketServer(const std::string& host, int port, const ConnectionOptions& options = {});
  ~WebSocketServer();

  WebSocketServer(const WebSocketServer&) = delete;
  WebSocketServer& operator=(const WebSocketServer&) = delete;

  // The port actually bound.
  int port() const;

  // Waits up to `timeout` for a client to complete the WebSocket handshake and
  // returns its connection, or nullptr on timeout. Meanwhile (and only while
  // Accept runs) it answers plain HTTP: GET or HEAD /healthz and /health -> 200
  // "ok", another GET -> 426 Upgrade Required, any other method -> 404; then it
  // closes those connections. Connections that send garbage, send nothing for
  // 10 s, or fail the handshake are dropped without disturbing the wait. Several
  // clients may be mid-handshake at once (at most 64; more are refused). Accept
  // does not throw: failures to accept (e.g. out of descriptors) are retried.
  std::unique_ptr<WebSocket> Accept(std::chrono::milliseconds timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wiser::transport
