#include "policies/transport/websocket.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "policies/transport/msgpack_value.h"

namespace wiser::transport {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using Kind = TransportError::Kind;
using Clock = std::chrono::steady_clock;

// Generous: calls return as soon as their operation completes.
constexpr milliseconds kLong{10000};

std::string Url(int port) { return "ws://127.0.0.1:" + std::to_string(port); }

double ElapsedMs(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The TransportError that `f` throws; fails the test if it throws nothing.
template <typename F>
TransportError Catch(F&& f) {
  try {
    f();
  } catch (const TransportError& e) {
    return e;
  }
  ADD_FAILURE() << "no TransportError thrown";
  return TransportError(Kind::kProtocol, "(none)");
}

// A plain TCP client for speaking HTTP or raw bytes to the server.
class RawClient {
 public:
  explicit RawClient(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool connected() const { return connected_; }
  void Send(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return;
      sent += static_cast<std::size_t>(n);
    }
  }
  // Reads until the peer closes, `until` appears, or the timeout passes.
  std::string Read(milliseconds timeout, const std::string& until = "") {
    std::string out;
    const Clock::time_point deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      if (!until.empty() && out.find(until) != std::string::npos) break;
      pollfd p{fd_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
      if (::poll(&p, 1, static_cast<int>(std::max<long>(1, left.count()))) <= 0) continue;
      char buffer[4096];
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n <= 0) break;
      out.append(buffer, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

std::string HttpGet(int port, const std::string& request_line) {
  RawClient client(port);
  EXPECT_TRUE(client.connected());
  client.Send(request_line + "\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  return client.Read(kLong);
}

// Performs a client handshake by hand, so that the test can then send raw frames.
std::unique_ptr<RawClient> RawWebSocketClient(int port) {
  auto client = std::make_unique<RawClient>(port);
  client->Send(
      "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  const std::string response = client->Read(kLong, "\r\n\r\n");
  EXPECT_THAT(response, StartsWith("HTTP/1.1 101"));
  return client;
}

// ------------------------------------------------------------------ ParseWsUrl

TEST(ParseWsUrlTest, ValidForms) {
  WsUrl u = ParseWsUrl("ws://localhost");
  EXPECT_EQ(u.host, "localhost");
  EXPECT_EQ(u.port, 8000);
  EXPECT_EQ(u.target, "/");
  u = ParseWsUrl("ws://127.0.0.1:9000/policy/v1?x=1#frag");
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 9000);
  EXPECT_EQ(u.target, "/policy/v1?x=1");
  u = ParseWsUrl("ws://[::1]:8001");
  EXPECT_EQ(u.host, "::1");
  EXPECT_EQ(u.port, 8001);
  u = ParseWsUrl("WS://Host:1/");
  EXPECT_EQ(u.host, "Host");
  EXPECT_EQ(u.port, 1);
  EXPECT_EQ(ParseWsUrl("ws://h?q").target, "/?q");
}

TEST(ParseWsUrlTest, TlsIsRejected) {
  try {
    ParseWsUrl("wss://policy.example.com");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "websocket URL 'wss://policy.example.com' uses wss:// (TLS), which is not "
                 "supported; use ws:// (valid form: ws://host[:port][/path])");
  }
}

TEST(ParseWsUrlTest, ErrorsNameTheUrlAndTheValidForm) {
  const std::pair<const char*, const char*> cases[] = {
      {"http://localhost:8000", "does not start with ws://"},
      {"localhost:8000", "does not start with ws://"},
      {"ws://", "has no host"},
      {"ws://:8000", "has no host"},
      {"ws://h:0", "has port '0' (valid: 1-65535)"},
      {"ws://h:65536", "has port '65536' (valid: 1-65535)"},
      {"ws://h:80x", "has port '80x' (valid: 1-65535)"},
      {"ws://h:", "has an empty port"},
      {"ws://::1:80", "has several ':'"},
      {"ws://[::1", "unterminated '['"},
      {"ws://user@h", "has user information"},
      {"ws://h /x", "contains a space"},
  };
  for (const auto& [url, problem] : cases) {
    try {
      ParseWsUrl(url);
      ADD_FAILURE() << url << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("websocket URL '") + url + "'"));
      EXPECT_THAT(e.what(), HasSubstr(problem)) << url;
      EXPECT_THAT(e.what(), HasSubstr("valid form: ws://host[:port][/path]")) << url;
    }
  }
}

// ------------------------------------------------------------------ exchange

TEST(WebSocketTest, ExchangesBinaryAndTextFrames) {
  WebSocketServer server("127.0.0.1", 0);
  ASSERT_GT(server.port(), 0);
  auto served = std::async(std::launch::async, [&server] {
    std::unique_ptr<WebSocket> ws = server.Accept(kLong);
    if (ws == nullptr) throw std::runtime_error("Accept timed out");
    ws->Send(Pack(Value::Map({})), /*text=*/false, kLong);  // openpi's metadata
    // Echo until the client closes.
    while (true) {
      Message m;
      try {
        m = ws->Receive(kLong);
      } catch (const TransportError& e) {
        if (e.kind() != Kind::kClosed) throw;
        return ws->peer();
      }
      ws->Send(m.payload, m.text, kLong);
    }
  });

  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(server.port()), kLong);
  EXPECT_EQ(client->peer(), "127.0.0.1:" + std::to_string(server.port()));
  Message metadata = client->Receive(kLong);
  EXPECT_FALSE(metadata.text);
  EXPECT_EQ(Unpack(metadata.payload), Value::Map({}));

  std::string all_bytes;
  for (int b = 0; b < 256; ++b) all_bytes.push_back(static_cast<char>(b));
  client->Send(all_bytes, /*text=*/false, kLong);
  Message echo = client->Receive(kLong);
  EXPECT_FALSE(echo.text);
  EXPECT_EQ(echo.payload, all_bytes);

  client->Send("Traceback (most recent call last): caf\xc3\xa9", /*text=*/true, kLong);
  echo = client->Receive(kLong);
  EXPECT_TRUE(echo.text);
  EXPECT_EQ(echo.payload, "Traceback (most recent call last): caf\xc3\xa9");

  client->Send("", false, kLong);
  EXPECT_EQ(client->Receive(kLong).payload, "");

  std::string big(3 << 20, '\0');  // 3 MiB, like a few camera images
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 31 % 251);
  client->Send(big, false, kLong);
  EXPECT_EQ(client->Receive(kLong).payload, big);

  client->Close();
  client->Close();  // idempotent
  EXPECT_EQ(Catch([&] { client->Send("x", false, kLong); }).kind(), Kind::kClosed);
  const std::string server_saw = served.get();  // "127.0.0.1:<client port>"
  ASSERT_THAT(server_saw, StartsWith("127.0.0.1:"));
  EXPECT_GT(std::stoi(server_saw.substr(10)), 0) << server_saw;
}

TEST(WebSocketTest, ConnectionsOutliveTheirServer) {
  auto server = std::make_unique<WebSocketServer>("127.0.0.1", 0);
  const int port = server->port();
  auto accepted = std::async(std::launch::async, [&] { return server->Accept(kLong); });
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(port), kLong);
  std::unique_ptr<WebSocket> served = accepted.get();
  ASSERT_NE(served, nullptr);
  server.reset();
  client->Send("ping", false, kLong);
  EXPECT_EQ(served->Receive(kLong).payload, "ping");
}

