// The registry of built-in policies and GWM-MPC scoring backends: one table
// each that drives their names, help texts, run labels and validation on the
// command line (`wiser eval --policy`, `--backend`, `wiser sweep`, `wiser
// bench gwm`). Adding a policy or a backend is one entry in
// builtin_registry.cc.
//
//   expert              the privileged expert (expert_policy.h)
//   random-skill        a random demonstrated motion, open loop (baselines.h)
//   instruction-recall  the motion of the most similar training instruction
//   gwm-mpc, mpc-no-gwm, gt-mpc   the planner (gwm_mpc_policy.h)
//
// Libraries: gwm-mpc, mpc-no-gwm and the baselines use the 12 clean TRAIN
// demonstrations of `library_category` (default: the catalog's first
// category) for every task; gt-mpc uses the clean demonstrations of each
// evaluated category and split. Libraries are recorded on first use (about
// 5 s each) and shared by every policy the factory makes.
//
// A policy's identity (what a resumed run must keep, runs/run_header.h) is
// what its Start() declares: name, parameters and the digests of any learned
// weights it loads (PolicyInfo::weights). The tables are constant; the
// functions are safe from any thread.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "policies/builtin/demo_library.h"
#include "policies/builtin/gwm_mpc_policy.h"
#include "policies/policy.h"
#include "policies/scoring/scoring_backend.h"
#include "tasks/catalog.h"

namespace wiser::policies {

// What the built-in policies read besides the catalog: the command line fills
// it from flags.
struct BuiltinOptions {
  std::string backend = "oracle";  // a ScoringBackends() name
  std::string backend_url;         // HTTP backends; "" = the backend's default
  std::string backend_model;       // embeddings; "" = the backend's default
  std::string backend_weights;     // mini: TorchScript file; "" = mini/weights/wiser-mini.pt
  std::string library_category;    // "" = the catalog's first category
  // The run's physics version (--physics-version): the libraries are recorded
  // with it.
  int physics_version = scenes::kLatestPhysicsVersion;
  // The run's robot (--robot): the libraries are demonstrated by it.
  std::string robot = "panda";
  // k, max_distance, horizon, keyframes, temperature, render_clips, and the
  // replan_steps the planner declares (the run's --replan-steps, if given).
  MpcOptions mpc;
};

struct ScoringBackendEntry {
  std::string name;  // --backend value
  std::string help;  // one clause for --help
  // A fresh backend (backends are single-threaded). Throws
  // std::invalid_argument for options it rejects; may throw PolicyError when
  // its server does not answer.
  std::function<std::unique_ptr<ScoringBackend>(const BuiltinOptions&)> make;
};
// In --help order; the first is the default.
const std::vector<ScoringBackendEntry>& ScoringBackends();

// Everything a policy entry needs to make its factory.
struct BuiltinContext {
  const BuiltinOptions& options;
  const tasks::Catalog& catalog;  // must outlive every policy the factory makes
  std::string picture_cache;
  std::shared_ptr<DemoLibraryCache> libraries;  // never null here
};

struct BuiltinPolicyEntry {
  std::string name;  // --policy value
  std::string help;  // one clause for --help
  // A planner: takes the scoring backend and planner parameters (wiser sweep
  // and wiser bench gwm run only planners).
  bool planner = false;
  // The run label, e.g. "GT-MPC (oracle, horizon 30)".
  std::function<std::string(const BuiltinOptions&)> label;
  // Validates the options and returns the factory. Throws
  // std::invalid_argument naming the option and what is valid.
  std::function<PolicyFactory(const BuiltinContext&)> make;
};
// In --help order.
const std::vector<BuiltinPolicyEntry>& BuiltinPolicies();

// The entry called `name`, or null.
const BuiltinPolicyEntry* FindBuiltinPolicy(const std::string& name);
// "expert, random-skill, ..." (only planners with `planners_only`).
std::string BuiltinPolicyNames(bool planners_only = false);
std::string ScoringBackendNames();

// The factory of policy `name` over `catalog` (which must outlive every policy
// it makes). Validates everything first: throws std::invalid_argument for an
// unknown name or backend, an unknown library category (listing the valid
// ones), invalid planner parameters, or a backend that rejects its options
// (an HTTP backend's URL, the mini backend's missing weights file).
// `libraries`: share recorded libraries between factories (sweeps, benches);
// null makes a cache for this factory alone. It must have been made for the
// same catalog and picture cache, and for options.physics_version (else
// std::invalid_argument).
PolicyFactory MakeBuiltinPolicy(const std::string& name, const BuiltinOptions& options,
                                const tasks::Catalog& catalog, const std::string& picture_cache,
                                std::shared_ptr<DemoLibraryCache> libraries = nullptr);

// The run label of policy `name` with `options`: the variant, the backend,
// and every planner parameter that differs from the paper's default. Throws
// std::invalid_argument for an unknown name.
std::string BuiltinLabel(const std::string& name, const BuiltinOptions& options);

}  // namespace wiser::policies
