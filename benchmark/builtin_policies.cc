#include "benchmark/builtin_policies.h"

#include <algorithm>
#include <cstdio>
#include <memory>

#include "common/text.h"
#include "policies/baselines.h"
#include "policies/demo_library.h"
#include "policies/expert_policy.h"
#include "policies/scoring/embeddings_backend.h"
#include "policies/scoring/gwm_server_backend.h"
#include "policies/scoring/offline_backends.h"

namespace wiser::benchmark {
namespace {

const std::vector<std::string> kBackends = {"oracle", "uniform", "embeddings", "gwm-server"};

struct BackendSpec {
  std::string name, url, model;
};

// A fresh backend per policy (backends are single-threaded). Throws
// std::invalid_argument for options the backend rejects; gwm-server throws
// PolicyError when its server does not answer GET /health.
std::unique_ptr<policies::ScoringBackend> MakeBackend(const BackendSpec& spec) {
  if (spec.name == "oracle") return std::make_unique<policies::OracleBackend>();
  if (spec.name == "uniform") return std::make_unique<policies::UniformBackend>();
  if (spec.name == "embeddings") {
    policies::EmbeddingsOptions o;
    if (!spec.url.empty()) o.endpoint = spec.url;
    if (!spec.model.empty()) o.model = spec.model;
    return std::make_unique<policies::EmbeddingsBackend>(o);
  }
  if (spec.name == "gwm-server") {
    policies::GwmServerOptions o;
    if (!spec.url.empty()) o.endpoint = spec.url;
    return std::make_unique<policies::GwmServerBackend>(o);
  }
  throw UsageError("--backend '" + spec.name +
                   "' is invalid; valid: oracle, uniform, embeddings, gwm-server");
}

const char* MpcTitle(policies::MpcVariant v) {
  switch (v) {
    case policies::MpcVariant::kGwmMpc:
      return "GWM-MPC";
    case policies::MpcVariant::kMpcNoGwm:
      return "MPC w/o GWM";
    case policies::MpcVariant::kGtMpc:
      return "GT-MPC";
  }
  return "?";
}

}  // namespace

void BuiltinPolicyFlags::Register(FlagParser& flags) {
  flags.AddChoice("backend", &backend,
                  "scoring backend of gwm-mpc / mpc-no-gwm / gt-mpc: oracle (simulator truth, "
                  "privileged), uniform (equal scores), embeddings (OpenAI-compatible "
                  "/v1/embeddings server), gwm-server (the paper's scoring service)",
                  kBackends);
  flags.AddString("backend-url", &backend_url,
                  "base URL of the HTTP scoring backend (empty: the backend's default)");
  flags.AddString("backend-model", &backend_model,
                  "model name sent to the embeddings backend (empty: the backend's default)");
  flags.AddInt("k", &mpc.k, "candidates per replan (library episodes)", 1, 1000);
  flags.AddDouble("max-distance", &mpc.max_distance,
                  "drop candidates farther than this (mean squared standard-scaled joint "
                  "difference); all k are kept if none remain",
                  0, 1e9);
  flags.AddInt("horizon", &mpc.horizon, "actions per candidate", 2, 1000);
  flags.AddInt("keyframes", &mpc.keyframes, "clip images per candidate (2..horizon)", 2, 1000);
  flags.AddDouble("temperature", &mpc.temperature, "softmax temperature over the candidates", 1e-6,
                  1e6);
  flags.AddString("library-category", &library_category,
                  "category whose 12 clean train demonstrations form the library of gwm-mpc, "
                  "mpc-no-gwm and the baselines (empty: the catalog's first)");
  flags.AddBool("render-clips", &mpc.render_clips,
                "render the candidates' clips (false: keyframe joints only, for scorers that "
                "never look at images)");
}

std::vector<std::string> BuiltinPolicyFlags::Names() {
  return {"expert", "random-skill", "instruction-recall", "gwm-mpc", "mpc-no-gwm", "gt-mpc"};
}

bool BuiltinPolicyFlags::IsBuiltin(const std::string& name) {
  const auto names = Names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

policies::PolicyFactory BuiltinPolicyFlags::Factory(
    const std::string& name, const tasks::Catalog& catalog, const std::string& picture_cache,
    std::shared_ptr<policies::DemoLibraryCache> libraries) const {
  if (!IsBuiltin(name)) {
    std::string valid;
    for (const auto& n : Names()) valid += (valid.empty() ? "" : ", ") + n;
    throw UsageError("--policy '" + name + "' is not a built-in policy; valid: " + valid);
  }
  if (name == "expert") return [] { return std::make_unique<policies::ExpertPolicy>(); };

  const std::vector<std::string> categories = catalog.CategoryNames();
  if (categories.empty()) throw UsageError("the catalog has no categories");
  const std::string category = library_category.empty() ? categories[0] : library_category;
  if (std::find(categories.begin(), categories.end(), category) == categories.end()) {
    std::string valid;
    for (const auto& c : categories) valid += (valid.empty() ? "" : ", ") + c;
    throw UsageError("--library-category: unknown category '" + category + "'; valid: " + valid);
  }
  const std::shared_ptr<policies::DemoLibraryCache> cache =
      libraries ? libraries : std::make_shared<policies::DemoLibraryCache>(catalog, picture_cache);
  policies::LibraryProvider train_library{
      [cache, category](const tasks::Task&) { return cache->Get(tasks::Split::kTrain, category); },
      "train/" + category};

  if (name == "random-skill") {
    return [train_library] { return std::make_unique<policies::RandomSkillPolicy>(train_library); };
  }
  if (name == "instruction-recall") {
    auto corpus =
        std::make_shared<const policies::InstructionCorpus>(policies::TrainInstructions(catalog));
    if (corpus->instructions.empty()) throw UsageError("the catalog has no train tasks");
    auto index = std::make_shared<const policies::TfidfIndex>(corpus->instructions);
    return [train_library, corpus, index] {
      return std::make_unique<policies::InstructionRecallPolicy>(train_library, corpus, index);
    };
  }

  const policies::MpcVariant variant = policies::ParseMpcVariant(name);
  try {
    mpc.Validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const BackendSpec spec{backend, backend_url, backend_model};
  try {
    MakeBackend(spec);  // fail now, not in a worker
  } catch (const std::invalid_argument& e) {
    throw UsageError("--backend " + backend + ": " + e.what());
  }
  policies::LibraryProvider library = train_library;
  if (variant == policies::MpcVariant::kGtMpc) {
    library = {[cache](const tasks::Task& t) { return cache->Get(t.id.split, t.id.category); },
               "the evaluated category and split"};
  }
  const policies::MpcOptions options = mpc;
  return [variant, options, library, spec] {
    return std::make_unique<policies::GwmMpcPolicy>(variant, options, library, MakeBackend(spec));
  };
}

std::string BuiltinPolicyFlags::DefaultLabel(const std::string& name) const {
  if (!IsBuiltin(name) || name == "expert" || name == "random-skill" ||
      name == "instruction-recall") {
    return library_category.empty() || name == "expert"
               ? name
               : name + " (library " + library_category + ")";
  }
  const policies::MpcVariant variant = policies::ParseMpcVariant(name);
  const policies::MpcOptions d;
  std::string label = std::string(MpcTitle(variant)) + " (" + backend;
  if (mpc.k != d.k) label += ", k " + std::to_string(mpc.k);
  if (mpc.max_distance != d.max_distance)
    label += ", max-distance " + common::ShortNumber(mpc.max_distance);
  if (mpc.replan_steps != d.replan_steps) label += ", replan " + std::to_string(mpc.replan_steps);
  if (mpc.horizon != d.horizon) label += ", horizon " + std::to_string(mpc.horizon);
  if (mpc.keyframes != d.keyframes) label += ", keyframes " + std::to_string(mpc.keyframes);
  if (mpc.temperature != d.temperature)
    label += ", temperature " + common::ShortNumber(mpc.temperature);
  if (!library_category.empty() && variant != policies::MpcVariant::kGtMpc) {
    label += ", library " + library_category;
  }
  if (!mpc.render_clips) label += ", no clips";
  return label + ")";
}

}  // namespace wiser::benchmark
