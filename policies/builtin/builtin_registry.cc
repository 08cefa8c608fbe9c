#include "policies/builtin/builtin_registry.h"

#include <algorithm>
#include <stdexcept>

#include "common/text.h"
#include "policies/builtin/baselines.h"
#include "policies/builtin/expert_policy.h"
#include "policies/scoring/http/embeddings_backend.h"
#include "policies/scoring/http/gwm_server_backend.h"
#include "policies/scoring/mini/mini_backend.h"
#include "policies/scoring/offline_backends.h"

namespace wiser::policies {
namespace {

const ScoringBackendEntry& FindBackend(const std::string& name) {
  for (const ScoringBackendEntry& e : ScoringBackends()) {
    if (e.name == name) return e;
  }
  throw std::invalid_argument("--backend '" + name +
                              "' is invalid; valid: " + ScoringBackendNames());
}

// The train library of the options' category, checked against the catalog.
LibraryProvider TrainLibrary(const BuiltinContext& c) {
  const std::vector<std::string> categories = c.catalog.CategoryNames();
  if (categories.empty()) throw std::invalid_argument("the catalog has no categories");
  const std::string category =
      c.options.library_category.empty() ? categories[0] : c.options.library_category;
  if (std::find(categories.begin(), categories.end(), category) == categories.end()) {
    throw std::invalid_argument("--library-category: unknown category '" + category +
                                "'; valid: " + common::Join(categories));
  }
  const std::shared_ptr<DemoLibraryCache> cache = c.libraries;
  return {
      [cache, category](const tasks::Task&) { return cache->Get(tasks::Split::kTrain, category); },
      "train/" + category, cache->robot()};
}

// "random-skill" or "random-skill (library animal)".
std::string BaselineLabel(const std::string& name, const BuiltinOptions& o) {
  return o.library_category.empty() ? name : name + " (library " + o.library_category + ")";
}

std::string PlannerLabel(MpcVariant variant, const BuiltinOptions& o) {
  static const char* const kTitles[] = {"GWM-MPC", "MPC w/o GWM", "GT-MPC"};
  const MpcOptions d;
  const MpcOptions& m = o.mpc;
  std::string label = std::string(kTitles[static_cast<int>(variant)]) + " (" + o.backend;
  if (m.k != d.k) label += ", k " + std::to_string(m.k);
  if (m.max_distance != d.max_distance) {
    label += ", max-distance " + common::ShortNumber(m.max_distance);
  }
  if (m.replan_steps != d.replan_steps) label += ", replan " + std::to_string(m.replan_steps);
  if (m.horizon != d.horizon) label += ", horizon " + std::to_string(m.horizon);
  if (m.keyframes != d.keyframes) label += ", keyframes " + std::to_string(m.keyframes);
  if (m.temperature != d.temperature) {
    label += ", temperature " + common::ShortNumber(m.temperature);
  }
  if (!o.library_category.empty() && variant != MpcVariant::kGtMpc) {
    label += ", library " + o.library_category;
  }
  if (!m.render_clips) label += ", no clips";
  return label + ")";
}

// A planner entry of `variant`.
BuiltinPolicyEntry Planner(MpcVariant variant, std::string help) {
  BuiltinPolicyEntry e;
  e.name = MpcVariantName(variant);
  e.help = std::move(help);
  e.planner = true;
  e.label = [variant](const BuiltinOptions& o) { return PlannerLabel(variant, o); };
  e.make = [variant](const BuiltinContext& c) -> PolicyFactory {
    c.options.mpc.Validate();
    const ScoringBackendEntry& backend = FindBackend(c.options.backend);
    BuiltinOptions options = c.options;
    // GWM-MPC with the mini backend scores with the world model trained on
    // wiser-mini (the other planners with wiser-mini itself).
    if (variant == MpcVariant::kGwmMpc && options.backend == "mini" &&
        options.backend_weights.empty()) {
      options.backend_weights = DefaultGwmWeights();
    }
    try {
      backend.make(options);  // fail now, not in a worker
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("--backend " + c.options.backend + ": " + e.what());
    }
    LibraryProvider library = TrainLibrary(c);
    if (variant == MpcVariant::kGtMpc) {
      const std::shared_ptr<DemoLibraryCache> cache = c.libraries;
      library = {[cache](const tasks::Task& t) { return cache->Get(t.id.split, t.id.category); },
                 "the evaluated category and split"};
    }
    const MpcOptions mpc = c.options.mpc;
    const auto make_backend = backend.make;
    return [variant, mpc, library, options, make_backend] {
      return std::make_unique<GwmMpcPolicy>(variant, mpc, library, make_backend(options));
    };
  };
  return e;
}

}  // namespace

const std::vector<ScoringBackendEntry>& ScoringBackends() {
  static const std::vector<ScoringBackendEntry> entries = {
      {"oracle", "oracle (simulator truth, privileged)",
       [](const BuiltinOptions&) { return std::make_unique<OracleBackend>(); }},
      {"uniform", "uniform (equal scores)",
       [](const BuiltinOptions&) { return std::make_unique<UniformBackend>(); }},
      {"embeddings", "embeddings (OpenAI-compatible /v1/embeddings server)",
       [](const BuiltinOptions& o) -> std::unique_ptr<ScoringBackend> {
         EmbeddingsOptions e;
         if (!o.backend_url.empty()) e.endpoint = o.backend_url;
         if (!o.backend_model.empty()) e.model = o.backend_model;
         return std::make_unique<EmbeddingsBackend>(e);
       }},
      {"gwm-server", "gwm-server (the paper's scoring service)",
       [](const BuiltinOptions& o) -> std::unique_ptr<ScoringBackend> {
         GwmServerOptions g;
         if (!o.backend_url.empty()) g.endpoint = o.backend_url;
         return std::make_unique<GwmServerBackend>(g);
       }},
      {"mini", "mini (wiser-mini, trained here, LibTorch)",
       [](const BuiltinOptions& o) -> std::unique_ptr<ScoringBackend> {
         MiniOptions m;
         m.weights = o.backend_weights;
         return std::make_unique<MiniBackend>(m);
       }},
  };
  return entries;
}

const std::vector<BuiltinPolicyEntry>& BuiltinPolicies() {
  static const std::vector<BuiltinPolicyEntry> entries = [] {
    std::vector<BuiltinPolicyEntry> list;
    list.push_back({"expert", "the privileged expert", false,
                    [](const BuiltinOptions&) { return std::string("expert"); },
                    [](const BuiltinContext&) -> PolicyFactory {
                      return [] { return std::make_unique<ExpertPolicy>(); };
                    }});
    list.push_back({"random-skill", "a random demonstrated motion, open loop", false,
                    [](const BuiltinOptions& o) { return BaselineLabel("random-skill", o); },
                    [](const BuiltinContext& c) -> PolicyFactory {
                      const LibraryProvider library = TrainLibrary(c);
                      return [library] { return std::make_unique<RandomSkillPolicy>(library); };
                    }});
    list.push_back(
        {"instruction-recall", "the motion of the most similar training instruction", false,
         [](const BuiltinOptions& o) { return BaselineLabel("instruction-recall", o); },
         [](const BuiltinContext& c) -> PolicyFactory {
           const LibraryProvider library = TrainLibrary(c);
           auto corpus = std::make_shared<const InstructionCorpus>(TrainInstructions(c.catalog));
           if (corpus->instructions.empty()) {
             throw std::invalid_argument("the catalog has no train tasks");
           }
           auto index = std::make_shared<const TfidfIndex>(corpus->instructions);
           return [library, corpus, index] {
             return std::make_unique<InstructionRecallPolicy>(library, corpus, index);
           };
         }});
    list.push_back(Planner(MpcVariant::kGwmMpc, "GWM-MPC with the --backend scorer"));
    list.push_back(Planner(MpcVariant::kMpcNoGwm, "the planner without the world model"));
    list.push_back(Planner(MpcVariant::kGtMpc, "the planner scoring real demonstration frames"));
    return list;
  }();
  return entries;
}

const BuiltinPolicyEntry* FindBuiltinPolicy(const std::string& name) {
  for (const BuiltinPolicyEntry& e : BuiltinPolicies()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::string BuiltinPolicyNames(bool planners_only) {
  std::vector<std::string> names;
  for (const BuiltinPolicyEntry& e : BuiltinPolicies()) {
    if (!planners_only || e.planner) names.push_back(e.name);
  }
  return common::Join(names);
}

std::string ScoringBackendNames() {
  std::vector<std::string> names;
  for (const ScoringBackendEntry& e : ScoringBackends()) names.push_back(e.name);
  return common::Join(names);
}

PolicyFactory MakeBuiltinPolicy(const std::string& name, const BuiltinOptions& options,
                                const tasks::Catalog& catalog, const std::string& picture_cache,
                                std::shared_ptr<DemoLibraryCache> libraries) {
  const BuiltinPolicyEntry* entry = FindBuiltinPolicy(name);
  if (entry == nullptr) {
    throw std::invalid_argument("--policy '" + name +
                                "' is not a built-in policy; valid: " + BuiltinPolicyNames());
  }
  if (!libraries) {
    libraries = std::make_shared<DemoLibraryCache>(catalog, picture_cache, options.physics_version,
                                                   tasks::ExpertOptions{}, options.robot);
  } else if (libraries->robot() != options.robot) {
    throw std::invalid_argument("policy '" + name +
                                "': the shared demo libraries are demonstrated by robot '" +
                                libraries->robot() + "', the run's is '" + options.robot + "'");
  } else if (libraries->physics_version() != options.physics_version) {
    throw std::invalid_argument(
        "policy '" + name + "': the shared demo libraries are recorded with physics version " +
        std::to_string(libraries->physics_version()) + ", the run's is " +
        std::to_string(options.physics_version) + "; valid: libraries of the run's version");
  }
  return entry->make(BuiltinContext{options, catalog, picture_cache, libraries});
}

std::string BuiltinLabel(const std::string& name, const BuiltinOptions& options) {
  const BuiltinPolicyEntry* entry = FindBuiltinPolicy(name);
  if (entry == nullptr) {
    throw std::invalid_argument("'" + name +
                                "' is not a built-in policy; valid: " + BuiltinPolicyNames());
  }
  return entry->label(options);
}

}  // namespace wiser::policies
