// libFuzzer target: what wiser serve reads from a client before it knows it:
// the HTTP upgrade request (our header limit, our request classification and
// bearer-token check), then the WebSocket handshake and the client's frames
// through Beast with our stream settings and the first-message limit. The
// input is the byte stream the client sends; the connection ends after it.
#include <cstddef>
#include <cstdint>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/beast/_experimental/test/stream.hpp>

#include "policies/transport/websocket_impl.h"

namespace {

namespace beast = wiser::transport::internal::beast;
namespace http = boost::beast::http;
namespace net = wiser::transport::internal::net;
namespace websocket = wiser::transport::internal::websocket;

constexpr std::size_t kHeaderLimit = 8 * 1024;  // ServerOptions defaults
constexpr std::size_t kFirstMessageLimit = 1 << 20;

void Run(net::io_context& ioc) {
  ioc.restart();
  ioc.run();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  net::io_context ioc;
  beast::test::stream client(ioc);
  client.append(beast::string_view(reinterpret_cast<const char*>(data), size));
  client.close_remote();  // end of input = the client closes

  beast::flat_buffer buffer;
  http::request_parser<http::empty_body> parser;
  wiser::transport::internal::LimitRequestParser(parser, kHeaderLimit);
  beast::error_code ec;
  http::async_read(client, buffer, parser, [&](beast::error_code e, std::size_t) { ec = e; });
  Run(ioc);
  if (ec) return 0;
  const wiser::transport::internal::RequestVerdict verdict =
      wiser::transport::internal::ClassifyRequest(parser.get(), "fuzz-token");
  // The same request without authentication takes the upgrade path too.
  const wiser::transport::internal::RequestVerdict open =
      wiser::transport::internal::ClassifyRequest(parser.get(), "");
  if (!verdict.upgrade && !open.upgrade) return 0;

  // The upgrade: the bytes after the request are what the client sent next.
  beast::test::stream socket(ioc);
  const auto rest = buffer.data();
  socket.append(beast::string_view(static_cast<const char*>(rest.data()), rest.size()));
  socket.close_remote();
  websocket::stream<beast::test::stream&> ws(socket);
  wiser::transport::ConnectionOptions options;
  options.max_message_bytes = kFirstMessageLimit;
  wiser::transport::internal::ConfigureStream(ws, options, beast::role_type::server);
  ws.async_accept(parser.get(), [&](beast::error_code e) { ec = e; });
  Run(ioc);
  if (ec) return 0;
  for (int i = 0; i < 64; ++i) {
    beast::flat_buffer message;
    ws.async_read(message, [&](beast::error_code e, std::size_t) { ec = e; });
    Run(ioc);
    if (ec) return 0;
    if (i == 0) ws.read_message_max(64 << 20);  // handed out: the full limit
  }
  return 0;
}
