// WebSocketServer: the listener. It reads new connections' HTTP requests on its
// own io_context (several at once, each bounded by a timer), answers health
// checks and plain HTTP itself, and turns an upgrade request into a WebSocket
// with a private io_context by moving the socket's descriptor over.
#include <unistd.h>

#include <algorithm>
#include <deque>
#include <list>
#include <optional>

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/http.hpp>

#include "policies/transport/websocket.h"
#include "policies/transport/websocket_impl.h"

namespace wiser::transport {

namespace beast = internal::beast;
namespace http = boost::beast::http;
namespace net = internal::net;
namespace websocket = internal::websocket;
using internal::Clock;
using internal::OpState;
using internal::tcp;

namespace {

// A client that has not sent a complete request by then is dropped.
constexpr std::chrono::seconds kRequestTimeout{10};
// Bound on connections between accept and upgrade (or health answer).
constexpr std::size_t kMaxPendingConnections = 64;
constexpr std::size_t kMaxRequestHeaderBytes = 16 * 1024;

}  // namespace

struct WebSocketServer::Impl {
  // One accepted TCP connection whose request is being read or answered.
  struct Pending {
    explicit Pending(tcp::socket s) : socket(std::move(s)), timer(socket.get_executor()) {}
    tcp::socket socket;
    net::steady_timer timer;
    beast::flat_buffer buffer;
    http::request_parser<http::empty_body> parser;
    http::response<http::string_body> response;
    char discard[512];
  };

  Impl(const std::string& host, int port, const ConnectionOptions& options);
  ~Impl();

  void StartAccept();
  void OnRequest(const std::shared_ptr<Pending>& p, const beast::error_code& ec);
  void Answer(const std::shared_ptr<Pending>& p);
  void Linger(const std::shared_ptr<Pending>& p);
  void Drop(const std::shared_ptr<Pending>& p);
  std::unique_ptr<WebSocket> Upgrade(const std::shared_ptr<Pending>& p, Clock::time_point deadline);

