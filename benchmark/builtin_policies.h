// The built-in policies on the command line: their names, their flags
// (scoring backend and planner parameters, each with the paper's default)
// and a PolicyFactory for RunEvaluation.
//
//   expert              the privileged expert (policies/expert_policy.h)
//   random-skill        a random demonstrated motion, open loop (baselines.h)
//   instruction-recall  the motion of the most similar training instruction
//   gwm-mpc, mpc-no-gwm, gt-mpc   the planner (gwm_mpc_policy.h)
//
// Libraries: gwm-mpc, mpc-no-gwm and the baselines use the 12 clean TRAIN
// demonstrations of --library-category (default: the catalog's first
// category) for every task; gt-mpc uses the clean demonstrations of each
// evaluated category and split. Libraries are recorded on first use (about
// 5 s each) and shared by every worker of the factory.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "benchmark/cli_flags.h"
#include "policies/demo_library.h"
#include "policies/gwm_mpc_policy.h"
#include "policies/policy.h"
#include "tasks/catalog.h"

namespace wiser::benchmark {

struct BuiltinPolicyFlags {
  std::string backend = "oracle";  // oracle, uniform, embeddings, gwm-server
  std::string backend_url;         // HTTP backends; "" = the backend's default
  std::string backend_model;       // embeddings; "" = the backend's default
  std::string library_category;    // "" = the catalog's first category
  // k, max_distance, horizon, keyframes, temperature, render_clips from the
  // flags; replan_steps (not a flag here: `wiser eval` has --replan-steps) is
  // what the planner declares to the runner and records: set it to the
  // run's value when --replan-steps is given.
  policies::MpcOptions mpc;

  // --backend, --backend-url, --backend-model, --k, --max-distance,
  // --horizon, --keyframes, --temperature, --library-category, --render-clips.
  void Register(FlagParser& flags);
  // expert, random-skill, instruction-recall, gwm-mpc, mpc-no-gwm, gt-mpc.
  static std::vector<std::string> Names();
  static bool IsBuiltin(const std::string& name);

  // A factory of `name` policies over `catalog` (which must outlive every
  // policy it makes). Validates everything first: throws UsageError for an
  // unknown name or backend, an unknown --library-category (listing the
  // valid ones), invalid planner parameters, or an HTTP backend this build
  // lacks. Libraries are recorded lazily, by the first episode that needs
  // one.
  // `libraries`: share recorded libraries between factories (sweeps,
  // benches); null makes a cache for this factory alone. It must have been
  // made for the same catalog and picture cache.
  policies::PolicyFactory Factory(
      const std::string& name, const tasks::Catalog& catalog, const std::string& picture_cache,
      std::shared_ptr<policies::DemoLibraryCache> libraries = nullptr) const;

  // The run label: "GWM-MPC (oracle)", "GT-MPC (oracle, horizon 30)",
  // "random-skill", ...: the variant, the backend, and every planner
  // parameter that differs from the paper's default.
  std::string DefaultLabel(const std::string& name) const;
};

}  // namespace wiser::benchmark
