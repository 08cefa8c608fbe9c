// A small blocking HTTP/1.1 client for the scoring servers (Boost.Beast over
// plain TCP; no TLS).
//
// One HttpClient holds at most one connection to one server and reuses it
// across requests (keep-alive) until the server closes it or an error occurs.
// A request that finds its kept-alive connection closed by the server before
// any byte of the answer arrived is re-sent once on a fresh connection without
// counting as a retry (servers close idle connections at will).
//
// Timeouts and retries. Every attempt has its own deadline, `timeout`, covering
// connect, sending the request and reading the whole answer (except the host
// name lookup, which getaddrinfo does not let us interrupt). An attempt that
// cannot connect, runs past its deadline, loses its connection mid-answer or
// gets a 5xx status is retried up to `retries` times, waiting `initial_backoff`
// before the first retry and doubling up to `max_backoff`. Other statuses
// (2xx, 3xx, 4xx) are returned at once; when the retries are spent, a 5xx
// answer is returned too (the caller reports its status and body), while
// connect failures and timeouts throw HttpError. A malformed answer (not
// HTTP, or larger than max_response_bytes) throws at once.
//
// Threading: an HttpClient is not thread-safe (one request at a time); use one
// client per thread for concurrent requests. Each owns a private io_context, so
// different clients never share state.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace wiser::policies {

struct HttpClientOptions {
  // Deadline of one attempt (connect + send + read the whole answer).
  std::chrono::milliseconds timeout{120000};
  // Further attempts after the first (0 = no retry).
  int retries = 3;
  // Wait before the first retry; doubled before each later one, capped.
  std::chrono::milliseconds initial_backoff{500};
  std::chrono::milliseconds max_backoff{8000};
  // Larger answers are a protocol error.
  std::size_t max_response_bytes = std::size_t{64} << 20;
};

struct HttpResponse {
  int status = 0;
  std::string body;
  std::string content_type;  // "" if the server sent none
  int attempts = 0;          // attempts it took: 1 = the first succeeded
};

class HttpError : public std::runtime_error {
 public:
  enum class Kind {
    kConnect,   // lookup failed, refused, unreachable, or the connection broke
    kTimeout,   // an attempt ran past its deadline (the last one, after retries)
    kProtocol,  // the answer is not valid HTTP/1.1 or too large
  };
  HttpError(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

class HttpClient {
 public:
  // `base_url` is "http://HOST[:PORT][/PREFIX]" (port 80 by default); request
  // paths are appended to PREFIX. Connects lazily, on the first request.
  // Throws std::invalid_argument for another scheme, an empty host, a bad port
  // or negative option values.
  explicit HttpClient(const std::string& base_url, HttpClientOptions options = {});
  ~HttpClient();
  HttpClient(HttpClient&&) noexcept;
  HttpClient& operator=(HttpClient&&) noexcept;

  // `path` starts with '/'. Throw HttpError as described above.
  HttpResponse Get(const std::string& path);
  HttpResponse Post(const std::string& path, std::string body,
                    const std::string& content_type = "application/json");

  // The base URL without a trailing '/', e.g. "http://127.0.0.1:8000".
  const std::string& base_url() const;
  const HttpClientOptions& options() const;
  // TCP connections opened so far (1 after any number of requests when
  // keep-alive held).
  int connections_opened() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The first 500 bytes of an answer body, for error messages.
std::string BodySnippet(const std::string& body);

// nlohmann's parse error without its "[json.exception.parse_error.101] " tag.
std::string JsonErrorText(const nlohmann::json::exception& e);

}  // namespace wiser::policies
