// The built-in policies on the command line: the flags of their options
// (scoring backend and planner parameters, each with the paper's default) over
// the registry of policies/builtin/builtin_registry.h, which gives the names, help
// texts, labels and checks.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "policies/builtin/builtin_registry.h"
#include "policies/policy.h"
#include "tasks/catalog.h"

namespace wiser::benchmark {

struct BuiltinPolicyFlags {
  // The options the flags set. mpc.replan_steps is not a flag here (`wiser
  // eval` has --replan-steps): set it to the run's value when it is given.
  policies::BuiltinOptions options;

  // --backend, --backend-url, --backend-model, --k, --max-distance,
  // --horizon, --keyframes, --temperature, --library-category, --render-clips.
  void Register(FlagParser& flags);

  // The registry's factory (policies::MakeBuiltinPolicy); its
  // std::invalid_argument becomes a UsageError.
  policies::PolicyFactory Factory(
      const std::string& name, const tasks::Catalog& catalog, const std::string& picture_cache,
      std::shared_ptr<policies::DemoLibraryCache> libraries = nullptr) const;
  // The run label (policies::BuiltinLabel).
  std::string DefaultLabel(const std::string& name) const;
};

// `--policy` help: "a built-in policy (expert: the privileged expert; ...), or
// ws://HOST:PORT of a policy server".
std::string BuiltinPolicyHelp();

// The built-in planners' names, for the --policy choice of wiser sweep and
// wiser bench gwm.
std::vector<std::string> PlannerNames();

}  // namespace wiser::benchmark
