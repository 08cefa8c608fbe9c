// Test helper: fake_scoring_server.py in a child process (fork + exec), on a
// port it picked itself, killed when the FakeServer goes out of scope.
#pragma once

#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <nlohmann/json.hpp>

#include "policies/scoring/http/http_client.h"

namespace wiser::policies::testing {

class FakeServer {
 public:
  // `arguments` go to fake_scoring_server.py (e.g. {"--fault", "bad-json"}).
  // Throws std::runtime_error if the server does not print its port within 30 s.
  explicit FakeServer(const std::vector<std::string>& arguments = {}) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("FakeServer: pipe failed");
    const std::string python = "/usr/bin/python3";
    const std::string script =
        std::string(WISER_SCORING_TEST_SOURCE_DIR) + "/fake_scoring_server.py";
    std::vector<std::string> args = {python, script};
    args.insert(args.end(), arguments.begin(), arguments.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("FakeServer: fork failed");
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
      ::execv(python.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    std::string line;
    pollfd poll_fd{fds[0], POLLIN, 0};
    while (line.find('\n') == std::string::npos && ::poll(&poll_fd, 1, 30000) > 0) {
      char buffer[64];
      const ssize_t got = ::read(fds[0], buffer, sizeof(buffer));
      if (got <= 0) break;
      line.append(buffer, static_cast<std::size_t>(got));
    }
    ::close(fds[0]);
    const std::size_t newline = line.find('\n');
    if (newline == std::string::npos || newline == 0) {
      Stop();
      throw std::runtime_error("FakeServer: fake_scoring_server.py printed no port (got '" + line +
                               "')");
    }
    port_ = std::stoi(line.substr(0, newline));
    url_ = "http://127.0.0.1:" + std::to_string(port_);
  }
  ~FakeServer() { Stop(); }
  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;

  const std::string& url() const { return url_; }
  int port() const { return port_; }

  // Every request the server received so far (GET /_requests), in arrival order.
  nlohmann::json Requests() const {
    HttpClient client(url_);
    const HttpResponse response = client.Get("/_requests");
    if (response.status != 200) throw std::runtime_error("FakeServer: /_requests failed");
    return nlohmann::json::parse(response.body);
  }
  // Only those for `path`.
  nlohmann::json Requests(const std::string& path) const {
    nlohmann::json out = nlohmann::json::array();
    for (const nlohmann::json& r : Requests()) {
      if (r["path"] == path) out.push_back(r);
    }
    return out;
  }

 private:
  void Stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }

  pid_t pid_ = -1;
  int port_ = 0;
  std::string url_;
};

// A loopback port nobody listens on (bound, then released).
inline int UnusedPort() {
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::acceptor acceptor(
      ioc, boost::asio::ip::tcp::endpoint(boost::asio::ip::address_v4::loopback(), 0));
  const int port = acceptor.local_endpoint().port();
  acceptor.close();
  return port;
}

}  // namespace wiser::policies::testing
