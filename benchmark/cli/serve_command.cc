// `wiser serve`: listen for a policy that dials in, and evaluate it into a
// run folder.
#include <cstdio>
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/eval_flags.h"
#include "benchmark/evaluation.h"
#include "policies/socket_policy.h"

namespace wiser::benchmark {

int ServeCommand(const std::vector<std::string>& args) {
  EvalFlags f;
  int port = 8000;
  std::string host = "0.0.0.0";
  FlagParser flags("serve",
                   "Listen for a policy that dials in (a client on a cluster node that cannot\n"
                   "open a port) and evaluate it: the policy connects, sends its metadata map,\n"
                   "then answers observations as with `wiser eval --policy ws://...`.\n"
                   "Prints `wiser serve: listening on ws://HOST:PORT` on stderr.");
  flags.AddInt("port", &port, "TCP port (0: any free port)", 0, 65535);
  flags.AddString("host", &host, "address to listen on");
  f.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const tasks::Catalog catalog = f.Finish(CommandLine("serve", args));
  EvaluationConfig& c = f.config;
  if (c.jobs != 1) throw UsageError("--jobs: `wiser serve` takes one policy connection; use 1");
  const policies::SocketOptions options = f.Socket();
  transport::ServerOptions server_options;
  server_options.connection.max_message_bytes = options.max_message_bytes;
  transport::WebSocketServer server(host, port, server_options);
  std::fprintf(stderr, "wiser serve: listening on ws://%s:%d\n", host.c_str(), server.port());
  std::fflush(stderr);
  c.command = "serve";
  c.policy = "dial-in";
  c.endpoint = "ws://" + host + ":" + std::to_string(server.port());
  if (c.label.empty()) c.label = "dial-in policy";
  const policies::PolicyFactory factory = [&server, options] {
    return std::make_unique<policies::SocketPolicy>(&server, options);
  };
  return RunEvaluation(catalog, c, factory).ExitCode();
}

}  // namespace wiser::benchmark