TEST(WebSocketTest, ReceiveTimesOutAndTheConnectionStaysUsable) {
  WebSocketServer server("127.0.0.1", 0);
  std::promise<void> send_now;
  auto served = std::async(std::launch::async, [&] {
    std::unique_ptr<WebSocket> ws = server.Accept(kLong);
    send_now.get_future().wait();
    ws->Send("late", false, kLong);
    ws->Receive(kLong);  // waits for the client's close
  });
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(server.port()), kLong);
  const Clock::time_point start = Clock::now();
  const TransportError e = Catch([&] { client->Receive(milliseconds(300)); });
  const double elapsed = ElapsedMs(start);
  EXPECT_EQ(e.kind(), Kind::kTimeout);
  EXPECT_THAT(e.what(), HasSubstr("no complete message within 300 ms"));
  EXPECT_GE(elapsed, 240.0);  // 80% of the timeout; no upper bound asserted

  send_now.set_value();
  EXPECT_EQ(client->Receive(kLong).payload, "late");
  client->Close();
  EXPECT_THROW(served.get(), TransportError);  // the server's Receive sees the close
}

TEST(WebSocketTest, CloseWhileAReadIsPendingSendsCodeAndReason) {
  WebSocketServer server("127.0.0.1", 0);
  auto served = std::async(std::launch::async, [&] {
    std::unique_ptr<WebSocket> ws = server.Accept(kLong);
    try {
      ws->Receive(kLong);
    } catch (const TransportError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  });
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(server.port()), kLong);
  EXPECT_EQ(Catch([&] { client->Receive(milliseconds(50)); }).kind(), Kind::kTimeout);
  client->Close(1001, "episode over", kLong);  // the timed-out read is still pending
  EXPECT_THAT(served.get(), HasSubstr("code 1001 (going away), reason 'episode over'"));
  const TransportError e = Catch([&] { client->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kClosed);
  EXPECT_THAT(e.what(), HasSubstr("was closed locally"));
}

TEST(WebSocketTest, DialResolvesHostNames) {
  WebSocketServer server("127.0.0.1", 0);
  auto accepted = std::async(std::launch::async, [&] { return server.Accept(kLong); });
  // "localhost" may resolve to ::1 first, which refuses: the next address is tried.
  std::unique_ptr<WebSocket> client =
      WebSocket::Dial("ws://localhost:" + std::to_string(server.port()) + "/", kLong);
  EXPECT_NE(accepted.get(), nullptr);
  EXPECT_EQ(client->peer(), "127.0.0.1:" + std::to_string(server.port()));
}

TEST(WebSocketTest, DialToAnUnknownHostIsAConnectError) {
  // .invalid never resolves (RFC 2606); without DNS the lookup fails as well.
  const TransportError e = Catch([] { WebSocket::Dial("ws://no-such-host.invalid:8000", kLong); });
  EXPECT_EQ(e.kind(), Kind::kConnect);
  EXPECT_THAT(e.what(), HasSubstr("cannot resolve host 'no-such-host.invalid'"));
}

TEST(WebSocketTest, MessageOverTheLimitIsTooLarge) {
  WebSocketServer server("127.0.0.1", 0);
  auto served = std::async(std::launch::async, [&] {
    std::unique_ptr<WebSocket> ws = server.Accept(kLong);
    ws->Send(std::string(1024, 'a'), false, kLong);
    ws->Send(std::string(1025, 'b'), false, kLong);
    try {
      ws->Receive(kLong);
    } catch (const TransportError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  });
  ConnectionOptions options;
  options.max_message_bytes = 1024;
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(server.port()), kLong, options);
  EXPECT_EQ(client->Receive(kLong).payload.size(), 1024u);
  const TransportError e = Catch([&] { client->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kTooLarge);
  EXPECT_THAT(e.what(), HasSubstr("exceeds max_message_bytes 1 KiB (1024 bytes)"));
  // The connection is unusable afterwards, and Beast told the server why (1009).
  const TransportError again = Catch([&] { client->Receive(kLong); });
  EXPECT_EQ(again.kind(), Kind::kClosed);
  EXPECT_THAT(again.what(), HasSubstr("unusable after an earlier error"));
  EXPECT_THAT(served.get(), HasSubstr("code 1009 (message too big)"));
}

TEST(WebSocketTest, PeerClosingMidReceiveIsClosedWithCodeAndReason) {
  WebSocketServer server("127.0.0.1", 0);
  auto served = std::async(std::launch::async, [&] {
    std::unique_ptr<WebSocket> ws = server.Accept(kLong);
    // openpi's error path: a text frame with the traceback, then close 1011.
    ws->Send("Traceback: boom", /*text=*/true, kLong);
    std::this_thread::sleep_for(milliseconds(200));  // let the client block in Receive
    ws->Close(1011, "internal error: boom", kLong);
  });
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(server.port()), kLong);
  const Message error = client->Receive(kLong);
  EXPECT_TRUE(error.text);
  EXPECT_EQ(error.payload, "Traceback: boom");
  const TransportError e = Catch([&] { client->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kClosed);
  EXPECT_THAT(e.what(), HasSubstr("peer closed the connection: code 1011 (internal error), reason "
                                  "'internal error: boom'"));
  served.get();
}

TEST(WebSocketTest, PeerVanishingWithoutCloseIsClosed) {
  WebSocketServer server("127.0.0.1", 0);
  auto served = std::async(std::launch::async, [&] {
    std::unique_ptr<WebSocket> ws = server.Accept(kLong);
    std::this_thread::sleep_for(milliseconds(100));
    ws.reset();  // no close frame: the TCP connection just ends
  });
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(server.port()), kLong);
  const TransportError e = Catch([&] { client->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kClosed);
  EXPECT_THAT(e.what(), HasSubstr("127.0.0.1:" + std::to_string(server.port())));
  served.get();
}

TEST(WebSocketTest, DialToAClosedPortIsRefused) {
  int port = 0;
  {
    WebSocketServer probe("127.0.0.1", 0);
    port = probe.port();
  }  // closed again: nothing listens there now
  const TransportError e = Catch([&] { WebSocket::Dial(Url(port), kLong); });
  EXPECT_EQ(e.kind(), Kind::kConnect);
  EXPECT_THAT(e.what(), HasSubstr("refused"));
  EXPECT_THAT(e.what(), HasSubstr(Url(port)));
}

TEST(WebSocketTest, DialTimesOutWhenNobodyAnswersTheHandshake) {
  // The kernel completes the TCP connect from the listen backlog, but no Accept
  // runs, so the upgrade request is never answered.
  WebSocketServer server("127.0.0.1", 0);
  const Clock::time_point start = Clock::now();
  const TransportError e = Catch([&] { WebSocket::Dial(Url(server.port()), milliseconds(300)); });
  EXPECT_EQ(e.kind(), Kind::kTimeout);
  EXPECT_THAT(e.what(), HasSubstr("no WebSocket handshake reply"));
  EXPECT_GE(ElapsedMs(start), 240.0);
}

TEST(WebSocketTest, DialReportsTheHttpStatusOfADeclinedUpgrade) {
  // A stand-in HTTP server that answers 404 to everything.
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(listener, 4), 0);
  socklen_t length = sizeof(address);
  ::getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length);
  const int port = ntohs(address.sin_port);
  auto served = std::async(std::launch::async, [listener] {
    pollfd p{listener, POLLIN, 0};
    if (::poll(&p, 1, 10000) <= 0) return;
    const int fd = ::accept(listener, nullptr, nullptr);
    char buffer[4096];
    std::string request;
    while (request.find("\r\n\r\n") == std::string::npos) {
      const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
      if (n <= 0) break;
      request.append(buffer, static_cast<std::size_t>(n));
    }
    const std::string response = "HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\n\r\n";
    ::send(fd, response.data(), response.size(), MSG_NOSIGNAL);
    ::shutdown(fd, SHUT_WR);
    while (::recv(fd, buffer, sizeof(buffer), 0) > 0) {
    }
    ::close(fd);
  });
  const TransportError e = Catch([&] { WebSocket::Dial(Url(port) + "/policy", kLong); });
  EXPECT_EQ(e.kind(), Kind::kHandshake);
  EXPECT_THAT(e.what(), HasSubstr("answered HTTP 404 Not Found instead of a WebSocket upgrade"));
  served.get();
  ::close(listener);
}

