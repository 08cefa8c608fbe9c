// WebSocketServer: the listener, its slots and the handshakes.
//
// Three kinds of threads touch a server:
//   - the server thread runs the listener's io_context: it accepts, reads each
//     new connection's HTTP request (several at once, each under its deadline),
//     answers health checks, plain HTTP and missing tokens itself, and starts a
//     handshake thread for each authorized upgrade request;
//   - a handshake thread owns one connection, moved onto the private
//     io_context of a new WebSocket: it answers the upgrade, reads the first
//     message (with check_first_message), then gives the connection to a free
//     slot or closes it (1013 when every slot is taken);
//   - consumers wait in ServerSlot::Accept, on a condition variable.
// The slot table is shared (shared_ptr) by the server, its slots and every
// WebSocket it handed out, so any of them may outlive the others.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <condition_variable>
#include <limits>
#include <list>
#include <map>
#include <mutex>
#include <thread>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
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
using Kind = ConnectionEvent::Kind;

// ---------------------------------------------------------------- tokens, events

bool TokensEqual(std::string_view sent, std::string_view expected) {
  // Walk the expected token whatever was sent, so that the time depends on
  // its length only; `volatile` keeps the compiler from stopping early.
  volatile unsigned char difference = sent.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const unsigned char s = i < sent.size() ? static_cast<unsigned char>(sent[i]) : 0;
    difference = difference | (s ^ static_cast<unsigned char>(expected[i]));
  }
  return difference == 0;
}

const char* ConnectionEvent::KindName(Kind kind) {
  switch (kind) {
    case Kind::kHealth:
      return "health";
    case Kind::kHttp:
      return "http";
    case Kind::kUnauthorized:
      return "unauthorized";
    case Kind::kBadRequest:
      return "bad_request";
    case Kind::kTimeout:
      return "timeout";
    case Kind::kRejected:
      return "rejected";
    case Kind::kFull:
      return "full";
    case Kind::kTooMany:
      return "too_many";
    case Kind::kAccepted:
      return "accepted";
  }
  return "?";
}

// ---------------------------------------------------------------- requests