  // Declared first: destroyed last, after every object bound to it.
  net::io_context ioc;
  tcp::acceptor acceptor;
  net::steady_timer retry_timer;
  const ConnectionOptions options;
  std::string address;  // "127.0.0.1:8000", for messages
  bool accepting = false;
  std::list<std::shared_ptr<Pending>> pending;
  // Upgrade requests read completely, oldest first; Accept hands them out.
  std::deque<std::shared_ptr<Pending>> ready;
};

WebSocketServer::Impl::Impl(const std::string& host, int port, const ConnectionOptions& options)
    : acceptor(ioc), retry_timer(ioc), options(options) {
  using Kind = TransportError::Kind;
  const std::string requested = host + ":" + std::to_string(port);
  if (port < 0 || port > 65535) {
    throw TransportError(Kind::kConnect, "listen on " + requested + ": port must be 0-65535");
  }
  beast::error_code ec;
  tcp::resolver resolver(ioc);
  const auto endpoints = resolver.resolve(
      host, std::to_string(port), tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec || endpoints.empty()) {
    throw TransportError(Kind::kConnect, "listen on " + requested + ": cannot resolve '" + host +
                                             "': " + (ec ? ec.message() : "no address"));
  }
  const tcp::endpoint endpoint = *endpoints.begin();
  auto fail = [&](const char* step) {
    throw TransportError(Kind::kConnect, "listen on " + requested + " (" +
                                             internal::EndpointString(endpoint) + "): " + step +
                                             " failed: " + ec.message());
  };
  if (acceptor.open(endpoint.protocol(), ec); ec) fail("open");
  if (acceptor.set_option(net::socket_base::reuse_address(true), ec); ec) fail("SO_REUSEADDR");
  if (acceptor.bind(endpoint, ec); ec) fail("bind");
  if (acceptor.listen(net::socket_base::max_listen_connections, ec); ec) fail("listen");
  address = internal::EndpointString(acceptor.local_endpoint(ec));
}

WebSocketServer::Impl::~Impl() {
  beast::error_code ignored;
  acceptor.close(ignored);
  retry_timer.cancel();
  for (const auto& p : pending) {
    p->timer.cancel();
    p->socket.close(ignored);
  }
  for (const auto& p : ready) p->socket.close(ignored);
  try {
    internal::Drain(ioc);
  } catch (...) {
  }
  pending.clear();
  ready.clear();
}

void WebSocketServer::Impl::StartAccept() {
  if (accepting || !acceptor.is_open()) return;
  accepting = true;
  acceptor.async_accept([this](const beast::error_code& ec, tcp::socket socket) {
    accepting = false;
    if (ec == net::error::operation_aborted) return;  // shutting down
    if (ec) {
      // Out of descriptors, a connection aborted before accept, ...: try again
      // shortly rather than spinning.
      retry_timer.expires_after(std::chrono::milliseconds(100));
      retry_timer.async_wait([this](const beast::error_code& e) {
        if (!e) StartAccept();
      });
      return;
    }
    beast::error_code ignored;
    if (pending.size() + ready.size() >= kMaxPendingConnections) {
      socket.close(ignored);
    } else {
      socket.set_option(tcp::no_delay(true), ignored);
      auto p = std::make_shared<Pending>(std::move(socket));
      pending.push_back(p);
      p->parser.header_limit(kMaxRequestHeaderBytes);
      p->parser.body_limit(0);
      p->timer.expires_after(kRequestTimeout);
      p->timer.async_wait([p](const beast::error_code& e) {
        if (e) return;  // cancelled: the request was answered or upgraded
        beast::error_code ignore;
        p->socket.close(ignore);  // the pending read or write then fails -> Drop
      });
      http::async_read(p->socket, p->buffer, p->parser,
                       [this, p](const beast::error_code& e, std::size_t) { OnRequest(p, e); });
    }
    StartAccept();
  });
}

void WebSocketServer::Impl::OnRequest(const std::shared_ptr<Pending>& p,
                                      const beast::error_code& ec) {
  if (ec) {  // garbage, an oversized header, a timeout, a disconnect
    Drop(p);
    return;
  }
  if (websocket::is_upgrade(p->parser.get())) {
    p->timer.cancel();
    pending.remove(p);
    ready.push_back(p);
    return;
  }
  Answer(p);
}

void WebSocketServer::Impl::Answer(const std::shared_ptr<Pending>& p) {
  const auto& request = p->parser.get();
  const beast::string_view target = request.target();
  const beast::string_view path = target.substr(0, target.find('?'));
  const bool get = request.method() == http::verb::get;
  const bool head = request.method() == http::verb::head;
  http::response<http::string_body>& response = p->response;
  response.version(request.version());
  response.set(http::field::server, "wiser-transport");
  response.set(http::field::content_type, "text/plain");
  response.keep_alive(false);
  if ((get || head) && (path == "/healthz" || path == "/health")) {
    response.result(http::status::ok);
    response.body() = "ok";
  } else if (get) {
    response.result(http::status::upgrade_required);
    response.set(http::field::upgrade, "websocket");
    response.body() = "this port speaks WebSocket (ws://); plain HTTP serves only /healthz\n";
  } else {
    response.result(http::status::not_found);
    response.body() = "not found\n";
  }
  response.prepare_payload();
  if (head) response.body().clear();  // Content-Length stays that of the GET answer
  http::async_write(p->socket, response, [this, p](const beast::error_code& e, std::size_t) {
    if (e) {
      Drop(p);
    } else {
      Linger(p);
    }
  });
}

// Half-closes and reads until the client closes too, so that unread request
// bytes do not turn our close into a reset that could discard the answer.
void WebSocketServer::Impl::Linger(const std::shared_ptr<Pending>& p) {
  beast::error_code ignored;
  p->socket.shutdown(tcp::socket::shutdown_send, ignored);
  p->socket.async_read_some(net::buffer(p->discard),
                            [this, p](const beast::error_code& e, std::size_t) {
                              if (e) {
                                Drop(p);
                              } else {
                                Linger(p);
                              }
                            });
}

void WebSocketServer::Impl::Drop(const std::shared_ptr<Pending>& p) {
  beast::error_code ignored;
  p->timer.cancel();
  p->socket.close(ignored);
  pending.remove(p);
}

std::unique_ptr<WebSocket> WebSocketServer::Impl::Upgrade(const std::shared_ptr<Pending>& p,
                                                          Clock::time_point deadline) {
  beast::error_code ec;
  if (p->buffer.size() > 0) {
    // RFC 6455 4.1: the client must wait for our 101 before sending frames.
    p->socket.close(ec);
    return nullptr;
  }
  const tcp::endpoint local = p->socket.local_endpoint(ec);
  if (ec) return nullptr;
  const tcp::endpoint remote = p->socket.remote_endpoint(ec);
  if (ec) return nullptr;
  // Move the descriptor onto the new connection's own io_context.
  const tcp::socket::native_handle_type fd = p->socket.release(ec);
  if (ec) return nullptr;
  auto impl = std::make_unique<WebSocket::Impl>(options, beast::role_type::server);
  impl->ws.next_layer().assign(local.protocol(), fd, ec);
  if (ec) {
    ::close(fd);
    return nullptr;
  }
  impl->peer = internal::EndpointString(remote);
  impl->Configure();
  auto op = std::make_shared<OpState>();
  impl->ws.async_accept(p->parser.get(), [op](const beast::error_code& e) {
    op->done = true;
    op->ec = e;
  });
  // Writing the 101 answer does not wait for the client; allow a moment even
  // when the Accept deadline has nearly passed.
  const Clock::time_point handshake_deadline =
      std::max(deadline, Clock::now() + std::chrono::milliseconds(200));
  if (!internal::RunUntil(
          impl->ioc, [&] { return op->done; }, handshake_deadline) ||
      op->ec) {
    return nullptr;  // ~Impl closes the socket and drains
  }
  return std::make_unique<WebSocket>(std::move(impl));
}

// ---------------------------------------------------------------- WebSocketServer

WebSocketServer::WebSocketServer(const std::string& host, int port,
                                 const ConnectionOptions& options)
    : impl_(std::make_unique<Impl>(host, port, options)) {}

WebSocketServer::~WebSocketServer() = default;

int WebSocketServer::port() const {
  beast::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

std::unique_ptr<WebSocket> WebSocketServer::Accept(std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  impl_->StartAccept();
  while (true) {
    while (!impl_->ready.empty()) {
      const std::shared_ptr<Impl::Pending> p = impl_->ready.front();
      impl_->ready.pop_front();
      if (std::unique_ptr<WebSocket> ws = impl_->Upgrade(p, deadline)) return ws;
    }
    if (!internal::RunUntil(
            impl_->ioc, [&] { return !impl_->ready.empty(); }, deadline)) {
      return nullptr;
    }
  }
}

}  // namespace wiser::transport
