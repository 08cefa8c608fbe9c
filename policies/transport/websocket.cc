#include "policies/transport/websocket.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/http/error.hpp>

#include "policies/transport/websocket_impl.h"

namespace wiser::transport {

namespace beast = internal::beast;
namespace net = internal::net;
namespace websocket = internal::websocket;
using internal::Clock;
using internal::OpState;
using internal::tcp;

// ---------------------------------------------------------------- errors, URLs

TransportError::TransportError(Kind kind, std::string message)
    : std::runtime_error(std::move(message)), kind_(kind) {}

const char* TransportError::KindName(Kind kind) {
  switch (kind) {
    case Kind::kConnect:
      return "connect";
    case Kind::kHandshake:
      return "handshake";
    case Kind::kTimeout:
      return "timeout";
    case Kind::kClosed:
      return "closed";
    case Kind::kTooLarge:
      return "too_large";
    case Kind::kProtocol:
      return "protocol";
  }
  return "?";
}

namespace {

constexpr const char* kValidUrlForm = "valid form: ws://host[:port][/path]";

bool StartsWithNoCase(const std::string& s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[i])) != prefix[i]) return false;
  }
  return true;
}

[[noreturn]] void BadUrl(const std::string& url, const std::string& problem) {
  throw std::invalid_argument("websocket URL '" + url + "' " + problem + "; " + kValidUrlForm);
}

}  // namespace

WsUrl ParseWsUrl(const std::string& url) {
  if (StartsWithNoCase(url, "wss://")) {
    throw std::invalid_argument("websocket URL '" + url +
                                "' uses wss:// (TLS), which is not supported; use ws:// (" +
                                kValidUrlForm + ")");
  }
  if (!StartsWithNoCase(url, "ws://")) BadUrl(url, "does not start with ws://");
  for (const char c : url) {
    if (std::iscntrl(static_cast<unsigned char>(c)) || c == ' ') {
      BadUrl(url, "contains a space or control character");
    }
  }
  const std::string rest = url.substr(5);
  const std::size_t authority_end = std::min(rest.find_first_of("/?#"), rest.size());
  const std::string authority = rest.substr(0, authority_end);
  std::string target = rest.substr(authority_end);
  target = target.substr(0, target.find('#'));  // fragments never go on the wire
  if (target.empty() || target[0] == '?') target = "/" + target;
  if (authority.find('@') != std::string::npos) BadUrl(url, "has user information");

  WsUrl parsed;
  parsed.target = target;
  std::string port_text;
  if (!authority.empty() && authority[0] == '[') {
    const std::size_t close = authority.find(']');
    if (close == std::string::npos) BadUrl(url, "has an unterminated '[' in the host");
    parsed.host = authority.substr(1, close - 1);
    const std::string after = authority.substr(close + 1);
    if (!after.empty()) {
      if (after[0] != ':') BadUrl(url, "has text after ']'");
      port_text = after.substr(1);
      if (port_text.empty()) BadUrl(url, "has an empty port");
    }
  } else {
    const std::size_t colon = authority.find(':');
    if (colon != std::string::npos) {
      if (authority.find(':', colon + 1) != std::string::npos) {
        BadUrl(url, "has several ':' (write an IPv6 host as [::1])");
      }
      port_text = authority.substr(colon + 1);
      if (port_text.empty()) BadUrl(url, "has an empty port");
    }
    parsed.host = authority.substr(0, colon);
  }
  if (parsed.host.empty()) BadUrl(url, "has no host");
  if (!port_text.empty()) {
    const bool digits =
        port_text.size() <= 5 && std::all_of(port_text.begin(), port_text.end(),
                                             [](unsigned char c) { return std::isdigit(c) != 0; });
    const int port = digits ? std::stoi(port_text) : -1;
    if (port < 1 || port > 65535) BadUrl(url, "has port '" + port_text + "' (valid: 1-65535)");
    parsed.port = port;
  }
  return parsed;
}

// ---------------------------------------------------------------- helpers

