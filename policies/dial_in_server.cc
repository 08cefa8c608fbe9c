#include "policies/dial_in_server.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <stdexcept>

#include "policies/openpi_messages.h"
#include "policies/policy.h"

namespace wiser::policies {
namespace {

using transport::ConnectionEvent;

std::string UtcNowMillis() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const long millis = static_cast<long>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[40];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  std::snprintf(text + n, sizeof text - n, ".%03ldZ", millis);
  return text;
}

// Why `token` is unusable, or "" when it is fine.
std::string TokenProblem(const std::string& token) {
  if (token.empty()) return "is empty";
  for (const char c : token) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u >= 0x7f) {
      return "holds a character other than visible ASCII (byte " + std::to_string(u) +
             "); valid: letters, digits and punctuation, no spaces";
    }
  }
  return "";
}

std::string Dump(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

std::string OtherPolicyMessage(const std::string& metadata, const std::string& run_metadata) {
  return "metadata " + metadata +
         " differs from that of the policy this run evaluates: " + run_metadata +
         "; to evaluate this policy, start `wiser serve` again with a new --run-dir, or with "
         "--allow-policy-change to take it into this run (recorded in run.json)";
}

std::string ReadToken(const std::string& token_file) {
  if (!token_file.empty()) {
    std::ifstream in(token_file, std::ios::binary);
    if (!in) {
      throw std::invalid_argument("--token-file '" + token_file +
                                  "' cannot be read; valid: a file holding the token on its "
                                  "first line");
    }
    std::string line;
    std::getline(in, line);
    const std::size_t first = line.find_first_not_of(" \t\r\n");
    const std::size_t last = line.find_last_not_of(" \t\r\n");
    const std::string token =
        first == std::string::npos ? "" : line.substr(first, last - first + 1);
    if (const std::string problem = TokenProblem(token); !problem.empty()) {
      throw std::invalid_argument("--token-file '" + token_file +
                                  "': the token on its first line " + problem);
    }
    return token;
  }
  const char* env = std::getenv("WISER_TOKEN");
  if (env == nullptr) return "";
  if (const std::string problem = TokenProblem(env); !problem.empty()) {
    throw std::invalid_argument("WISER_TOKEN " + problem +
                                " (unset it, or set it to the token the policy sends)");
  }
  return env;
}

DialInServer::DialInServer(DialInOptions options)
    : options_(std::move(options)), run_metadata_(options_.run_metadata) {
  if (options_.token.empty() && !options_.allow_without_token &&
      !transport::IsLoopbackHost(options_.host)) {
    throw std::invalid_argument(
        "refusing to listen on " + options_.host +
        " without a token: anyone who can reach the port could send actions into this "
        "evaluation. Set WISER_TOKEN or pass --token-file FILE (the policy sends the same "
        "token: wiser_policy.dial_in(..., token=...) or WISER_TOKEN), listen on 127.0.0.1 "
        "only (--host 127.0.0.1), or pass --no-token to accept anyone");
  }
  if (!options_.connections_log.empty()) {
    log_ = std::fopen(options_.connections_log.c_str(), "a");
    if (log_ == nullptr) {
      throw std::runtime_error("serve: cannot open the connections log '" +
                               options_.connections_log + "' for appending");
    }
  }
  transport::ServerOptions server;
  server.connection.max_message_bytes = options_.max_message_bytes;
  server.token = options_.token;
  server.handshake_timeout = options_.handshake_timeout;
  server.check_first_message = [this](const transport::Message& first) {
    return CheckMetadata(first);
  };
  server.on_event = [this](const ConnectionEvent& event) { OnEvent(event); };
  try {
    server_ = std::make_unique<transport::WebSocketServer>(options_.host, options_.port, server);
  } catch (...) {
    if (log_ != nullptr) std::fclose(log_);
    throw;
  }
  Write({{"event", "listening"},
         {"address", server_->address()},
         {"auth", requires_token() ? "bearer token" : "none"}},
        "");
}

DialInServer::~DialInServer() {
  server_.reset();  // joins the transport's threads: no callback after this
  if (log_ != nullptr) std::fclose(log_);
}

int DialInServer::port() const { return server_->port(); }

std::string DialInServer::address() const { return server_->address(); }

std::unique_ptr<transport::ServerSlot> DialInServer::OpenSlot() { return server_->OpenSlot(); }

std::optional<transport::Rejection> DialInServer::CheckMetadata(const transport::Message& first) {
  PolicyInfo info;
  try {
    info = ParseMetadata(transport::Unpack(first.payload));
  } catch (const transport::DecodeError& e) {
    return transport::Rejection{1002, std::string("metadata is not msgpack: ") + e.what()};
  } catch (const PolicyError& e) {
    return transport::Rejection{1008, e.what()};
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (run_metadata_ && Dump(*run_metadata_) != Dump(info.metadata)) {
    return transport::Rejection{kCloseOtherPolicy, kOtherPolicyReason,
                                OtherPolicyMessage(Dump(info.metadata), Dump(*run_metadata_))};
  }
  return std::nullopt;
}

bool DialInServer::Adopt(const nlohmann::json& metadata, const std::string& peer) {
  std::string refused;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!run_metadata_) run_metadata_ = metadata;
    // Compared as canonical text: a NaN in the metadata equals itself there.
    if (Dump(*run_metadata_) == Dump(metadata)) {
      peak_ = std::max(peak_, ++live_);
      return true;
    }
    refused = OtherPolicyMessage(Dump(metadata), Dump(*run_metadata_));
    ++refusals_[std::string(kOtherPolicyReason) + " (close " + std::to_string(kCloseOtherPolicy) +
                ")"];
  }
  Log("rejected", peer, refused, kCloseOtherPolicy);
  return false;
}

