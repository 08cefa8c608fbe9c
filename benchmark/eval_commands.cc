// `wiser eval`, `wiser serve`, `wiser replay`, `wiser merge`.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "benchmark/builtin_policies.h"
#include "benchmark/cli_flags.h"
#include "benchmark/commands.h"
#include "benchmark/evaluation.h"
#include "benchmark/replay.h"
#include "benchmark/task_flags.h"
#include "policies/socket_policy.h"
#include "runs/json_fields.h"
#include "runs/run_folder.h"

namespace wiser::benchmark {
namespace {
namespace fs = std::filesystem;

// Flags shared by `eval` and `serve`.
struct EvalFlags {
  TaskFlags tasks;
  EvaluationConfig config;
  std::string shard;
  int seed = 0;

  void Register(FlagParser& flags) {
    tasks.Register(flags, "test");
    flags.AddString("run-dir", &config.run_dir,
                    "run folder to write (re-running the same command resumes it)");
    flags.AddString("label", &config.label, "name of the run in tables (default: the policy)");
    flags.AddInt("rounds", &config.rounds, "episodes per task", 1, 1000);
    flags.AddInt("seed", &seed, "run seed (episode seeds derive from it, the task and the round)",
                 0, 1 << 30);
    flags.AddInt("replan-steps", &config.replan_steps,
                 "actions executed per chunk before the next query (0: the policy's "
                 "replan_steps metadata, else 20)",
                 0, scenes::kEpisodeSteps);
    flags.AddInt("wrist-size", &config.wrist_size, "wrist camera width and height in pixels", 16,
                 1024);
    flags.AddString("shard", &shard,
                    "evaluate slice i/n of the plan (default: SLURM_ARRAY_TASK_ID / "
                    "SLURM_ARRAY_TASK_COUNT if set, else 0/1)");
    flags.AddInt("jobs", &config.jobs, "parallel workers (each with its own simulator and policy)",
                 1, 64);
    flags.AddDouble("step-timeout", &config.step_timeout_s, "seconds to wait for each policy reply",
                    0.05, 86400);
    flags.AddDouble("connect-timeout", &config.connect_timeout_s,
                    "seconds to keep retrying the connection (or waiting for a client)", 0.1,
                    86400);
    flags.AddInt("max-message-mb", &config.max_message_mb,
                 "largest WebSocket message accepted from the policy (MiB)", 1, 4096);
    flags.AddChoice("on-error", &config.on_error,
                    "after an episode ends in error: continue with the next, or stop the run",
                    {"continue", "stop"});
    flags.AddBool("videos", &config.videos, "write the main-camera MP4 of every episode");
    flags.AddBool("frames", &config.frames,
                  "write the first and last main-camera frame of every episode (JPEG)");
  }

