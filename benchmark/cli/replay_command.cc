// `wiser replay`: re-simulate a run folder from its actions and verify it.
#include <cstdio>
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/replay.h"
#include "scenes/robot.h"

namespace wiser::benchmark {
namespace {

void PrintReplayVerdict(const ReplayVerdict& v) {
  std::printf(
      "wiser replay  %s: %d episodes, %d verified, %zu mismatched, %d unverifiable (%s, physics "
      "v%d) -> %s\n",
      v.run_dir.c_str(), v.episodes, v.verified, v.mismatches.size(), v.unverifiable,
      v.robot.c_str(), v.physics_version, v.ok() ? "VERIFIED" : "NOT VERIFIED");
  for (const auto& p : v.problems) std::printf("  problem: %s\n", p.c_str());
  for (const auto& m : v.mismatches) std::printf("  mismatch: %s\n", m.c_str());
}

}  // namespace

int ReplayCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  int jobs = 2;
  FlagParser flags("replay",
                   "Re-simulate every episode of a run folder from its recorded actions and\n"
                   "check the final metrics and state hash. Prints verified / mismatched\n"
                   "episodes, writes RUN/replay.json. Exit 0 if all verify, 1 otherwise.",
                   "RUN [flags]");
  flags.AddString("catalog", &tasks.catalog, "task catalog JSON (empty: the bundled one)");
  flags.AddString("assets", &tasks.assets, "original WISER asset pack instead of the catalog");
  flags.AddString("picture-cache", &tasks.picture_cache, "folder for generated pictures");
  flags.AddInt("jobs", &jobs, "parallel workers", 1, 64);
  std::string robot;
  flags.AddChoice("robot", &robot,
                  "the robot the run must be a log of (default: the run's own, config.robot)",
                  scenes::RobotNames());
  std::vector<std::string> positionals;
  if (!flags.ParseWithPositionals(args, &positionals)) return 0;
  if (positionals.size() != 1) throw UsageError("give one run folder: wiser replay RUN");
  const std::string& run_dir = positionals[0];
  const tasks::Catalog catalog = tasks.Load();
  // The command as given, so replay.json records every flag (--jobs too).
  std::vector<std::string> command{"wiser", "replay"};
  command.insert(command.end(), args.begin(), args.end());
  const ReplayVerdict verdict =
      ReplayRun(catalog, run_dir, tasks.picture_cache, jobs, command, robot);
  PrintReplayVerdict(verdict);
  return verdict.ok() ? 0 : 1;
}

}  // namespace wiser::benchmark