namespace internal {

void LimitRequestParser(http::request_parser<http::empty_body>& parser,
                        std::size_t max_header_bytes) {
  parser.header_limit(static_cast<std::uint32_t>(
      std::min<std::size_t>(max_header_bytes, std::numeric_limits<std::uint32_t>::max())));
  parser.body_limit(0);
}

namespace {

bool EqualsNoCase(beast::string_view a, beast::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

// Why `request` is not authorized, or "" when its bearer token matches.
std::string AuthorizationProblem(const UpgradeRequest& request, std::string_view token) {
  const auto field = request.find(http::field::authorization);
  if (field == request.end()) return "no Authorization header (expected: Bearer <token>)";
  if (std::next(field) != request.end() && std::next(field)->name() == http::field::authorization) {
    return "several Authorization headers";
  }
  beast::string_view value = field->value();
  const std::size_t space = value.find(' ');
  if (space == beast::string_view::npos || !EqualsNoCase(value.substr(0, space), "bearer")) {
    return "Authorization header is not 'Bearer <token>'";
  }
  value.remove_prefix(space);
  while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
  while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
  if (!TokensEqual(std::string_view(value.data(), value.size()), token)) return "wrong token";
  return "";
}

}  // namespace

RequestVerdict ClassifyRequest(const UpgradeRequest& request, std::string_view token) {
  RequestVerdict verdict;
  http::response<http::string_body>& response = verdict.response;
  response.version(request.version() == 10 ? 10 : 11);
  response.set(http::field::server, "wiser-transport");
  response.set(http::field::content_type, "text/plain");
  response.keep_alive(false);
  const bool get = request.method() == http::verb::get;
  const bool head = request.method() == http::verb::head;
  if (websocket::is_upgrade(request)) {
    const std::string problem = token.empty() ? "" : AuthorizationProblem(request, token);
    if (problem.empty()) {
      verdict.upgrade = true;
      return verdict;
    }
    verdict.event = Kind::kUnauthorized;
    verdict.detail = problem;
    response.result(http::status::unauthorized);
    response.set(http::field::www_authenticate, "Bearer realm=\"wiser\"");
    response.body() =
        "wiser: this server needs a token: send the header 'Authorization: Bearer <token>' "
        "(wiser_policy.dial_in reads it from token= or WISER_TOKEN)\n";
  } else {
    const beast::string_view target = request.target();
    const beast::string_view path = target.substr(0, target.find('?'));
    if ((get || head) && (path == "/healthz" || path == "/health")) {
      verdict.event = Kind::kHealth;
      verdict.detail = "health check";
      response.result(http::status::ok);
      response.body() = "ok";
    } else if (get) {
      verdict.event = Kind::kHttp;
      verdict.detail = "plain HTTP GET without an upgrade: answered 426";
      response.result(http::status::upgrade_required);
      response.set(http::field::upgrade, "websocket");
      response.body() = "this port speaks WebSocket (ws://); plain HTTP serves only /healthz\n";
    } else {
      verdict.event = Kind::kHttp;
      verdict.detail = "HTTP " + std::string(request.method_string().substr(0, 16)) +
                       " without an upgrade: answered 404";
      response.result(http::status::not_found);
      response.body() = "not found\n";
    }
  }
  response.prepare_payload();
  if (head) response.body().clear();  // Content-Length stays that of the GET answer
  return verdict;
}

}  // namespace internal

// ---------------------------------------------------------------- the slot table

// A slot: empty (free for the next client), queued (a connection waits for
// Accept) or held (handed out, open). `owned`: a ServerSlot holds it.
struct SlotRecord {
  enum class State { kEmpty, kQueued, kHeld };
  State state = State::kEmpty;
  bool owned = false;
  std::optional<AcceptedConnection> queued;
};

struct SlotTable {
  std::mutex mutex;                 // guards everything below
  std::condition_variable changed;  // a slot got a connection, or the server closed
  std::vector<std::shared_ptr<SlotRecord>> slots;
  bool closed = false;  // the server is gone
};

struct ServerSlot::State {
  std::shared_ptr<SlotTable> table;
  std::shared_ptr<SlotRecord> record;
};

// ---------------------------------------------------------------- the server

namespace {

// The address a server listens on; throws TransportError kConnect.
tcp::endpoint ResolveListenAddress(net::io_context& ioc, const std::string& host, int port) {
  using TKind = TransportError::Kind;
  const std::string requested = host + ":" + std::to_string(port);
  if (port < 0 || port > 65535) {
    throw TransportError(TKind::kConnect, "listen on " + requested + ": port must be 0-65535");
  }
  beast::error_code ec;
  tcp::resolver resolver(ioc);
  const auto endpoints = resolver.resolve(
      host, std::to_string(port), tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec || endpoints.empty()) {
    throw TransportError(TKind::kConnect, "listen on " + requested + ": cannot resolve '" + host +
                                              "': " + (ec ? ec.message() : "no address"));
  }
  return *endpoints.begin();
}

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
    std::string peer, address;  // "1.2.3.4:5678", "1.2.3.4"
    Clock::time_point deadline;
    bool timed_out = false;
    char discard[512];
  };

  // One connection in its WebSocket handshake, on a thread of its own.
  struct Handshake {
    std::thread thread;
    std::mutex mutex;                 // guards impl (and the io_context behind it, for posting)
    WebSocket::Impl* impl = nullptr;  // null once the thread no longer runs it
    bool done = false;                // guarded by mutex
  };

  Impl(const std::string& host, int port, ServerOptions options);
  ~Impl();

