// Internal to wiser_transport: the Beast state behind a WebSocket, shared by the
// client (websocket.cc) and the server (websocket_server.cc). Not for other code.
//
// Each connection owns its io_context; calls run it until their operation is
// done or their deadline passes (see websocket.h). Completion handlers write to
// state they co-own (shared_ptr<OpState>) or to members of Impl, so a handler
// that runs after its call returned (while draining) touches no dead stack frame.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "policies/transport/websocket.h"

namespace wiser::transport::internal {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = boost::beast::websocket;
using tcp = boost::asio::ip::tcp;
using Clock = std::chrono::steady_clock;

// The TCP socket under our WebSocket streams; Beast finds its teardown (below)
// by argument-dependent lookup. Beast's default teardown for TCP half-closes and
// then reads until the peer closes its end, without a time limit: a peer that
// never does would hold a read that has already failed (bad frame, oversized
// message) open until our timeout and hide the real error behind a kTimeout.
class Socket : public tcp::socket {
 public:
  using tcp::socket::socket;
};

// How long a teardown waits for the peer to close after we half-closed. Reading
// until then drains what the peer still sends, so that our close is not a reset
// that could discard our close frame at the peer.
constexpr std::chrono::milliseconds kTeardownLinger{250};

inline void teardown(beast::role_type /*role*/, Socket& socket, beast::error_code& ec) {
  beast::error_code ignored;
  socket.shutdown(tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
  ec = {};
}

// Half-close, read and discard until the peer closes or kTeardownLinger passes,
// close, then complete (always with success: the connection is over either way).
template <typename Handler>
class TeardownOp : public std::enable_shared_from_this<TeardownOp<Handler>> {
 public:
  TeardownOp(Socket& socket, Handler handler)
      : socket_(socket), timer_(socket.get_executor()), handler_(std::move(handler)) {}

  void Start() {
    beast::error_code ignored;
    socket_.shutdown(tcp::socket::shutdown_send, ignored);
    timer_.expires_after(kTeardownLinger);
    timer_.async_wait([self = this->shared_from_this()](const beast::error_code& ec) {
      beast::error_code ignore;
      if (!ec) self->socket_.cancel(ignore);  // ends the pending read
    });
    Read();
  }

 private:
  void Read() {
    socket_.async_read_some(net::buffer(discard_), [self = this->shared_from_this()](
                                                       const beast::error_code& ec, std::size_t) {
      if (!ec) {
        self->Read();
        return;
      }
      self->timer_.cancel();
      beast::error_code ignored;
      self->socket_.close(ignored);
      Handler handler = std::move(self->handler_);
      handler(beast::error_code{});
    });
  }

  Socket& socket_;
  net::steady_timer timer_;
  Handler handler_;
  char discard_[1024];
};

template <typename Handler>
void async_teardown(beast::role_type /*role*/, Socket& socket, Handler&& handler) {
  using Op = TeardownOp<std::decay_t<Handler>>;
  std::make_shared<Op>(socket, std::forward<Handler>(handler))->Start();
}

// Completion state of one asynchronous operation.
struct OpState {
  bool done = false;
  beast::error_code ec;
};

// Runs `ioc` until `done()` or `deadline`; returns done(). Ready handlers run
// even when the deadline has already passed, so a zero timeout still polls.
template <typename Done>
bool RunUntil(net::io_context& ioc, Done&& done, Clock::time_point deadline) {
  while (!done()) {
    if (ioc.stopped()) ioc.restart();
    if (ioc.poll_one() > 0) continue;
    if (Clock::now() >= deadline) break;
    if (ioc.run_one_until(deadline) == 0) break;  // deadline, or no work left
  }
  return done();
}

// Our settings for a WebSocket stream over any next layer (the TCP socket, or
// an in-memory stream in the fuzz targets): the incoming message limit, no
// compression, no Beast timers (we time every call ourselves), one frame per
// message, our User-Agent / Server header and a client's bearer token.
template <typename NextLayer>
void ConfigureStream(websocket::stream<NextLayer>& ws, const ConnectionOptions& options,
                     beast::role_type role) {
  const std::size_t max_message_bytes = options.max_message_bytes;
  ws.read_message_max(max_message_bytes);
  // One frame per message (Beast would otherwise split at its write buffer size),
  // and a larger masking buffer so that a client's image costs few syscalls.
  ws.auto_fragment(false);
  ws.write_buffer_bytes(256 * 1024);
  websocket::permessage_deflate deflate;
  deflate.client_enable = false;
  deflate.server_enable = false;
  ws.set_option(deflate);
  websocket::stream_base::timeout no_timers;
  no_timers.handshake_timeout = websocket::stream_base::none();
  no_timers.idle_timeout = websocket::stream_base::none();
  no_timers.keep_alive_pings = false;
  ws.set_option(no_timers);
  if (role == beast::role_type::client) {
    ws.set_option(websocket::stream_base::decorator(
        [token = options.bearer_token](websocket::request_type& request) {
          request.set(beast::http::field::user_agent, "wiser-transport");
          if (!token.empty()) request.set(beast::http::field::authorization, "Bearer " + token);
        }));
  } else {
    ws.set_option(websocket::stream_base::decorator([](websocket::response_type& response) {
      response.set(beast::http::field::server, "wiser-transport");
    }));
  }
}

using UpgradeRequest = beast::http::request<beast::http::empty_body>;

// The server's request parser, with its limits: a header of at most
// `max_header_bytes`, no body.
void LimitRequestParser(beast::http::request_parser<beast::http::empty_body>& parser,
                        std::size_t max_header_bytes);

// What the server does with a complete HTTP request: upgrade it, or answer it
// (health check, 426, 404, 401) and close.
struct RequestVerdict {
  bool upgrade = false;
  ConnectionEvent::Kind event = ConnectionEvent::Kind::kHttp;  // when not upgrading
  std::string detail;
  beast::http::response<beast::http::string_body> response;  // when not upgrading
};
// `token` empty: no authentication. Never puts the sent token into `detail`.
RequestVerdict ClassifyRequest(const UpgradeRequest& request, std::string_view token);

// Runs already-cancelled operations to completion (bounded), so their handlers
// have released everything they hold.
void Drain(net::io_context& ioc);

// "127.0.0.1:54321" / "[::1]:54321".
std::string EndpointString(const tcp::endpoint& endpoint);

// "64 MiB (67108864 bytes)".
std::string ByteSize(std::size_t bytes);

}  // namespace wiser::transport::internal

namespace wiser::transport {

struct WebSocket::Impl {
  Impl(const ConnectionOptions& options, internal::beast::role_type role);
  ~Impl();