namespace internal {

void Drain(net::io_context& ioc) {
  // Cancelled operations complete at once; the bound only guards against an
  // operation that ignores cancellation (a getaddrinfo in progress).
  ioc.restart();
  ioc.run_for(std::chrono::milliseconds(500));
}

std::string EndpointString(const tcp::endpoint& endpoint) {
  const net::ip::address address = endpoint.address();
  const std::string host = address.is_v6() ? "[" + address.to_string() + "]" : address.to_string();
  return host + ":" + std::to_string(endpoint.port());
}

std::string ByteSize(std::size_t bytes) {
  std::string out;
  if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) {
    out = std::to_string(bytes >> 20) + " MiB (";
  } else if (bytes >= (1u << 10) && bytes % (1u << 10) == 0) {
    out = std::to_string(bytes >> 10) + " KiB (";
  } else {
    return std::to_string(bytes) + " bytes";
  }
  return out + std::to_string(bytes) + " bytes)";
}

}  // namespace internal

namespace {

std::string CloseCodeName(std::uint16_t code) {
  switch (code) {
    case 1000:
      return "normal";
    case 1001:
      return "going away";
    case 1002:
      return "protocol error";
    case 1003:
      return "unsupported data";
    case 1007:
      return "invalid payload";
    case 1008:
      return "policy violation";
    case 1009:
      return "message too big";
    case 1010:
      return "extension required";
    case 1011:
      return "internal error";
    case 1012:
      return "service restart";
    case 1013:
      return "try again later";
    default:
      return "unknown";
  }
}

std::string Millis(std::chrono::milliseconds timeout) {
  return std::to_string(timeout.count()) + " ms";
}

}  // namespace

// ---------------------------------------------------------------- WebSocket::Impl

WebSocket::Impl::Impl(const ConnectionOptions& options, beast::role_type role)
    : ws(ioc), options(options), role(role) {}

WebSocket::Impl::~Impl() { Abort(); }

void WebSocket::Impl::Configure() { internal::ConfigureStream(ws, options, role); }

void WebSocket::Impl::CheckUsable() const {
  if (failure) {
    throw TransportError(
        TransportError::Kind::kClosed,
        "connection to " + peer + " is unusable after an earlier error: " + failure->what());
  }
  if (closed) {
    throw TransportError(TransportError::Kind::kClosed,
                         "connection to " + peer + " was closed locally");
  }
}

void WebSocket::Impl::Fail(TransportError error) {
  failure = error;
  Abort();
  throw error;
}

TransportError WebSocket::Impl::ErrorFor(const beast::error_code& ec,
                                         const std::string& during) const {
  using Kind = TransportError::Kind;
  const std::string who = during + " " + peer + ": ";
  const websocket::close_reason& reason = ws.reason();
  // A peer that sends its close frame and drops the connection at once makes
  // Beast's close reply fail (broken pipe, reset): the peer's code still counts.
  const bool peer_sent_close =
      reason.code != websocket::close_code::none &&
      (ec == net::error::eof || ec == net::error::connection_reset ||
       ec == net::error::broken_pipe || ec == net::error::connection_aborted);
  if (ec == websocket::error::closed || peer_sent_close) {
    if (reason.code == websocket::close_code::none) {
      return TransportError(Kind::kClosed, who + "peer closed the connection (no close code)");
    }
    std::string message = who + "peer closed the connection: code " + std::to_string(reason.code) +
                          " (" + CloseCodeName(reason.code) + ")";
    if (!reason.reason.empty()) {
      message += ", reason '" + std::string(reason.reason.data(), reason.reason.size()) + "'";
    }
    return TransportError(Kind::kClosed, message);
  }
  if (ec == net::error::eof || ec == boost::beast::http::error::end_of_stream) {
    return TransportError(Kind::kClosed,
                          who + "peer ended the TCP connection without a WebSocket close");
  }
  if (ec == net::error::connection_reset || ec == net::error::broken_pipe ||
      ec == net::error::connection_aborted) {
    return TransportError(Kind::kClosed, who + "connection reset by peer (" + ec.message() + ")");
  }
  if (ec == net::error::operation_aborted || ec == net::error::bad_descriptor) {
    return TransportError(Kind::kClosed, who + "connection closed locally");
  }
  if (ec == websocket::error::message_too_big || ec == websocket::error::buffer_overflow) {
    return TransportError(Kind::kTooLarge, who + "incoming message exceeds max_message_bytes " +
                                               internal::ByteSize(options.max_message_bytes));
  }
  return TransportError(Kind::kProtocol, who + "protocol error: " + ec.message());
}