  void Event(Kind kind, const std::string& peer, const std::string& detail, int http_status = 0,
             int close_code = 0);
  void Start();  // once: posts the first accept
  void StartAccept();
  void OnAccepted(tcp::socket socket);
  void OnRequest(const std::shared_ptr<Pending>& p, const beast::error_code& ec);
  void Answer(const std::shared_ptr<Pending>& p, internal::RequestVerdict verdict);
  void Linger(const std::shared_ptr<Pending>& p);
  void Drop(const std::shared_ptr<Pending>& p);  // closes; releases its handshake place
  void Release(const std::string& address);      // a handshake ended (any way)
  void Upgrade(const std::shared_ptr<Pending>& p);
  void RunHandshake(std::unique_ptr<WebSocket::Impl> impl, internal::UpgradeRequest request,
                    Clock::time_point deadline, std::string address,
                    const std::shared_ptr<Handshake>& record);
  // Gives a finished handshake to a free slot, or closes it with 1013.
  void Deliver(std::unique_ptr<WebSocket::Impl> impl, std::optional<Message> first);
  void ReapHandshakes(bool all);

  const ServerOptions options;
  std::shared_ptr<SlotTable> table = std::make_shared<SlotTable>();

  // Declared before everything bound to it: destroyed after them.
  net::io_context ioc;
  tcp::acceptor acceptor;
  net::steady_timer retry_timer;
  // As bound; fixed after construction (read from any thread).
  std::string address;  // "127.0.0.1:8000"
  int bound_port = 0;
  net::executor_work_guard<net::io_context::executor_type> work;
  std::thread thread;  // runs ioc; started by Start()

  std::once_flag started;
  std::mutex event_mutex;  // serializes options.on_event

  // Server-thread state (touched only by handlers on ioc).
  bool accepting = false;
  std::list<std::shared_ptr<Pending>> pending;

  std::mutex handshake_mutex;  // guards handshakes, counts, stopping
  std::list<std::shared_ptr<Handshake>> handshakes;
  std::size_t in_handshake = 0;                    // pending requests + handshake threads
  std::map<std::string, std::size_t> per_address;  // of those, by IP address
  bool stopping = false;
};

WebSocketServer::Impl::Impl(const std::string& host, int port, ServerOptions opts)
    : options(std::move(opts)), acceptor(ioc), retry_timer(ioc), work(ioc.get_executor()) {
  using TKind = TransportError::Kind;
  const std::string requested = host + ":" + std::to_string(port);
  const tcp::endpoint endpoint = ResolveListenAddress(ioc, host, port);
  beast::error_code ec;
  auto fail = [&](const char* step) {
    throw TransportError(TKind::kConnect, "listen on " + requested + " (" +
                                              internal::EndpointString(endpoint) + "): " + step +
                                              " failed: " + ec.message());
  };
  if (acceptor.open(endpoint.protocol(), ec); ec) fail("open");
  if (acceptor.set_option(net::socket_base::reuse_address(true), ec); ec) fail("SO_REUSEADDR");
  if (acceptor.bind(endpoint, ec); ec) fail("bind");
  if (acceptor.listen(net::socket_base::max_listen_connections, ec); ec) fail("listen");
  const tcp::endpoint bound = acceptor.local_endpoint(ec);
  address = internal::EndpointString(bound);
  bound_port = bound.port();
}

WebSocketServer::Impl::~Impl() {
  {
    std::lock_guard<std::mutex> lock(handshake_mutex);
    stopping = true;
  }
  // The server thread: stop accepting, drop every pending request.
  if (thread.joinable()) {
    net::post(ioc, [this] {
      beast::error_code ignored;
      acceptor.close(ignored);
      retry_timer.cancel();
      for (const auto& p : pending) {
        p->timer.cancel();
        p->socket.close(ignored);
      }
    });
    work.reset();
    thread.join();
  }
  beast::error_code ignored;
  acceptor.close(ignored);
  pending.clear();
  // Handshake threads: end their pending operations, then wait for them.
  {
    std::lock_guard<std::mutex> lock(handshake_mutex);
    for (const auto& h : handshakes) {
      std::lock_guard<std::mutex> hold(h->mutex);
      if (h->impl != nullptr) {
        WebSocket::Impl* impl = h->impl;
        net::post(impl->ioc, [impl] {
          beast::error_code ignore;
          impl->ws.next_layer().close(ignore);
        });
      }
    }
  }
  ReapHandshakes(/*all=*/true);
  // Connections waiting in slots are closed; slots learn the server is gone.
  std::vector<AcceptedConnection> orphans;
  {
    std::lock_guard<std::mutex> lock(table->mutex);
    table->closed = true;
    for (const auto& slot : table->slots) {
      if (slot->state == SlotRecord::State::kQueued) {
        orphans.push_back(std::move(*slot->queued));
        slot->queued.reset();
        slot->state = SlotRecord::State::kEmpty;
      }
    }
  }
  table->changed.notify_all();
  for (AcceptedConnection& c : orphans) c.socket->Close(1000, "server shutting down");
}

