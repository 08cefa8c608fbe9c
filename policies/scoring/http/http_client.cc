#include "policies/scoring/http/http_client.h"

#include <algorithm>
#include <cctype>
#include <thread>
#include <utility>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "policies/scoring/http/http_answer_reader.h"

namespace wiser::policies {
namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = boost::beast::http;
using tcp = boost::asio::ip::tcp;
using Clock = std::chrono::steady_clock;

struct Url {
  std::string base;       // normalised, no trailing '/'
  std::string authority;  // HOST[:PORT] as given (the Host header)
  std::string host;
  std::string port;
  std::string prefix;  // "" or "/something", no trailing '/'
};

Url ParseUrl(const std::string& url) {
  const std::string scheme = "http://";
  if (url.rfind(scheme, 0) != 0) {
    throw std::invalid_argument("http client: URL '" + url +
                                "' must start with http:// (https is not supported)");
  }
  const std::string rest = url.substr(scheme.size());
  const std::size_t slash = rest.find('/');
  Url parsed;
  parsed.authority = rest.substr(0, slash);
  parsed.prefix = slash == std::string::npos ? "" : rest.substr(slash);
  while (!parsed.prefix.empty() && parsed.prefix.back() == '/') parsed.prefix.pop_back();
  std::string port = "80";
  if (!parsed.authority.empty() && parsed.authority.front() == '[') {  // [IPv6]:port
    const std::size_t close = parsed.authority.find(']');
    if (close == std::string::npos) {
      throw std::invalid_argument("http client: URL '" + url + "' has an unclosed '['");
    }
    parsed.host = parsed.authority.substr(1, close - 1);
    if (close + 1 < parsed.authority.size()) {
      if (parsed.authority[close + 1] != ':') {
        throw std::invalid_argument("http client: URL '" + url + "' has junk after ']'");
      }
      port = parsed.authority.substr(close + 2);
    }
  } else {
    const std::size_t colon = parsed.authority.rfind(':');
    parsed.host = parsed.authority.substr(0, colon);
    if (colon != std::string::npos) port = parsed.authority.substr(colon + 1);
  }
  if (parsed.host.empty()) {
    throw std::invalid_argument("http client: URL '" + url + "' has no host");
  }
  const bool digits =
      !port.empty() && port.size() <= 5 &&
      std::all_of(port.begin(), port.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  if (!digits || std::stoi(port) < 1 || std::stoi(port) > 65535) {
    throw std::invalid_argument("http client: URL '" + url + "' has port '" + port +
                                "'; valid: 1..65535");
  }
  parsed.port = port;
  parsed.base = scheme + parsed.authority + parsed.prefix;
  return parsed;
}

// How one attempt ended.
enum class Outcome {
  kOk,        // an answer arrived (any status)
  kConnect,   // lookup or connect failed
  kTimeout,   // the attempt's deadline passed
  kBroken,    // the connection broke while sending or reading
  kStale,     // a reused connection was closed before any byte of the answer
  kProtocol,  // the answer is not valid HTTP or too large
};

struct Attempt {
  Outcome outcome = Outcome::kOk;
  std::string detail;
  HttpResponse response;
};

// Errors that mean the connection went away rather than a malformed answer.
bool IsConnectionLoss(const beast::error_code& ec) {
  return ec == http::error::end_of_stream || ec == http::error::partial_message ||
         ec == net::error::eof || ec == net::error::connection_reset ||
         ec == net::error::connection_aborted || ec == net::error::broken_pipe ||
         ec == net::error::not_connected;
}

std::string Plural(int n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

}  // namespace

struct HttpClient::Impl {
  Url url;
  HttpClientOptions options;
  net::io_context ioc;
  // The open connection, or null. Beast's tcp_stream enforces our deadlines:
  // when one passes it closes the socket and the operation completes with
  // beast::error::timeout.
  std::unique_ptr<beast::tcp_stream> stream;
  beast::flat_buffer buffer;
  int connections_opened = 0;

  void Close() {
    if (stream != nullptr) {
      beast::error_code ignored;
      stream->socket().shutdown(tcp::socket::shutdown_both, ignored);
      stream->close();
      stream.reset();
    }
    buffer.clear();
  }

  // Runs the io_context until the operation just started has completed (its
  // handler ran); the tcp_stream's own timer bounds how long that takes.
  void RunUntilIdle() {
    ioc.restart();
    ioc.run();
  }

  std::string TimeoutDetail() const {
    return "no complete answer within " + std::to_string(options.timeout.count()) + " ms";
  }

  Attempt Once(const http::request<http::string_body>& request) {
    const Clock::time_point deadline = Clock::now() + options.timeout;
    const bool reused = stream != nullptr;
    if (!reused) {
      tcp::resolver resolver(ioc);
      beast::error_code ec;
      const tcp::resolver::results_type endpoints = resolver.resolve(url.host, url.port, ec);
      if (ec) {
        return {Outcome::kConnect, "cannot resolve host '" + url.host + "': " + ec.message(), {}};
      }
      stream = std::make_unique<beast::tcp_stream>(ioc);
      ++connections_opened;
      stream->expires_at(deadline);
      beast::error_code connect_ec;
      stream->async_connect(endpoints,
                            [&](beast::error_code e, const tcp::endpoint&) { connect_ec = e; });
      RunUntilIdle();
      if (connect_ec) {
        Close();
        if (connect_ec == beast::error::timeout) {
          return {Outcome::kTimeout,
                  "no connection within " + std::to_string(options.timeout.count()) + " ms",
                  {}};
        }
        return {Outcome::kConnect, "connect: " + connect_ec.message(), {}};
      }
      beast::error_code ignored;
      stream->socket().set_option(tcp::no_delay(true), ignored);
    }

    stream->expires_at(deadline);
    beast::error_code write_ec;
    http::async_write(*stream, request, [&](beast::error_code e, std::size_t) { write_ec = e; });
    RunUntilIdle();
    if (write_ec) {
      Close();
      if (write_ec == beast::error::timeout) return {Outcome::kTimeout, TimeoutDetail(), {}};
      if (reused) return {Outcome::kStale, "send: " + write_ec.message(), {}};
      return {Outcome::kBroken, "send: " + write_ec.message(), {}};
    }

    http::response_parser<http::string_body> parser;
    stream->expires_at(deadline);
    const beast::error_code read_ec = internal::ReadAnswer(
        *stream, buffer, parser, options.max_response_bytes, [this] { RunUntilIdle(); });
    if (read_ec) {
      const bool got_some = parser.got_some();
      Close();
      if (read_ec == beast::error::timeout) return {Outcome::kTimeout, TimeoutDetail(), {}};
      if (read_ec == http::error::body_limit) {
        return {Outcome::kProtocol,
                "answer larger than " + std::to_string(options.max_response_bytes) + " bytes",
                {}};
      }
      if (IsConnectionLoss(read_ec)) {
        if (reused && !got_some) return {Outcome::kStale, "read: " + read_ec.message(), {}};
        return {
            Outcome::kBroken, "connection lost while reading the answer: " + read_ec.message(), {}};
      }
      return {Outcome::kProtocol, "malformed HTTP answer: " + read_ec.message(), {}};
    }
    http::response<http::string_body> message = parser.release();
    Attempt done;
    done.response.status = static_cast<int>(message.result_int());
    done.response.body = std::move(message.body());
    done.response.content_type = std::string(message[http::field::content_type]);
    if (!message.keep_alive()) Close();
    return done;
  }

  HttpResponse Send(const http::request<http::string_body>& request) {
    const std::string what = std::string(request.method_string()) + " " + url.base +
                             std::string(request.target()).substr(url.prefix.size());
    std::chrono::milliseconds backoff = options.initial_backoff;
    bool stale_resent = false;
    for (int attempt = 1;;) {
      Attempt result = Once(request);
      if (result.outcome == Outcome::kStale) {
        if (!stale_resent) {  // the server closed an idle connection: not a failure
          stale_resent = true;
          continue;
        }
        result.outcome = Outcome::kBroken;
      }
      if (result.outcome == Outcome::kOk && result.response.status < 500) {
        result.response.attempts = attempt;
        return std::move(result.response);
      }
      if (result.outcome == Outcome::kProtocol) {
        throw HttpError(HttpError::Kind::kProtocol, what + ": " + result.detail);
      }
      if (attempt > options.retries) {
        if (result.outcome == Outcome::kOk) {  // a 5xx answer: the caller reports it
          result.response.attempts = attempt;
          return std::move(result.response);
        }
        throw HttpError(result.outcome == Outcome::kTimeout ? HttpError::Kind::kTimeout
                                                            : HttpError::Kind::kConnect,
                        what + ": " + result.detail + " (" + Plural(attempt, "attempt") + ")");
      }
      std::this_thread::sleep_for(backoff);
      backoff = std::min(backoff * 2, options.max_backoff);
      ++attempt;
    }
  }

  http::request<http::string_body> MakeRequest(http::verb verb, const std::string& path) const {
    if (path.empty() || path.front() != '/') {
      throw std::invalid_argument("http client: request path '" + path + "' must start with '/'");
    }
    http::request<http::string_body> request{verb, url.prefix + path, 11};
    request.set(http::field::host, url.authority);
    request.set(http::field::user_agent, "wiser");
    request.set(http::field::accept, "application/json");
    request.keep_alive(true);
    return request;
  }
};

HttpClient::HttpClient(const std::string& base_url, HttpClientOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (options.timeout.count() <= 0) {
    throw std::invalid_argument("http client: timeout " + std::to_string(options.timeout.count()) +
                                " ms; valid: > 0");
  }
  if (options.retries < 0) {
    throw std::invalid_argument("http client: retries " + std::to_string(options.retries) +
                                "; valid: >= 0");
  }
  if (options.initial_backoff.count() < 0 || options.max_backoff.count() < 0) {
    throw std::invalid_argument("http client: backoff must be >= 0 ms");
  }
  impl_->url = ParseUrl(base_url);
  impl_->options = options;
}

HttpClient::~HttpClient() {
  if (impl_ != nullptr) impl_->Close();
}
HttpClient::HttpClient(HttpClient&&) noexcept = default;
HttpClient& HttpClient::operator=(HttpClient&&) noexcept = default;

HttpResponse HttpClient::Get(const std::string& path) {
  return impl_->Send(impl_->MakeRequest(http::verb::get, path));
}

HttpResponse HttpClient::Post(const std::string& path, std::string body,
                              const std::string& content_type) {
  http::request<http::string_body> request = impl_->MakeRequest(http::verb::post, path);
  request.set(http::field::content_type, content_type);
  request.body() = std::move(body);
  request.prepare_payload();
  return impl_->Send(request);
}

const std::string& HttpClient::base_url() const { return impl_->url.base; }
const HttpClientOptions& HttpClient::options() const { return impl_->options; }
int HttpClient::connections_opened() const { return impl_->connections_opened; }

std::string BodySnippet(const std::string& body) {
  constexpr std::size_t kBodySnippetBytes = 500;
  if (body.size() <= kBodySnippetBytes) return body;
  return body.substr(0, kBodySnippetBytes) + "... (" + std::to_string(body.size()) +
         " bytes in all)";
}

std::string JsonErrorText(const nlohmann::json::exception& e) {
  const std::string what = e.what();
  const std::size_t tag_end = what.find("] ");
  return tag_end == std::string::npos ? what : what.substr(tag_end + 2);
}

}  // namespace wiser::policies
