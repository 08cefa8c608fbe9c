// libFuzzer target: the HTTP response parser of the scoring client
// (policies/scoring/http/http_answer_reader.h, what HttpClient runs on every
// answer), with a small body limit so that the limit paths are reached. The
// input is the byte stream the server sends; the connection ends after it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/beast/_experimental/test/stream.hpp>

#include "policies/scoring/http/http_answer_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace beast = boost::beast;
  namespace http = boost::beast::http;
  constexpr std::size_t kLimit = 4096;
  boost::asio::io_context ioc;
  beast::test::stream stream(ioc);
  stream.append(beast::string_view(reinterpret_cast<const char*>(data), size));
  stream.close_remote();
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  const beast::error_code ec =
      wiser::policies::internal::ReadAnswer(stream, buffer, parser, kLimit, [&] {
        ioc.restart();
        ioc.run();
      });
  if (ec) {
    (void)parser.got_some();
    return 0;
  }
  http::response<http::string_body> message = parser.release();
  if (message.body().size() > kLimit) std::abort();  // the limit held
  (void)message.result_int();
  (void)std::string(message[http::field::content_type]);
  (void)message.keep_alive();
  return 0;
}