void WebSocketServer::Impl::Event(Kind kind, const std::string& peer, const std::string& detail,
                                  int http_status, int close_code) {
  if (!options.on_event) return;
  ConnectionEvent event;
  event.kind = kind;
  event.peer = peer;
  event.detail = detail;
  event.http_status = http_status;
  event.close_code = close_code;
  std::lock_guard<std::mutex> lock(event_mutex);
  try {
    options.on_event(event);
  } catch (...) {
    // A logging failure must not take the server down.
  }
}

void WebSocketServer::Impl::Start() {
  std::call_once(started, [this] {
    net::post(ioc, [this] { StartAccept(); });
    thread = std::thread([this] {
      for (;;) {
        try {
          ioc.run();
          return;  // no work left: the destructor released the guard
        } catch (...) {
          // Handlers record results and do not throw; keep serving regardless.
        }
      }
    });
  });
}

void WebSocketServer::Impl::StartAccept() {
  if (accepting || !acceptor.is_open()) return;
  accepting = true;
  acceptor.async_accept([this](const beast::error_code& ec, tcp::socket socket) {
    accepting = false;
    if (ec == net::error::operation_aborted || !acceptor.is_open()) return;  // shutting down
    if (ec) {
      // Out of descriptors, a connection aborted before accept, ...: try again
      // shortly rather than spinning.
      retry_timer.expires_after(std::chrono::milliseconds(100));
      retry_timer.async_wait([this](const beast::error_code& e) {
        if (!e) StartAccept();
      });
      return;
    }
    OnAccepted(std::move(socket));
    StartAccept();
  });
}

void WebSocketServer::Impl::OnAccepted(tcp::socket socket) {
  beast::error_code ec;
  const tcp::endpoint remote = socket.remote_endpoint(ec);
  if (ec) return;  // already gone
  const std::string peer = internal::EndpointString(remote);
  const std::string ip = remote.address().to_string();
  std::string refused;
  {
    std::lock_guard<std::mutex> lock(handshake_mutex);
    const std::size_t from_ip = per_address.count(ip) ? per_address[ip] : 0;
    if (in_handshake >= options.max_handshakes) {
      refused = std::to_string(in_handshake) + " connections already in their handshake (limit " +
                std::to_string(options.max_handshakes) + ")";
    } else if (from_ip >= options.max_handshakes_per_address) {
      refused = std::to_string(from_ip) + " connections from " + ip +
                " already in their handshake (limit " +
                std::to_string(options.max_handshakes_per_address) + ")";
    } else {
      ++in_handshake;
      ++per_address[ip];
    }
  }
  if (!refused.empty()) {
    socket.close(ec);
    Event(Kind::kTooMany, peer, refused);
    return;
  }
  socket.set_option(tcp::no_delay(true), ec);
  auto p = std::make_shared<Pending>(std::move(socket));
  p->peer = peer;
  p->address = ip;
  p->deadline = Clock::now() + options.handshake_timeout;
  pending.push_back(p);
  internal::LimitRequestParser(p->parser, options.max_header_bytes);
  p->timer.expires_at(p->deadline);
  p->timer.async_wait([p](const beast::error_code& e) {
    if (e) return;  // cancelled: the request was answered or upgraded
    p->timed_out = true;
    beast::error_code ignore;
    p->socket.close(ignore);  // the pending read or write then fails -> Drop
  });
  http::async_read(p->socket, p->buffer, p->parser,
                   [this, p](const beast::error_code& e, std::size_t) { OnRequest(p, e); });
}

