// Internal to HttpClient: how it reads one HTTP/1.1 answer, over any Beast
// stream, so that the fuzz target (tests/fuzz/http_response_fuzz.cc) parses
// bytes exactly as the client does. Not for other code.
#pragma once

#include <cstddef>

#include <boost/beast/core/error.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>

namespace wiser::policies::internal {

// Reads the header, then the body, into `parser`, refusing a body larger than
// `max_response_bytes` (also when a Content-Length announces it). `run` runs
// the stream's io_context until the operation just started has completed.
// Returns the error of the read (none on success). The header comes first on
// its own because Boost 1.74's parser loses the body_limit error of a
// Content-Length body when it parses eagerly, as http::async_read does, and
// the header and the body arrive together.
template <typename Stream, typename Run>
boost::beast::error_code ReadAnswer(
    Stream& stream, boost::beast::flat_buffer& buffer,
    boost::beast::http::response_parser<boost::beast::http::string_body>& parser,
    std::size_t max_response_bytes, Run&& run) {
  namespace http = boost::beast::http;
  parser.body_limit(max_response_bytes);
  boost::beast::error_code read_ec;
  http::async_read_header(stream, buffer, parser,
                          [&](boost::beast::error_code e, std::size_t) { read_ec = e; });
  run();
  if (!read_ec && parser.content_length() && *parser.content_length() > max_response_bytes) {
    read_ec = http::error::body_limit;
  }
  if (!read_ec && !parser.is_done()) {
    http::async_read(stream, buffer, parser,
                     [&](boost::beast::error_code e, std::size_t) { read_ec = e; });
    run();
  }
  return read_ec;
}

}  // namespace wiser::policies::internal