TEST(WebSocketTest, KindNames) {
  EXPECT_STREQ(TransportError::KindName(Kind::kConnect), "connect");
  EXPECT_STREQ(TransportError::KindName(Kind::kTooLarge), "too_large");
  EXPECT_EQ(TransportError(Kind::kTimeout, "m").kind(), Kind::kTimeout);
}

// ------------------------------------------------------------------ server

TEST(WebSocketServerTest, BindFailureNamesTheAddress) {
  WebSocketServer first("127.0.0.1", 0);
  const TransportError e = Catch([&] { WebSocketServer("127.0.0.1", first.port()); });
  EXPECT_EQ(e.kind(), Kind::kConnect);
  EXPECT_THAT(e.what(), HasSubstr("listen on 127.0.0.1:" + std::to_string(first.port())));
  EXPECT_THAT(e.what(), HasSubstr("bind failed"));
  EXPECT_EQ(Catch([&] { WebSocketServer("127.0.0.1", 70000); }).kind(), Kind::kConnect);
}

TEST(WebSocketServerTest, AcceptTimesOutWithoutClients) {
  WebSocketServer server("127.0.0.1", 0);
  const Clock::time_point start = Clock::now();
  EXPECT_EQ(server.Accept(milliseconds(300)), nullptr);
  EXPECT_GE(ElapsedMs(start), 240.0);
}