void WebSocketServer::Impl::OnRequest(const std::shared_ptr<Pending>& p,
                                      const beast::error_code& ec) {
  if (ec) {  // garbage, an oversized header, a timeout, a disconnect
    const std::string ms = std::to_string(options.handshake_timeout.count()) + " ms";
    if (p->timed_out) {
      Event(Kind::kTimeout, p->peer, "no complete HTTP request within " + ms);
    } else if (ec == http::error::header_limit) {
      Event(Kind::kBadRequest, p->peer,
            "HTTP request header over " + internal::ByteSize(options.max_header_bytes));
    } else if ((ec == http::error::end_of_stream || ec == net::error::eof) &&
               !p->parser.got_some()) {
      Event(Kind::kBadRequest, p->peer, "closed without sending a request");
    } else {
      Event(Kind::kBadRequest, p->peer, "not an HTTP request: " + ec.message());
    }
    Drop(p);
    return;
  }
  internal::RequestVerdict verdict = internal::ClassifyRequest(p->parser.get(), options.token);
  if (verdict.upgrade) {
    Upgrade(p);
  } else {
    Answer(p, std::move(verdict));
  }
}

void WebSocketServer::Impl::Answer(const std::shared_ptr<Pending>& p,
                                   internal::RequestVerdict verdict) {
  p->response = std::move(verdict.response);
  Event(verdict.event, p->peer, verdict.detail, p->response.result_int());
  http::async_write(p->socket, p->response, [this, p](const beast::error_code& e, std::size_t) {
    if (e) {
      Drop(p);
    } else {
      Linger(p);
    }
  });
}

// Half-closes and reads until the client closes too (or the deadline closes
// the socket), so that unread request bytes do not turn our close into a
// reset that could discard the answer.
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
  Release(p->address);
}

void WebSocketServer::Impl::Release(const std::string& ip) {
  std::lock_guard<std::mutex> lock(handshake_mutex);
  --in_handshake;
  const auto it = per_address.find(ip);
  if (it != per_address.end() && --it->second == 0) per_address.erase(it);
}

void WebSocketServer::Impl::Upgrade(const std::shared_ptr<Pending>& p) {
  p->timer.cancel();
  pending.remove(p);
  beast::error_code ec;
  if (p->buffer.size() > 0) {
    // RFC 6455 4.1: the client must wait for our 101 before sending frames.
    Event(Kind::kBadRequest, p->peer, "sent data before the upgrade was answered");
    p->socket.close(ec);
    Release(p->address);
    return;
  }
  const tcp::endpoint local = p->socket.local_endpoint(ec);
  // Move the descriptor onto the new connection's own io_context.
  const tcp::socket::native_handle_type fd = ec ? -1 : p->socket.release(ec);
  auto impl = std::make_unique<WebSocket::Impl>(options.connection, beast::role_type::server);
  if (!ec) impl->ws.next_layer().assign(local.protocol(), fd, ec);
  if (ec) {
    if (fd >= 0 && !impl->ws.next_layer().is_open()) ::close(fd);
    Event(Kind::kBadRequest, p->peer, "cannot take over the connection: " + ec.message());
    p->socket.close(ec);
    Release(p->address);
    return;
  }
  impl->peer = p->peer;
  auto record = std::make_shared<Handshake>();
  record->impl = impl.get();
  {
    std::lock_guard<std::mutex> lock(handshake_mutex);
    if (!stopping) {
      ReapHandshakes(/*all=*/false);
      handshakes.push_back(record);
      record->thread = std::thread(&Impl::RunHandshake, this, std::move(impl),
                                   internal::UpgradeRequest(p->parser.release()), p->deadline,
                                   p->address, record);
      return;
    }
  }
  impl.reset();
  Release(p->address);
}

