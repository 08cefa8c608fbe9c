// libFuzzer target: what wiser eval reads from a policy server it dials: the
// HTTP answer to its upgrade request, then the server's frames (metadata and
// replies), through Beast with our stream settings. The input is the byte
// stream the server sends; the connection ends after it. Each "@ACCEPT@" in it
// becomes the Sec-WebSocket-Accept value that matches the random key of this
// handshake, so that the fuzzer gets past the upgrade to the frames.
#include <cstddef>
#include <cstdint>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/beast/_experimental/test/stream.hpp>
#include <boost/beast/websocket/detail/hybi13.hpp>

#include "policies/transport/websocket_impl.h"

namespace {

namespace beast = wiser::transport::internal::beast;
namespace http = boost::beast::http;
namespace net = wiser::transport::internal::net;
namespace websocket = wiser::transport::internal::websocket;

// The Sec-WebSocket-Accept answer to the request the client wrote.
std::string AcceptFor(const std::string& request) {
  http::request_parser<http::empty_body> parser;
  beast::error_code ec;
  parser.put(net::buffer(request), ec);
  if (ec || !parser.is_header_done()) return "";
  const auto key = parser.get()[http::field::sec_websocket_key];
  websocket::detail::sec_ws_accept_type accept;
  websocket::detail::make_sec_ws_accept(accept, key);
  return std::string(accept.data(), accept.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  net::io_context ioc;
  beast::test::stream client(ioc), server(ioc);
  client.connect(server);
  websocket::stream<beast::test::stream&> ws(client);
  wiser::transport::ConnectionOptions options;
  options.max_message_bytes = 1 << 20;
  options.bearer_token = "fuzz-token";
  wiser::transport::internal::ConfigureStream(ws, options, beast::role_type::client);
  beast::error_code ec;
  bool done = false;
  websocket::response_type response;
  ws.async_handshake(response, "127.0.0.1:8000", "/", [&](beast::error_code e) {
    ec = e;
    done = true;
  });
  ioc.poll();  // writes the request; the read of the answer waits for input
  std::string input(reinterpret_cast<const char*>(data), size);
  const std::string accept = AcceptFor(std::string(server.str()));
  for (std::size_t at = input.find("@ACCEPT@"); at != std::string::npos;
       at = input.find("@ACCEPT@", at + accept.size())) {
    input.replace(at, 8, accept);
  }
  client.append(input);
  server.close();  // end of input = the server closes
  ioc.restart();
  ioc.run();
  if (!done || ec) {
    (void)response.result_int();  // what Dial reports for a declined upgrade
    (void)response.reason();
    return 0;
  }
  for (int i = 0; i < 64; ++i) {
    beast::flat_buffer message;
    ws.async_read(message, [&](beast::error_code e, std::size_t) { ec = e; });
    ioc.restart();
    ioc.run();
    if (ec) {
      (void)ws.reason();  // the close code and reason Dial's caller sees
      return 0;
    }
  }
  return 0;
}