TEST(WebSocketServerTest, AnswersPlainHttpWhileWaiting) {
  WebSocketServer server("127.0.0.1", 0);
  const int port = server.port();
  auto accepted = std::async(std::launch::async, [&] { return server.Accept(kLong); });

  std::string reply = HttpGet(port, "GET /healthz HTTP/1.1");
  EXPECT_THAT(reply, StartsWith("HTTP/1.1 200 OK\r\n"));
  EXPECT_THAT(reply, HasSubstr("\r\n\r\nok"));
  EXPECT_THAT(HttpGet(port, "GET /health?probe=1 HTTP/1.1"), StartsWith("HTTP/1.1 200 OK\r\n"));
  reply = HttpGet(port, "HEAD /healthz HTTP/1.1");
  EXPECT_THAT(reply, StartsWith("HTTP/1.1 200 OK\r\n"));
  EXPECT_THAT(reply, ::testing::EndsWith("\r\n\r\n"));  // no body for HEAD
  EXPECT_THAT(HttpGet(port, "GET / HTTP/1.1"), StartsWith("HTTP/1.1 426 Upgrade Required\r\n"));
  EXPECT_THAT(HttpGet(port, "POST /infer HTTP/1.1"), StartsWith("HTTP/1.1 404 Not Found\r\n"));

  // Accept is still waiting for a WebSocket client.
  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(port), kLong);
  std::unique_ptr<WebSocket> served = accepted.get();
  ASSERT_NE(served, nullptr);
  served->Send("hello", false, kLong);
  EXPECT_EQ(client->Receive(kLong).payload, "hello");
}