  // ConfigureStream with our options and role.
  void Configure();

  // Throws kClosed if Close() was called or an earlier error broke the connection.
  void CheckUsable() const;
  // Records `error` as the connection's failure, closes the socket, throws it.
  [[noreturn]] void Fail(TransportError error);
  // The TransportError for a failed read/write/close.
  TransportError ErrorFor(const internal::beast::error_code& ec, const std::string& during) const;
  // Closes the TCP socket (no close handshake) and drains pending operations.
  void Abort() noexcept;

  void Send(std::string_view payload, bool text, std::chrono::milliseconds timeout);
  Message Receive(std::chrono::milliseconds timeout);
  void Close(std::uint16_t code, std::string_view reason,
             std::chrono::milliseconds timeout) noexcept;

  // Declared first: destroyed last, after every object bound to it.
  internal::net::io_context ioc;
  internal::websocket::stream<internal::Socket> ws;
  const ConnectionOptions options;
  const internal::beast::role_type role;
  std::string peer;

  // The message read in progress; it may outlive a Receive that timed out.
  internal::beast::flat_buffer read_buffer;
  std::shared_ptr<internal::OpState> read_op;  // null when no read is pending

  std::optional<TransportError> failure;  // first error that broke the connection
  bool closed = false;                    // Close() was called
  // Runs once when the socket is closed (a server slot frees itself); may be empty.
  std::function<void()> on_socket_closed;
};

}  // namespace wiser::transport
