// `wiser serve`: listen for policies that dial in, and evaluate them into a
// run folder.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/eval_flags.h"
#include "benchmark/cli/run_tables.h"
#include "benchmark/evaluation.h"
#include "common/interrupts.h"
#include "policies/dial_in_server.h"
#include "policies/socket_policy.h"
#include "runs/run_folder.h"

namespace wiser::benchmark {
namespace {

namespace fs = std::filesystem;

// The metadata of the dial-in policy a resumed run pinned, if the run folder
// holds one: connections with other metadata are then refused at the
// handshake instead of stopping the run (runs::PolicyIdentity). None for a new
// run, another kind of policy, or --allow-policy-change.
std::optional<nlohmann::json> PinnedMetadata(const EvaluationConfig& c) {
  if (c.allow_policy_change || !fs::exists(runs::HeaderPath(c.run_dir))) return std::nullopt;
  const runs::RunFolder run = runs::ReadRunFolder(c.run_dir);
  if (!run.header.identity || run.header.identity->kind != "dial-in") return std::nullopt;
  return run.header.identity->metadata;
}

// Removes the run folder `serve` created for a run that never started (the
// listener was refused: no token, a port in use), if it holds nothing but an
// empty connections log, so a refusal leaves no empty run behind.
void RemoveUnstartedRun(const std::string& run_dir, const std::string& connections_log) {
  std::error_code ec;
  if (fs::exists(connections_log, ec) && fs::file_size(connections_log, ec) == 0) {
    fs::remove(connections_log, ec);
  }
  if (fs::is_empty(run_dir, ec)) fs::remove(run_dir, ec);
}

}  // namespace

int ServeCommand(const std::vector<std::string>& args) {
  // First, before the listener's threads start (common/interrupts.h).
  common::Interrupts interrupts("wiser serve");
  EvalFlags f;
  // Long enough for a policy to load a large checkpoint before it dials in.
  f.config.connect_timeout_s = 1800;
  int port = 8000;
  std::string host = "0.0.0.0";
  std::string token_file;
  bool no_token = false;
  double handshake_timeout_s = 10;
  double reconnect_timeout_s = 0;
  FlagParser flags("serve",
                   "Listen for policies that dial in (clients on cluster nodes that cannot\n"
                   "open a port) and evaluate them: each connects with the token, sends its\n"
                   "metadata map, then answers observations as with `wiser eval --policy\n"
                   "ws://...`. --jobs N evaluates N connections in parallel. Connections that\n"
                   "fail the handshake are refused and logged (stderr, RUN/connections.jsonl),\n"
                   "never recorded as episodes. Prints `wiser serve: listening on\n"
                   "ws://HOST:PORT` on stderr.");
  flags.AddInt("port", &port, "TCP port (0: any free port)", 0, 65535);
  flags.AddString("host", &host,
                  "address to listen on; any but loopback needs a token (or --no-token)");
  flags.AddString("token-file", &token_file,
                  "file whose first line is the token clients must send (Authorization: Bearer); "
                  "default: the WISER_TOKEN environment variable");
  flags.AddBool("no-token", &no_token,
                "accept clients without a token, also on a non-loopback address");
  flags.AddDouble("handshake-timeout", &handshake_timeout_s,
                  "seconds a connection has from connecting to sending its metadata map", 0.1,
                  3600);
  flags.AddDouble("reconnect-timeout", &reconnect_timeout_s,
                  "seconds to wait for a policy that was evaluated and went away (its client "
                  "gave up, or restarts) to dial in again before the run ends in connect_failed "
                  "(running the same command resumes it); 0: the --handshake-timeout",
                  0, 86400);
  f.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (no_token && !token_file.empty()) {
    throw UsageError("--no-token and --token-file exclude each other; give one");
  }
  const tasks::Catalog catalog = f.Finish(CommandLine("serve", args));
  EvaluationConfig& c = f.config;
  policies::SocketOptions options = f.Socket();
  options.reconnect_timeout = std::chrono::milliseconds(static_cast<long long>(
      (reconnect_timeout_s > 0 ? reconnect_timeout_s : handshake_timeout_s) * 1e3));
  options.log = [](const std::string& line) {
    std::fprintf(stderr, "\nwiser serve: %s\n", line.c_str());
  };
  c.command = "serve";
  c.policy = "dial-in";
  policies::DialInOptions dial_in;
  dial_in.host = host;
  dial_in.port = port;
  try {
    dial_in.token = no_token ? "" : policies::ReadToken(token_file);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (no_token && std::getenv("WISER_TOKEN") != nullptr) {
    std::fprintf(stderr, "wiser serve: --no-token: WISER_TOKEN is set but not required\n");
  }
  dial_in.allow_without_token = no_token;
  dial_in.handshake_timeout =
      std::chrono::milliseconds(static_cast<long long>(handshake_timeout_s * 1e3));
  dial_in.max_message_bytes = options.max_message_bytes;
  dial_in.run_metadata = PinnedMetadata(c);
  const bool run_dir_existed = fs::exists(c.run_dir);
  fs::create_directories(c.run_dir);
  dial_in.connections_log = runs::ConnectionsPath(c.run_dir);
  dial_in.log = [](const std::string& line) {
    std::fprintf(stderr, "\nwiser serve: %s\n", line.c_str());
  };
  std::unique_ptr<policies::DialInServer> server;
  try {
    server = std::make_unique<policies::DialInServer>(dial_in);
  } catch (const std::invalid_argument& e) {
    if (!run_dir_existed) RemoveUnstartedRun(c.run_dir, dial_in.connections_log);
    throw UsageError(e.what());  // main prefixes "wiser serve: "
  } catch (...) {
    if (!run_dir_existed) RemoveUnstartedRun(c.run_dir, dial_in.connections_log);
    throw;
  }
  std::fprintf(stderr, "wiser serve: listening on ws://%s:%d\n", host.c_str(), server->port());
  std::fprintf(stderr, "wiser serve: %s; %d policy connection%s; connections log %s\n",
               server->requires_token()
                   ? (token_file.empty() ? "clients must send the token of WISER_TOKEN"
                                         : "clients must send the token of --token-file")
                   : "no token required",
               c.jobs, c.jobs == 1 ? "" : "s", dial_in.connections_log.c_str());
  std::fflush(stderr);
  c.endpoint = "ws://" + host + ":" + std::to_string(server->port());
  // Without --label the run is labelled by the metadata's `policy`
  // (RunEvaluation sets it at the first connection).
  // One SocketPolicy per worker, and a fresh one after a policy error (the
  // evaluation's rule): each holds one slot of the server while it lives.
  policies::DialInServer* listener = server.get();
  const policies::PolicyFactory factory = [listener, options] {
    return std::make_unique<policies::SocketPolicy>(listener, options);
  };
  const EvaluationResult result = RunEvaluation(catalog, c, factory, &interrupts);
  PrintEvaluationSummary(c, result);
  return result.ExitCode();
}

}  // namespace wiser::benchmark