TEST(WebSocketServerTest, GarbageAndHalfOpenClientsDoNotDisturbAccept) {
  WebSocketServer server("127.0.0.1", 0);
  const int port = server.port();
  auto accepted = std::async(std::launch::async, [&] { return server.Accept(kLong); });

  RawClient tls(port);  // a TLS ClientHello to a plain port
  tls.Send(std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11) +
           std::string(200, '\xab'));
  RawClient binary(port);
  std::string noise;
  for (int i = 0; i < 5000; ++i) noise.push_back(static_cast<char>(i * 131 % 256));
  binary.Send(noise);
  RawClient half_open(port);  // a request line, then silence
  half_open.Send("GET / HTTP/1.1\r\nHost: x\r\n");
  RawClient huge_header(port);
  huge_header.Send("GET / HTTP/1.1\r\nX-Big: " + std::string(64 * 1024, 'a') + "\r\n\r\n");
  RawClient bad_upgrade(port);  // an upgrade without a key
  bad_upgrade.Send(
      "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Version: 13\r\n\r\n");
  // The garbage senders are dropped (the peer sees the connection end).
  EXPECT_EQ(tls.Read(kLong).find("HTTP/1.1 101"), std::string::npos);
  EXPECT_EQ(binary.Read(kLong).find("HTTP/1.1 101"), std::string::npos);

  std::unique_ptr<WebSocket> client = WebSocket::Dial(Url(port), kLong);
  std::unique_ptr<WebSocket> served = accepted.get();
  ASSERT_NE(served, nullptr);
  client->Send("still fine", false, kLong);
  EXPECT_EQ(served->Receive(kLong).payload, "still fine");
}

TEST(WebSocketServerTest, OnlyGarbageMeansAcceptTimesOut) {
  WebSocketServer server("127.0.0.1", 0);
  RawClient garbage(server.port());
  garbage.Send("\x00\x01\x02 not http at all\r\n\r\n");
  RawClient silent(server.port());
  const Clock::time_point start = Clock::now();
  EXPECT_EQ(server.Accept(milliseconds(400)), nullptr);
  EXPECT_GE(ElapsedMs(start), 320.0);
}