void WebSocketServer::Impl::RunHandshake(std::unique_ptr<WebSocket::Impl> impl,
                                         internal::UpgradeRequest request,
                                         Clock::time_point deadline, std::string ip,
                                         const std::shared_ptr<Handshake>& record) {
  const std::string peer = impl->peer;
  const std::string ms = std::to_string(options.handshake_timeout.count()) + " ms";
  // Ends this thread's hold on the connection (so the destructor no longer
  // posts to it) and its place among the handshakes; `done` comes last, as the
  // server thread joins threads that are done while it holds handshake_mutex.
  const auto finish = [&] {
    {
      std::lock_guard<std::mutex> lock(record->mutex);
      record->impl = nullptr;
    }
    impl.reset();
    Release(ip);
    std::lock_guard<std::mutex> lock(record->mutex);
    record->done = true;
  };
  impl->Configure();
  impl->ws.read_message_max(
      std::min(options.connection.max_message_bytes, options.max_first_message_bytes));
  auto op = std::make_shared<OpState>();
  impl->ws.async_accept(request, [op](const beast::error_code& e) {
    op->done = true;
    op->ec = e;
  });
  // Writing the 101 answer does not wait for the client; allow a moment even
  // when the deadline has nearly passed.
  const Clock::time_point accept_deadline =
      std::max(deadline, Clock::now() + std::chrono::milliseconds(200));
  if (!internal::RunUntil(
          impl->ioc, [&] { return op->done; }, accept_deadline) ||
      op->ec) {
    Event(op->done ? Kind::kBadRequest : Kind::kTimeout, peer,
          op->done ? "WebSocket upgrade failed: " + op->ec.message()
                   : "WebSocket upgrade not completed within " + ms);
    finish();
    return;
  }
  std::optional<Message> first;
  if (options.check_first_message) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    std::optional<Rejection> rejection;
    Kind kind = Kind::kRejected;
    try {
      first = impl->Receive(std::max(left, std::chrono::milliseconds(0)));
      if (first->text) {
        rejection = Rejection{1002, "the first message must be a binary frame; got a text frame: " +
                                        first->payload.substr(0, 200)};
      } else {
        rejection = options.check_first_message(*first);
      }
    } catch (const TransportError& e) {
      if (e.kind() == TransportError::Kind::kTimeout) {
        kind = Kind::kTimeout;
        rejection = Rejection{1008, "no first message within " + ms};
      } else {
        // Beast has closed it already (1009 too large, 1002 bad framing) or
        // the peer went away.
        Event(Kind::kBadRequest, peer, std::string("first message: ") + e.what());
        finish();
        return;
      }
    } catch (const std::exception& e) {
      rejection = Rejection{1011, std::string("cannot check the first message: ") + e.what()};
    }
    if (rejection) {
      Event(kind, peer, rejection->detail.empty() ? rejection->reason : rejection->detail, 0,
            rejection->close_code);
      impl->Close(rejection->close_code, rejection->reason, std::chrono::milliseconds(1000));
      finish();
      return;
    }
  }
  impl->ws.read_message_max(options.connection.max_message_bytes);
  {
    std::lock_guard<std::mutex> lock(record->mutex);
    record->impl = nullptr;  // from here on no one else touches it
  }
  Deliver(std::move(impl), std::move(first));
  finish();
}

void WebSocketServer::Impl::Deliver(std::unique_ptr<WebSocket::Impl> impl,
                                    std::optional<Message> first) {
  const std::string peer = impl->peer;
  std::shared_ptr<SlotRecord> slot;
  std::size_t held = 0;
  {
    std::lock_guard<std::mutex> lock(handshake_mutex);
    if (stopping) {
      impl->Close(1000, "server shutting down", std::chrono::milliseconds(1000));
      return;
    }
  }
  {
    std::lock_guard<std::mutex> lock(table->mutex);
    // Owned slots first: someone will Accept there soon.
    for (const bool owned : {true, false}) {
      for (const auto& s : table->slots) {
        if (!slot && s->owned == owned && s->state == SlotRecord::State::kEmpty) slot = s;
      }
    }
    held = table->slots.size();
    if (slot) {
      // The WebSocket frees its slot when its socket closes.
      impl->on_socket_closed = [table = std::weak_ptr<SlotTable>(table), slot] {
        if (const std::shared_ptr<SlotTable> t = table.lock()) {
          std::lock_guard<std::mutex> hold(t->mutex);
          if (slot->state == SlotRecord::State::kHeld) slot->state = SlotRecord::State::kEmpty;
        }
      };
      AcceptedConnection c;
      c.socket = std::make_unique<WebSocket>(std::move(impl));
      c.first = std::move(first);
      slot->queued = std::move(c);
      slot->state = SlotRecord::State::kQueued;
    }
  }
  if (slot) {
    table->changed.notify_all();
    Event(Kind::kAccepted, peer, "handshake complete");
    return;
  }
  const std::string reason = "all " + std::to_string(held) + " policy connection" +
                             (held == 1 ? " is" : "s are") + " taken; try again later";
  Event(Kind::kFull, peer, reason, 0, 1013);
  impl->Close(1013, reason, std::chrono::milliseconds(1000));
}

