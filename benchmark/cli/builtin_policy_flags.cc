#include "benchmark/cli/builtin_policy_flags.h"

#include <stdexcept>

namespace wiser::benchmark {

void BuiltinPolicyFlags::Register(FlagParser& flags) {
  std::vector<std::string> names;
  std::string help =
      "scoring backend of the planners (" + policies::BuiltinPolicyNames(true) + "): ";
  for (const auto& backend : policies::ScoringBackends()) {
    help += (names.empty() ? "" : ", ") + backend.help;
    names.push_back(backend.name);
  }
  policies::MpcOptions& mpc = options.mpc;
  flags.AddChoice("backend", &options.backend, help, names);
  flags.AddString("backend-url", &options.backend_url,
                  "base URL of the HTTP scoring backend (empty: the backend's default)");
  flags.AddString("backend-model", &options.backend_model,
                  "model name sent to the embeddings backend (empty: the backend's default)");
  flags.AddString("backend-weights", &options.backend_weights,
                  "TorchScript weights of the mini backend (empty: in the source tree, "
                  "mini/weights/wiser-mini.pt, made by mini/train.py; for gwm-mpc its world "
                  "model mini/weights/gwm/wiser-gwm.pt, made by mini/gwm.py; docs/scoring.md)");
  flags.AddInt("k", &mpc.k, "candidates per replan (library episodes)", 1, 1000);
  flags.AddDouble("max-distance", &mpc.max_distance,
                  "drop candidates farther than this (mean squared standard-scaled joint "
                  "difference); all k are kept if none remain",
                  0, 1e9);
  flags.AddInt("horizon", &mpc.horizon, "actions per candidate", 2, 1000);
  flags.AddInt("keyframes", &mpc.keyframes, "clip images per candidate (2..horizon)", 2, 1000);
  flags.AddDouble("temperature", &mpc.temperature, "softmax temperature over the candidates", 1e-6,
                  1e6);
  flags.AddString("library-category", &options.library_category,
                  "category whose 12 clean train demonstrations form the library of the planners "
                  "(but gt-mpc) and the baselines (empty: the catalog's first)");
  flags.AddBool("render-clips", &mpc.render_clips,
                "render the candidates' clips (false: keyframe joints only, for scorers that "
                "never look at images)");
}

policies::PolicyFactory BuiltinPolicyFlags::Factory(
    const std::string& name, const tasks::Catalog& catalog, const std::string& picture_cache,
    std::shared_ptr<policies::DemoLibraryCache> libraries) const {
  try {
    return policies::MakeBuiltinPolicy(name, options, catalog, picture_cache, libraries);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

std::string BuiltinPolicyFlags::DefaultLabel(const std::string& name) const {
  try {
    return policies::BuiltinLabel(name, options);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

std::string BuiltinPolicyHelp() {
  std::string help = "a built-in policy (";
  bool first = true;
  for (const auto& entry : policies::BuiltinPolicies()) {
    help += (first ? "" : "; ") + entry.name + ": " + entry.help;
    first = false;
  }
  return help + "), or ws://HOST:PORT of a policy server";
}

std::vector<std::string> PlannerNames() {
  std::vector<std::string> names;
  for (const auto& entry : policies::BuiltinPolicies()) {
    if (entry.planner) names.push_back(entry.name);
  }
  return names;
}

}  // namespace wiser::benchmark