TEST(WebSocketServerTest, BadFramesEndInAProtocolError) {
  WebSocketServer server("127.0.0.1", 0);
  auto accepted = std::async(std::launch::async, [&] { return server.Accept(kLong); });
  auto raw = RawWebSocketClient(server.port());
  std::unique_ptr<WebSocket> served = accepted.get();
  ASSERT_NE(served, nullptr);
  // FIN + reserved opcode 0xF, masked, empty payload.
  raw->Send(std::string("\x8f\x80\x00\x00\x00\x00", 6));
  const TransportError e = Catch([&] { served->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kProtocol);
  EXPECT_THAT(e.what(), HasSubstr("protocol error"));
}

TEST(WebSocketServerTest, OversizedFrameHeaderIsTooLarge) {
  ServerOptions options;
  options.connection.max_message_bytes = 1 << 20;
  WebSocketServer server("127.0.0.1", 0, options);
  auto accepted = std::async(std::launch::async, [&] { return server.Accept(kLong); });
  auto raw = RawWebSocketClient(server.port());
  std::unique_ptr<WebSocket> served = accepted.get();
  ASSERT_NE(served, nullptr);
  // A binary frame announcing 2^40 bytes (64-bit length), masked; no payload follows.
  raw->Send(std::string("\x82\xff\x00\x00\x01\x00\x00\x00\x00\x00\x01\x02\x03\x04", 14));
  const TransportError e = Catch([&] { served->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kTooLarge);
  EXPECT_THAT(e.what(), HasSubstr("1 MiB (1048576 bytes)"));
}

TEST(WebSocketServerTest, UnmaskedClientFrameIsAProtocolError) {
  WebSocketServer server("127.0.0.1", 0);
  auto accepted = std::async(std::launch::async, [&] { return server.Accept(kLong); });
  auto raw = RawWebSocketClient(server.port());
  std::unique_ptr<WebSocket> served = accepted.get();
  ASSERT_NE(served, nullptr);
  raw->Send(
      std::string("\x82\x03"
                  "abc",
                  5));  // clients must mask (RFC 6455 5.1)
  EXPECT_EQ(Catch([&] { served->Receive(kLong); }).kind(), Kind::kProtocol);
}

// ------------------------------------------------------------------ hostile clients

// Collects a server's events (thread-safe) and waits for them.
class EventLog {
 public:
  std::function<void(const ConnectionEvent&)> Sink() {
    return [this](const ConnectionEvent& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      events_.push_back(e);
      changed_.notify_all();
    };
  }
  // Waits until `n` events of `kind` arrived; returns the first of them.
  std::optional<ConnectionEvent> WaitFor(ConnectionEvent::Kind kind, std::size_t n = 1,
                                         milliseconds timeout = kLong) {
    std::unique_lock<std::mutex> lock(mutex_);
    std::optional<ConnectionEvent> first;
    changed_.wait_for(lock, timeout, [&] {
      std::size_t seen = 0;
      first.reset();
      for (const ConnectionEvent& e : events_) {
        if (e.kind != kind) continue;
        if (!first) first = e;
        ++seen;
      }
      return seen >= n;
    });
    std::size_t seen = 0;
    for (const ConnectionEvent& e : events_) seen += e.kind == kind;
    if (seen < n) return std::nullopt;
    return first;
  }
  std::size_t Count(ConnectionEvent::Kind kind) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t n = 0;
    for (const ConnectionEvent& e : events_) n += e.kind == kind;
    return n;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<ConnectionEvent> events_;
};

// A server that expects a first message (the dial-in handshake) and accepts
// any binary one except "refuse me".
ServerOptions DialInOptions(EventLog* log, milliseconds handshake_timeout = milliseconds(800)) {
  ServerOptions options;
  options.handshake_timeout = handshake_timeout;
  options.check_first_message = [](const Message& m) -> std::optional<Rejection> {
    if (m.payload == "refuse me") return Rejection{1008, "metadata refused"};
    return std::nullopt;
  };
  options.on_event = log->Sink();
  return options;
}

std::unique_ptr<WebSocket> DialAndGreet(int port, const std::string& first,
                                        const std::string& token = "") {
  ConnectionOptions options;
  options.bearer_token = token;
  std::unique_ptr<WebSocket> ws = WebSocket::Dial(Url(port), kLong, options);
  ws->Send(first, false, kLong);
  return ws;
}

TEST(TokensEqualTest, ComparesWholeTokens) {
  EXPECT_TRUE(TokensEqual("s3cret", "s3cret"));
  EXPECT_FALSE(TokensEqual("s3cre", "s3cret"));
  EXPECT_FALSE(TokensEqual("s3cretX", "s3cret"));
  EXPECT_FALSE(TokensEqual("S3cret", "s3cret"));
  EXPECT_FALSE(TokensEqual("", "s3cret"));
  EXPECT_TRUE(TokensEqual("", ""));
  EXPECT_FALSE(TokensEqual(std::string("s3cret\0", 7), "s3cret"));
}

TEST(HostileClientsTest, IdleClientsDoNotBlockAValidOne) {
  EventLog log;
  WebSocketServer server("127.0.0.1", 0, DialInOptions(&log, milliseconds(3000)));
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  RawClient silent_tcp(server.port());               // connects, sends nothing at all
  auto idle_ws = RawWebSocketClient(server.port());  // upgrades, never sends its first message
  const Clock::time_point start = Clock::now();
  std::unique_ptr<WebSocket> client = DialAndGreet(server.port(), "metadata");
  std::optional<AcceptedConnection> accepted = slot->Accept(kLong);
  ASSERT_TRUE(accepted.has_value());
  EXPECT_LT(ElapsedMs(start), 2500.0) << "the valid client waited for the idle ones";
  ASSERT_TRUE(accepted->first.has_value());
  EXPECT_EQ(accepted->first->payload, "metadata");
  accepted->socket->Send("observation", false, kLong);
  EXPECT_EQ(client->Receive(kLong).payload, "observation");
  // The idle ones run out of time on their own.
  const auto timeout = log.WaitFor(ConnectionEvent::Kind::kTimeout, 2);
  ASSERT_TRUE(timeout.has_value());
  EXPECT_EQ(log.Count(ConnectionEvent::Kind::kAccepted), 1u);
  // The idle WebSocket was told why: close 1008.
  const std::string closing = idle_ws->Read(kLong);
  EXPECT_THAT(closing, HasSubstr("no first message within 3000 ms"));
}

TEST(HostileClientsTest, GarbageFirstMessagesAreRefusedAndTheServerGoesOn) {
  EventLog log;
  WebSocketServer server("127.0.0.1", 0, DialInOptions(&log));
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  std::unique_ptr<WebSocket> refused = DialAndGreet(server.port(), "refuse me");
  TransportError e = Catch([&] { refused->Receive(kLong); });
  EXPECT_EQ(e.kind(), Kind::kClosed);
  EXPECT_THAT(e.what(), HasSubstr("code 1008 (policy violation), reason 'metadata refused'"));
  std::unique_ptr<WebSocket> text = WebSocket::Dial(Url(server.port()), kLong);
  text->Send("Traceback: no model", /*text=*/true, kLong);
  e = Catch([&] { text->Receive(kLong); });
  EXPECT_THAT(e.what(), HasSubstr("code 1002"));
  EXPECT_EQ(log.WaitFor(ConnectionEvent::Kind::kRejected, 2)->close_code, 1008);
  EXPECT_FALSE(slot->Accept(milliseconds(100)).has_value());

  std::unique_ptr<WebSocket> good = DialAndGreet(server.port(), "metadata");
  ASSERT_TRUE(slot->Accept(kLong).has_value());
}

TEST(HostileClientsTest, TokenIsCheckedBeforeTheUpgrade) {
  EventLog log;
  ServerOptions options = DialInOptions(&log);
  options.token = "s3cret-token";
  WebSocketServer server("127.0.0.1", 0, options);
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  for (const std::string& token : {std::string(), std::string("wrong"), std::string("s3cret")}) {
    ConnectionOptions dial;
    dial.bearer_token = token;
    const TransportError e = Catch([&] { WebSocket::Dial(Url(server.port()), kLong, dial); });
    EXPECT_EQ(e.kind(), Kind::kHandshake) << token;
    EXPECT_THAT(e.what(), HasSubstr("HTTP 401 Unauthorized")) << token;
  }
  // Other schemes and a raw request: 401 with WWW-Authenticate, no upgrade.
  RawClient basic(server.port());
  basic.Send(
      "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
      "Authorization: Basic czNjcmV0LXRva2Vu\r\n\r\n");
  const std::string answer = basic.Read(kLong);
  EXPECT_THAT(answer, StartsWith("HTTP/1.1 401 Unauthorized\r\n"));
  EXPECT_THAT(answer, HasSubstr("WWW-Authenticate: Bearer"));
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kUnauthorized, 4).has_value());
  EXPECT_EQ(log.WaitFor(ConnectionEvent::Kind::kUnauthorized)->http_status, 401);
  // Health checks need no token.
  EXPECT_THAT(HttpGet(server.port(), "GET /healthz HTTP/1.1"), StartsWith("HTTP/1.1 200 OK"));
  EXPECT_FALSE(slot->Accept(milliseconds(50)).has_value());

  std::unique_ptr<WebSocket> good = DialAndGreet(server.port(), "metadata", "s3cret-token");
  std::optional<AcceptedConnection> accepted = slot->Accept(kLong);
  ASSERT_TRUE(accepted.has_value());
  EXPECT_EQ(accepted->first->payload, "metadata");
}

