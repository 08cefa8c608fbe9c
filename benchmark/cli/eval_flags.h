// The flags `wiser eval` and `wiser serve` share: which tasks, the run folder
// and its config, the workers and the socket timeouts.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/evaluation.h"
#include "policies/socket_policy.h"
#include "tasks/catalog.h"

namespace wiser::benchmark {

struct EvalFlags {
  TaskFlags tasks;
  EvaluationConfig config;
  std::string shard;
  int seed = 0;
  // The adapter flags; "" / unset: not given.
  std::string adapter, gripper;
  std::optional<int> image_size;

  void Register(FlagParser& flags);
  // Completes the config after parsing; returns the catalog. Throws
  // UsageError for a missing --run-dir (when `need_run_dir`: not for a dry
  // run), a bad shard or an unusable selection.
  tasks::Catalog Finish(const std::vector<std::string>& command_line, bool need_run_dir = true);
  // The socket options of --step-timeout, --connect-timeout and
  // --max-message-mb.
  policies::SocketOptions Socket() const;
};

// {"wiser", name, args...}: the command line recorded in the run's context.
std::vector<std::string> CommandLine(const char* name, const std::vector<std::string>& args);

}  // namespace wiser::benchmark