  // Completes the config after parsing; returns the catalog.
  tasks::Catalog Finish(const std::vector<std::string>& command_line) {
    if (config.run_dir.empty()) throw UsageError("--run-dir is required");
    try {
      config.shard = shard.empty() ? ShardFromEnvironment() : ParseShard(shard);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--shard: ") + e.what());
    }
    config.seed = static_cast<std::uint64_t>(seed);
    config.selection = tasks.Selection();
    config.split_text = tasks.split;
    config.categories_text = tasks.categories;
    config.filter_text = tasks.filter;
    config.picture_cache = tasks.picture_cache;
    config.command_line = command_line;
    tasks::Catalog catalog = tasks.Load();
    try {
      tasks::SelectTasks(catalog, config.selection);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    return catalog;
  }

  policies::SocketOptions Socket() const {
    policies::SocketOptions o;
    o.step_timeout = std::chrono::milliseconds(static_cast<long long>(config.step_timeout_s * 1e3));
    o.connect_timeout =
        std::chrono::milliseconds(static_cast<long long>(config.connect_timeout_s * 1e3));
    o.max_message_bytes = static_cast<std::size_t>(config.max_message_mb) << 20;
    o.log = [](const std::string& line) { std::fprintf(stderr, "\neval: %s\n", line.c_str()); };
    return o;
  }
};

std::vector<std::string> CommandLine(const char* name, const std::vector<std::string>& args) {
  std::vector<std::string> line{"wiser", name};
  line.insert(line.end(), args.begin(), args.end());
  return line;
}

int ExitCode(const EvaluationResult& r) { return r.errors == 0 && !r.stopped ? 0 : 1; }

}  // namespace

int EvalCommand(const std::vector<std::string>& args) {
  EvalFlags f;
  std::string policy;
  bool dry_run = false;
  FlagParser flags("eval",
                   "Evaluate a policy on the selected tasks (default: every test task once),\n"
                   "writing a run folder (run.json, episodes.jsonl). --policy expert runs the\n"
                   "built-in privileged expert; --policy ws://HOST:PORT dials an openpi-style\n"
                   "policy server (docs/policies.md). Exit 0 if every episode ran without an\n"
                   "error outcome, 1 otherwise.");
  flags.AddString("policy", &policy,
                  "a built-in policy (expert, random-skill, instruction-recall, gwm-mpc, "
                  "mpc-no-gwm, gt-mpc), or ws://HOST:PORT of a policy server");
  flags.AddBool("dry-run", &dry_run, "list the planned episodes and exit");
  f.Register(flags);
  BuiltinPolicyFlags builtin;
  builtin.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (policy.empty()) {
    throw UsageError("--policy is required: a built-in policy or ws://HOST:PORT");
  }
  const tasks::Catalog catalog = f.Finish(CommandLine("eval", args));
  EvaluationConfig& c = f.config;
  policies::PolicyFactory factory;
  if (BuiltinPolicyFlags::IsBuiltin(policy)) {
    c.policy = policy;
    if (c.replan_steps > 0) builtin.mpc.replan_steps = c.replan_steps;
    factory = builtin.Factory(policy, catalog, c.picture_cache);
    if (c.label.empty()) c.label = builtin.DefaultLabel(policy);
  } else if (policy.rfind("ws://", 0) == 0 || policy.rfind("wss://", 0) == 0) {
    try {
      transport::ParseWsUrl(policy);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--policy: ") + e.what());
    }
    c.policy = "socket";
    c.endpoint = policy;
    const policies::SocketOptions options = f.Socket();
    factory = [policy, options] {
      return std::make_unique<policies::SocketPolicy>(policy, options);
    };
  } else {
    std::string valid;
    for (const auto& name : BuiltinPolicyFlags::Names()) valid += name + ", ";
    throw UsageError("--policy '" + policy + "' is not valid; valid: " + valid + "ws://HOST:PORT");
  }
  if (c.label.empty()) c.label = c.policy == "socket" ? "socket policy" : c.policy;
  if (dry_run) {
    for (const EpisodeJob& job : PlanEpisodes(catalog, c)) {
      std::printf("%d %s episode %d\n", job.plan_index, job.task->id.ToString().c_str(),
                  job.episode);
    }
    return 0;
  }
  return ExitCode(RunEvaluation(catalog, c, factory));
}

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
  transport::WebSocketServer server(host, port,
                                    transport::ConnectionOptions{options.max_message_bytes});
  std::fprintf(stderr, "wiser serve: listening on ws://%s:%d\n", host.c_str(), server.port());
  std::fflush(stderr);
  c.policy = "dial-in";
  c.endpoint = "ws://" + host + ":" + std::to_string(server.port());
  if (c.label.empty()) c.label = "dial-in policy";
  const policies::PolicyFactory factory = [&server, options] {
    return std::make_unique<policies::SocketPolicy>(&server, options);
  };
  return ExitCode(RunEvaluation(catalog, c, factory));
}

int ReplayCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  int jobs = 2;
  FlagParser flags("replay",
                   "Re-simulate every episode of a run folder from its recorded actions and\n"
                   "check the final metrics and state hash. Prints verified / mismatched\n"
                   "episodes, writes RUN/replay.json. Exit 0 if all verify, 1 otherwise.\n"
                   "usage: wiser replay RUN [flags]");
  flags.AddString("catalog", &tasks.catalog, "task catalog JSON (empty: the bundled one)");
  flags.AddString("assets", &tasks.assets, "original WISER asset pack instead of the catalog");
  flags.AddString("picture-cache", &tasks.picture_cache, "folder for generated pictures");
  flags.AddInt("jobs", &jobs, "parallel workers", 1, 64);
  std::vector<std::string> rest;
  const std::vector<std::string> positionals = SplitPositionals(args, &rest);
  if (positionals.size() > 1) throw UsageError("replay: give one run folder");
  const std::string run_dir = positionals.empty() ? "" : positionals[0];
  if (!flags.Parse(rest)) {
    std::cout << flags.Help();
    return 0;
  }
  if (run_dir.empty()) throw UsageError("replay: give the run folder: wiser replay RUN");
  const tasks::Catalog catalog = tasks.Load();
  const ReplayVerdict verdict = ReplayRun(catalog, run_dir, tasks.picture_cache, jobs);
  PrintReplayVerdict(verdict);
  return verdict.ok() ? 0 : 1;
}