TEST(HostileClientsTest, EventsNeverHoldTheToken) {
  EventLog log;
  std::vector<std::string> details;
  std::mutex mutex;
  ServerOptions options = DialInOptions(&log);
  options.token = "s3cret-token";
  options.on_event = [&](const ConnectionEvent& e) {
    std::lock_guard<std::mutex> lock(mutex);
    details.push_back(e.detail + " " + e.peer);
    log.Sink()(e);
  };
  WebSocketServer server("127.0.0.1", 0, options);
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  ConnectionOptions dial;
  dial.bearer_token = "s3cret-tokeX";
  Catch([&] { WebSocket::Dial(Url(server.port()), kLong, dial); });
  std::unique_ptr<WebSocket> good = DialAndGreet(server.port(), "metadata", "s3cret-token");
  ASSERT_TRUE(slot->Accept(kLong).has_value());
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kAccepted).has_value());
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GE(details.size(), 2u);
  for (const std::string& d : details) {
    EXPECT_THAT(d, ::testing::Not(HasSubstr("s3cret"))) << d;
  }
}

TEST(HostileClientsTest, LimitsHoldBeforeTheHandshakeEnds) {
  EventLog log;
  ServerOptions options = DialInOptions(&log);
  options.max_header_bytes = 2048;
  options.max_first_message_bytes = 4096;
  WebSocketServer server("127.0.0.1", 0, options);
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  RawClient big_header(server.port());
  big_header.Send("GET / HTTP/1.1\r\nX-Big: " + std::string(4096, 'a') + "\r\n\r\n");
  EXPECT_EQ(big_header.Read(kLong).find("HTTP/1.1 101"), std::string::npos);
  const auto header_event = log.WaitFor(ConnectionEvent::Kind::kBadRequest);
  ASSERT_TRUE(header_event.has_value());
  EXPECT_THAT(header_event->detail, HasSubstr("header over 2 KiB (2048 bytes)"));

  std::unique_ptr<WebSocket> big_first = DialAndGreet(server.port(), std::string(8192, 'm'));
  const TransportError e = Catch([&] { big_first->Receive(kLong); });
  EXPECT_THAT(e.what(), HasSubstr("code 1009"));
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kBadRequest, 2).has_value());
  EXPECT_FALSE(slot->Accept(milliseconds(50)).has_value());

  // Once handed out, the connection takes messages up to max_message_bytes.
  std::unique_ptr<WebSocket> good = DialAndGreet(server.port(), "metadata");
  std::optional<AcceptedConnection> accepted = slot->Accept(kLong);
  ASSERT_TRUE(accepted.has_value());
  const std::string large(2 << 20, 'x');
  good->Send(large, false, kLong);
  EXPECT_EQ(accepted->socket->Receive(kLong).payload.size(), large.size());
}