void WebSocket::Impl::Abort() noexcept {
  beast::error_code ignored;
  internal::Socket& socket = ws.next_layer();
  if (socket.is_open()) {
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
  }
  try {
    internal::Drain(ioc);
  } catch (...) {
    // A handler cannot throw here (they only record results); be safe anyway.
  }
  read_op.reset();
  if (on_socket_closed) {
    const std::function<void()> hook = std::move(on_socket_closed);
    on_socket_closed = nullptr;
    try {
      hook();
    } catch (...) {
      // The hook only updates the server's slot table; never let it escape.
    }
  }
}

void WebSocket::Impl::Send(std::string_view payload, bool text, std::chrono::milliseconds timeout) {
  CheckUsable();
  const Clock::time_point deadline = Clock::now() + timeout;
  ws.text(text);
  auto op = std::make_shared<OpState>();
  ws.async_write(net::buffer(payload.data(), payload.size()),
                 [op](const beast::error_code& ec, std::size_t) {
                   op->done = true;
                   op->ec = ec;
                 });
  if (!internal::RunUntil(
          ioc, [&] { return op->done; }, deadline)) {
    Fail(TransportError(TransportError::Kind::kTimeout,
                        "send to " + peer + ": " + std::to_string(payload.size()) +
                            "-byte message not written within " + Millis(timeout) +
                            " (the connection is now closed)"));
  }
  if (op->ec) Fail(ErrorFor(op->ec, "send to"));
}

Message WebSocket::Impl::Receive(std::chrono::milliseconds timeout) {
  CheckUsable();
  const Clock::time_point deadline = Clock::now() + timeout;
  if (!read_op) {
    read_op = std::make_shared<OpState>();
    read_buffer.clear();
    ws.async_read(read_buffer, [op = read_op](const beast::error_code& ec, std::size_t) {
      op->done = true;
      op->ec = ec;
    });
  }
  const std::shared_ptr<OpState> op = read_op;
  if (!internal::RunUntil(
          ioc, [&] { return op->done; }, deadline)) {
    // Not fatal: the read stays pending and the next Receive resumes it.
    throw TransportError(
        TransportError::Kind::kTimeout,
        "receive from " + peer + ": no complete message within " + Millis(timeout));
  }
  read_op.reset();
  if (op->ec) Fail(ErrorFor(op->ec, "receive from"));
  Message message;
  message.text = ws.got_text();
  message.payload = beast::buffers_to_string(read_buffer.data());
  read_buffer.clear();
  return message;
}

void WebSocket::Impl::Close(std::uint16_t code, std::string_view reason,
                            std::chrono::milliseconds timeout) noexcept {
  if (closed) return;
  closed = true;
  try {
    if (!failure && ws.is_open()) {
      const Clock::time_point deadline = Clock::now() + timeout;
      // A close frame's reason is limited to 123 bytes by RFC 6455.
      const std::string_view short_reason = reason.substr(0, 123);
      websocket::close_reason close_reason(code);
      close_reason.reason.assign(short_reason.data(), short_reason.size());
      auto op = std::make_shared<OpState>();
      ws.async_close(close_reason, [op](const beast::error_code& ec) {
        op->done = true;
        op->ec = ec;
      });
      internal::RunUntil(
          ioc, [&] { return op->done; }, deadline);
      // A pending read sees the peer's close frame and ends with error::closed.
      if (read_op) {
        const std::shared_ptr<OpState> read = read_op;
        internal::RunUntil(
            ioc, [&] { return read->done; }, deadline);
      }
    }
  } catch (...) {
    // Close never throws; the socket is closed below regardless.
  }
  Abort();
}

// ---------------------------------------------------------------- WebSocket