void DialInServer::Release() {
  std::lock_guard<std::mutex> lock(mutex_);
  --live_;
}

std::string DialInServer::Refusals() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string text;
  for (const auto& [why, count] : refusals_) {
    text += (text.empty() ? "" : ", ") + std::to_string(count) + " for " + why;
  }
  return text;
}

bool DialInServer::PolicyWentAway() {
  std::lock_guard<std::mutex> lock(mutex_);
  return live_ < peak_;
}

void DialInServer::Log(const std::string& event, const std::string& peer, const std::string& detail,
                       int close_code) {
  nlohmann::json line = {{"event", event}, {"peer", peer}, {"detail", detail}};
  if (close_code != 0) line["close_code"] = close_code;
  std::string human = peer + " " + event;
  if (close_code != 0) human += " (close " + std::to_string(close_code) + ")";
  if (!detail.empty()) human += ": " + detail;
  Write(line, human);
}

void DialInServer::OnEvent(const ConnectionEvent& event) {
  const std::string kind = ConnectionEvent::KindName(event.kind);
  nlohmann::json line = {{"event", kind}, {"peer", event.peer}, {"detail", event.detail}};
  if (event.http_status != 0) line["http_status"] = event.http_status;
  if (event.close_code != 0) line["close_code"] = event.close_code;
  // On stderr: refusals only (a worker logs "connected" when it takes the
  // connection; health checks would drown the rest).
  std::string human;
  if (event.kind != ConnectionEvent::Kind::kHealth &&
      event.kind != ConnectionEvent::Kind::kAccepted) {
    std::string code;
    if (event.http_status != 0) code += "HTTP " + std::to_string(event.http_status);
    if (event.close_code != 0)
      code += (code.empty() ? "" : ", ") + ("close " + std::to_string(event.close_code));
    human =
        event.peer + " refused (" + kind + (code.empty() ? "" : ", " + code) + "): " + event.detail;
    std::lock_guard<std::mutex> lock(mutex_);
    ++refusals_[code.empty() ? kind : kind + " (" + code + ")"];
  }
  Write(line, human);
}

void DialInServer::Write(const nlohmann::json& fields, const std::string& human) {
  nlohmann::json line = fields;
  line["time"] = UtcNowMillis();
  std::lock_guard<std::mutex> lock(mutex_);
  if (log_ != nullptr) {
    const std::string text = Dump(line) + "\n";
    std::fwrite(text.data(), 1, text.size(), log_);
    std::fflush(log_);
  }
  if (!human.empty() && options_.log) options_.log(human);
}

}  // namespace wiser::policies