void WebSocketServer::Impl::ReapHandshakes(bool all) {
  // Called with handshake_mutex held (all == false) or from the destructor.
  std::list<std::shared_ptr<Handshake>> finished;
  if (all) {
    std::lock_guard<std::mutex> lock(handshake_mutex);
    finished.swap(handshakes);
  } else {
    for (auto it = handshakes.begin(); it != handshakes.end();) {
      bool done = false;
      {
        std::lock_guard<std::mutex> hold((*it)->mutex);
        done = (*it)->done;
      }
      if (done) {
        finished.push_back(*it);
        it = handshakes.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (const auto& h : finished) {
    if (h->thread.joinable()) h->thread.join();
  }
}

// ---------------------------------------------------------------- WebSocketServer

bool IsLoopbackHost(const std::string& host) {
  net::io_context ioc;
  return ResolveListenAddress(ioc, host, 0).address().is_loopback();
}

WebSocketServer::WebSocketServer(const std::string& host, int port, ServerOptions options)
    : impl_(std::make_shared<Impl>(host, port, std::move(options))) {}

WebSocketServer::~WebSocketServer() = default;

int WebSocketServer::port() const { return impl_->bound_port; }

std::string WebSocketServer::address() const { return impl_->address; }

std::unique_ptr<ServerSlot> WebSocketServer::OpenSlot() {
  auto state = std::make_shared<ServerSlot::State>();
  state->table = impl_->table;
  {
    std::lock_guard<std::mutex> lock(impl_->table->mutex);
    for (const SlotRecord::State wanted : {SlotRecord::State::kQueued, SlotRecord::State::kEmpty}) {
      for (const auto& s : impl_->table->slots) {
        if (!state->record && !s->owned && s->state == wanted) state->record = s;
      }
    }
    if (!state->record) {
      state->record = std::make_shared<SlotRecord>();
      impl_->table->slots.push_back(state->record);
    }
    state->record->owned = true;
  }
  impl_->Start();
  return std::make_unique<ServerSlot>(std::move(state));
}

std::unique_ptr<WebSocket> WebSocketServer::Accept(std::chrono::milliseconds timeout) {
  std::optional<AcceptedConnection> c = OpenSlot()->Accept(timeout);
  return c ? std::move(c->socket) : nullptr;
}

// ---------------------------------------------------------------- ServerSlot

ServerSlot::ServerSlot(std::shared_ptr<State> state) : state_(std::move(state)) {}

ServerSlot::~ServerSlot() {
  std::lock_guard<std::mutex> lock(state_->table->mutex);
  state_->record->owned = false;
}

std::optional<AcceptedConnection> ServerSlot::Accept(std::chrono::milliseconds timeout) {
  SlotTable& table = *state_->table;
  SlotRecord& record = *state_->record;
  std::unique_lock<std::mutex> lock(table.mutex);
  table.changed.wait_for(
      lock, timeout, [&] { return table.closed || record.state == SlotRecord::State::kQueued; });
  if (record.state != SlotRecord::State::kQueued) return std::nullopt;
  std::optional<AcceptedConnection> c = std::move(record.queued);
  record.queued.reset();
  record.state = SlotRecord::State::kHeld;
  return c;
}

}  // namespace wiser::transport