WebSocket::WebSocket(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WebSocket::~WebSocket() = default;

void WebSocket::Send(std::string_view payload, bool text, std::chrono::milliseconds timeout) {
  impl_->Send(payload, text, timeout);
}

Message WebSocket::Receive(std::chrono::milliseconds timeout) { return impl_->Receive(timeout); }

void WebSocket::Close(std::uint16_t code, std::string_view reason,
                      std::chrono::milliseconds timeout) noexcept {
  impl_->Close(code, reason, timeout);
}

std::string WebSocket::peer() const { return impl_->peer; }

std::unique_ptr<WebSocket> WebSocket::Dial(const std::string& url,
                                           std::chrono::milliseconds timeout,
                                           const ConnectionOptions& options) {
  using Kind = TransportError::Kind;
  const WsUrl parsed = ParseWsUrl(url);
  const Clock::time_point deadline = Clock::now() + timeout;
  auto impl = std::make_unique<Impl>(options, beast::role_type::client);
  impl->peer = url;

  // Resolve. A numeric host needs no lookup; a name goes through getaddrinfo on
  // asio's resolver thread, which cannot be interrupted: a slow DNS server can
  // delay the return after a kTimeout by the resolver's own timeout.
  tcp::resolver resolver(impl->ioc);
  std::vector<tcp::endpoint> endpoints;
  beast::error_code numeric_error;
  const net::ip::address numeric = net::ip::make_address(parsed.host, numeric_error);
  if (!numeric_error) {
    endpoints.emplace_back(numeric, static_cast<unsigned short>(parsed.port));
  } else {
    auto op = std::make_shared<OpState>();
    auto results = std::make_shared<tcp::resolver::results_type>();
    resolver.async_resolve(
        parsed.host, std::to_string(parsed.port),
        [op, results](const beast::error_code& ec, tcp::resolver::results_type r) {
          op->done = true;
          op->ec = ec;
          *results = std::move(r);
        });
    if (!internal::RunUntil(
            impl->ioc, [&] { return op->done; }, deadline)) {
      resolver.cancel();
      throw TransportError(Kind::kTimeout, "dial " + url + ": resolving '" + parsed.host +
                                               "' took longer than " + Millis(timeout));
    }
    if (op->ec) {
      throw TransportError(Kind::kConnect, "dial " + url + ": cannot resolve host '" + parsed.host +
                                               "': " + op->ec.message());
    }
    for (const auto& entry : *results) endpoints.push_back(entry.endpoint());
  }

  // Connect (each resolved address in turn).
  internal::Socket& socket = impl->ws.next_layer();
  {
    auto op = std::make_shared<OpState>();
    auto endpoint = std::make_shared<tcp::endpoint>();
    net::async_connect(socket, endpoints,
                       [op, endpoint](const beast::error_code& ec, const tcp::endpoint& e) {
                         op->done = true;
                         op->ec = ec;
                         *endpoint = e;
                       });
    if (!internal::RunUntil(
            impl->ioc, [&] { return op->done; }, deadline)) {
      throw TransportError(Kind::kTimeout,
                           "dial " + url + ": TCP connect took longer than " + Millis(timeout));
    }
    if (op->ec) {
      throw TransportError(Kind::kConnect, "dial " + url + ": cannot connect to " + parsed.host +
                                               ":" + std::to_string(parsed.port) + ": " +
                                               op->ec.message());
    }
    impl->peer = internal::EndpointString(*endpoint);
  }
  beast::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);

  // WebSocket handshake.
  impl->Configure();
  {
    const std::string host_header =
        (parsed.host.find(':') != std::string::npos ? "[" + parsed.host + "]" : parsed.host) + ":" +
        std::to_string(parsed.port);
    auto op = std::make_shared<OpState>();
    auto response = std::make_shared<websocket::response_type>();
    impl->ws.async_handshake(*response, host_header, parsed.target,
                             [op, response](const beast::error_code& ec) {
                               op->done = true;
                               op->ec = ec;
                             });
    if (!internal::RunUntil(
            impl->ioc, [&] { return op->done; }, deadline)) {
      throw TransportError(Kind::kTimeout, "dial " + url + ": no WebSocket handshake reply from " +
                                               impl->peer + " within " + Millis(timeout));
    }
    if (op->ec == websocket::error::upgrade_declined) {
      throw TransportError(Kind::kHandshake,
                           "dial " + url + ": server " + impl->peer + " answered HTTP " +
                               std::to_string(response->result_int()) + " " +
                               std::string(response->reason().data(), response->reason().size()) +
                               " instead of a WebSocket upgrade" +
                               (response->result_int() == 401
                                    ? " (a wiser serve asks for a token: it is not a policy "
                                      "server; a policy reaches it with wiser_policy.dial_in)"
                                    : ""));
    }
    if (op->ec) {
      throw TransportError(Kind::kHandshake, "dial " + url + ": WebSocket handshake with " +
                                                 impl->peer + " failed: " + op->ec.message());
    }
  }
  return std::make_unique<WebSocket>(std::move(impl));
}

}  // namespace wiser::transport