int MergeCommand(const std::vector<std::string>& args) {
  std::string out;
  FlagParser flags("merge",
                   "Join shard run folders (wiser eval --shard i/n) into one run.\n"
                   "usage: wiser merge --out DIR SHARD_DIR...");
  flags.AddString("out", &out, "the merged run folder to create (must not exist)");
  std::vector<std::string> rest;
  const std::vector<std::string> shards = SplitPositionals(args, &rest);
  if (!flags.Parse(rest)) {
    std::cout << flags.Help();
    return 0;
  }
  if (out.empty()) throw UsageError("merge: --out DIR is required");
  if (shards.empty()) throw UsageError("merge: give the shard folders to join");
  if (fs::exists(out)) throw UsageError("merge: --out '" + out + "' exists; give a new folder");

  std::vector<runs::RunFolder> shard_runs;
  for (const auto& dir : shards) shard_runs.push_back(runs::ReadRunFolder(dir));
  const runs::RunFolder& first = shard_runs[0];
  const auto unsharded = [](runs::RunConfig config) {
    config.shard.clear();
    return config.ToJson();
  };
  std::map<int, std::string> seen;
  int count = -1;
  for (const runs::RunFolder& r : shard_runs) {
    const Shard shard = ParseShard(r.header.config.shard);
    const auto diffs =
        runs::JsonDifferences(unsharded(r.header.config), unsharded(first.header.config), "config");
    if (!diffs.empty()) {
      std::string text;
      for (const auto& d : diffs) text += "\n  " + d;
      throw std::runtime_error("merge: '" + r.dir + "' has a different config from '" + first.dir +
                               "':" + text);
    }
    if (count >= 0 && shard.count != count) {
      throw std::runtime_error("merge: '" + r.dir + "' is shard " + shard.ToString() + " but '" +
                               first.dir + "' is one of " + std::to_string(count));
    }
    count = shard.count;
    if (!seen.emplace(shard.index, r.dir).second) {
      throw std::runtime_error("merge: shard " + shard.ToString() + " given twice: '" +
                               seen[shard.index] + "' and '" + r.dir + "'");
    }
    const int planned = r.header.context.planned_episodes;
    if (planned >= 0 && static_cast<int>(r.records.size()) != planned) {
      throw std::runtime_error(
          "merge: shard '" + r.dir + "' is incomplete: " + std::to_string(r.records.size()) +
          " of " + std::to_string(planned) + " episodes; resume it (same command) first");
    }
  }
  std::string missing;
  for (int i = 0; i < count; ++i) {
    if (!seen.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  }
  if (!missing.empty()) {
    throw std::runtime_error("merge: shards " + missing + " of " + std::to_string(count) +
                             " are missing");
  }
  // Every record, earlier attempts included, in plan order.
  std::vector<runs::EpisodeRecord> finals, all;
  for (const runs::RunFolder& r : shard_runs) {
    finals.insert(finals.end(), r.records.begin(), r.records.end());
    all.insert(all.end(), r.records.begin(), r.records.end());
    all.insert(all.end(), r.earlier_attempts.begin(), r.earlier_attempts.end());
  }
  std::sort(all.begin(), all.end(), [](const runs::EpisodeRecord& a, const runs::EpisodeRecord& b) {
    return std::make_pair(a.plan_index, a.attempt) < std::make_pair(b.plan_index, b.attempt);
  });
  std::sort(finals.begin(), finals.end(),
            [](const auto& a, const auto& b) { return a.plan_index < b.plan_index; });
  runs::RunHeader header = first.header;
  header.config.shard = Shard{}.ToString();
  header.context.planned_episodes = static_cast<int>(finals.size());
  nlohmann::json from = nlohmann::json::array();
  for (const runs::RunFolder& r : shard_runs) {
    from.push_back(
        {{"dir", r.dir}, {"shard", r.header.config.shard}, {"context", r.header.context.ToJson()}});
  }
  header.context.merged_from = from;
  runs::WriteRunFolder(out, header, all);
  PrintRunSummary("wiser merge  " + std::to_string(shard_runs.size()) + " shards -> " + out,
                  finals);
  return 0;
}

}  // namespace wiser::benchmark
