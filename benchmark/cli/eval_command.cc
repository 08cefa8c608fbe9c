// `wiser eval`: a built-in policy, or a policy server wiser dials, into a run folder.
#include <cstdio>
#include <iostream>

#include "benchmark/cli/builtin_policy_flags.h"
#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/eval_flags.h"
#include "benchmark/cli/run_tables.h"
#include "benchmark/evaluation.h"
#include "common/interrupts.h"
#include "policies/socket_policy.h"

namespace wiser::benchmark {

int EvalCommand(const std::vector<std::string>& args) {
  // First, before any thread starts (common/interrupts.h).
  common::Interrupts interrupts("wiser eval");
  EvalFlags f;
  std::string policy;
  bool dry_run = false;
  FlagParser flags("eval",
                   "Evaluate a policy on the selected tasks (default: every task of both splits\n"
                   "once, the standard protocol), writing a run folder (run.json,\n"
                   "episodes.jsonl). --policy expert runs the built-in privileged expert;\n"
                   "--policy ws://HOST:PORT dials an openpi-style policy server\n"
                   "(docs/policies.md). Re-running the same command resumes the\n"
                   "run: episodes that ended in error run again (--retry-errors). Exit 0 if\n"
                   "every planned episode of the folder has a result and none is an error, 1\n"
                   "otherwise.");
  flags.AddString("policy", &policy, BuiltinPolicyHelp());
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
  const tasks::Catalog catalog = f.Finish(CommandLine("eval", args), !dry_run);
  EvaluationConfig& c = f.config;
  policies::PolicyFactory factory;
  if (policies::FindBuiltinPolicy(policy) != nullptr) {
    c.policy = policy;
    if (c.replan_steps > 0) builtin.options.mpc.replan_steps = c.replan_steps;
    builtin.options.physics_version = c.physics_version;
    builtin.options.robot = c.robot;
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
    throw UsageError("--policy '" + policy + "' is not valid; valid: " +
                     policies::BuiltinPolicyNames() + ", ws://HOST:PORT");
  }
  // A socket policy's label, when --label is not given, is the metadata's
  // `policy` (RunEvaluation sets it at the first connection).
  if (dry_run) {
    for (const EpisodeJob& job : PlanEpisodes(catalog, c)) {
      std::printf("%d %s episode %d\n", job.plan_index, job.task->id.ToString().c_str(),
                  job.episode);
    }
    return 0;
  }
  const EvaluationResult result = RunEvaluation(catalog, c, factory, &interrupts);
  PrintEvaluationSummary(c, result);
  return result.ExitCode();
}

}  // namespace wiser::benchmark
