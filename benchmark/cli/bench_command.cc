// `wiser bench sim|demos|socket|gwm|env`: which benchmark to run.
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"

namespace wiser::benchmark {

int BenchCommand(const std::vector<std::string>& args) {
  if (!args.empty() && args[0] == "demos") {
    return BenchDemos(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (!args.empty() && args[0] == "gwm") {
    return BenchGwm(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (!args.empty() && args[0] == "socket") {
    return BenchSocket(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (!args.empty() && args[0] == "env") {
    return BenchEnv(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  if (!args.empty() && args[0] == "sim") {
    return BenchSim(std::vector<std::string>(args.begin() + 1, args.end()));
  }
  static const char* kUsage = "usage: wiser bench sim|demos|socket|gwm|env [flags]   (wiser bench sim --help)";
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << kUsage << "\n";
    return 0;
  }
  if (args.empty()) {
    throw UsageError(std::string("which benchmark? one of sim, demos, socket, gwm, env; ") + kUsage);
  }
  throw UsageError("unknown benchmark '" + args[0] + "'; valid: sim, demos, socket, gwm, env");
}

}  // namespace wiser::benchmark