TEST(HostileClientsTest, AClientBeyondTheSlotsIsToldSo) {
  EventLog log;
  WebSocketServer server("127.0.0.1", 0, DialInOptions(&log));
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  std::unique_ptr<WebSocket> first = DialAndGreet(server.port(), "metadata");
  std::optional<AcceptedConnection> held = slot->Accept(kLong);
  ASSERT_TRUE(held.has_value());

  std::unique_ptr<WebSocket> second = DialAndGreet(server.port(), "metadata");
  const TransportError e = Catch([&] { second->Receive(kLong); });
  EXPECT_THAT(e.what(), HasSubstr("code 1013 (try again later), reason 'all 1 policy connection "
                                  "is taken; try again later'"));
  EXPECT_EQ(log.WaitFor(ConnectionEvent::Kind::kFull)->close_code, 1013);

  // A second slot takes the next one; closing the first frees its slot.
  std::unique_ptr<ServerSlot> slot2 = server.OpenSlot();
  std::unique_ptr<WebSocket> third = DialAndGreet(server.port(), "metadata");
  ASSERT_TRUE(slot2->Accept(kLong).has_value());
  held->socket->Close();
  std::unique_ptr<WebSocket> fourth = DialAndGreet(server.port(), "metadata");
  ASSERT_TRUE(slot->Accept(kLong).has_value());
}

TEST(HostileClientsTest, AReleasedSlotKeepsItsPlace) {
  // A consumer that gives its slot back (a worker starting over) leaves it in
  // the pool: a client arriving meanwhile waits there for the next consumer.
  EventLog log;
  WebSocketServer server("127.0.0.1", 0, DialInOptions(&log));
  server.OpenSlot().reset();
  std::unique_ptr<WebSocket> client = DialAndGreet(server.port(), "metadata");
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kAccepted).has_value());
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  std::optional<AcceptedConnection> accepted = slot->Accept(milliseconds(100));
  ASSERT_TRUE(accepted.has_value());
  EXPECT_EQ(accepted->first->payload, "metadata");
}

TEST(HostileClientsTest, ShutdownClosesWaitingConnectionsAndEndsSlots) {
  EventLog log;
  auto server = std::make_unique<WebSocketServer>("127.0.0.1", 0, DialInOptions(&log));
  std::unique_ptr<ServerSlot> slot = server->OpenSlot();
  auto idle = RawWebSocketClient(server->port());  // in its handshake
  std::unique_ptr<WebSocket> waiting = DialAndGreet(server->port(), "metadata");
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kAccepted).has_value());
  slot.reset();  // nobody accepts it; it waits in the pool
  std::unique_ptr<ServerSlot> other = server->OpenSlot();
  std::optional<AcceptedConnection> c = other->Accept(kLong);
  ASSERT_TRUE(c.has_value());
  std::unique_ptr<ServerSlot> third = server->OpenSlot();
  std::unique_ptr<WebSocket> late = DialAndGreet(server->port(), "metadata");
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kAccepted, 2).has_value());
  third.reset();
  const Clock::time_point start = Clock::now();
  server.reset();
  EXPECT_LT(ElapsedMs(start), 5000.0);
  const TransportError e = Catch([&] { late->Receive(kLong); });
  EXPECT_THAT(e.what(), HasSubstr("code 1000 (normal), reason 'server shutting down'"));
  EXPECT_FALSE(other->Accept(kLong).has_value());  // returns at once
  // The connection handed out stays open.
  waiting->Send("still here", false, kLong);
  EXPECT_EQ(c->socket->Receive(kLong).payload, "still here");
}

TEST(HostileClientsTest, TooManyHandshakesFromOneAddressAreRefused) {
  EventLog log;
  ServerOptions options = DialInOptions(&log, milliseconds(5000));
  options.max_handshakes_per_address = 3;
  WebSocketServer server("127.0.0.1", 0, options);
  std::unique_ptr<ServerSlot> slot = server.OpenSlot();
  std::vector<std::unique_ptr<RawClient>> idle;
  for (int i = 0; i < 3; ++i) idle.push_back(std::make_unique<RawClient>(server.port()));
  ASSERT_FALSE(log.WaitFor(ConnectionEvent::Kind::kTooMany, 1, milliseconds(200)).has_value());
  RawClient fourth(server.port());
  const auto refused = log.WaitFor(ConnectionEvent::Kind::kTooMany);
  ASSERT_TRUE(refused.has_value());
  EXPECT_THAT(refused->detail,
              HasSubstr("3 connections from 127.0.0.1 already in their handshake"));
  idle.clear();  // they close: places free again
  ASSERT_TRUE(log.WaitFor(ConnectionEvent::Kind::kBadRequest, 3).has_value());
  std::unique_ptr<WebSocket> good = DialAndGreet(server.port(), "metadata");
  ASSERT_TRUE(slot->Accept(kLong).has_value());
}

TEST(ConnectionEventTest, KindNames) {
  EXPECT_STREQ(ConnectionEvent::KindName(ConnectionEvent::Kind::kUnauthorized), "unauthorized");
  EXPECT_STREQ(ConnectionEvent::KindName(ConnectionEvent::Kind::kFull), "full");
  EXPECT_STREQ(ConnectionEvent::KindName(ConnectionEvent::Kind::kBadRequest), "bad_request");
}

}  // namespace
}  // namespace wiser::transport
