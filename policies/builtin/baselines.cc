#include "policies/builtin/baselines.h"
#include "common/stopwatch.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace wiser::policies {
namespace {

std::shared_ptr<const DemoLibrary> GetLibrary(const LibraryProvider& provider,
                                              const EpisodeContext& context, const char* who) {
  std::shared_ptr<const DemoLibrary> library;
  try {
    library = provider.get(*context.task);
  } catch (const std::exception& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, std::string(who) + ": library: " + e.what());
  }
  if (!library) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      std::string(who) + ": no library for " + context.task->id.ToString());
  }
  return library;
}

}  // namespace

std::vector<std::string> WordTokens(const std::string& text) {
  std::vector<std::string> tokens;
  std::string current;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9')) {
      current.push_back(static_cast<char>(c));
    } else if (c >= 'A' && c <= 'Z') {
      current.push_back(static_cast<char>(c - 'A' + 'a'));
    } else if (!current.empty()) {
      tokens.push_back(std::move(current));
      current.clear();
    }
  }
  if (!current.empty()) tokens.push_back(std::move(current));
  return tokens;
}

TfidfIndex::TfidfIndex(const std::vector<std::string>& documents) {
  if (documents.empty()) throw std::invalid_argument("tf-idf index: empty corpus");
  std::map<std::string, int> df;
  std::vector<std::map<std::string, double>> counts;
  for (const std::string& d : documents) {
    std::map<std::string, double> c;
    for (const std::string& t : WordTokens(d)) c[t] += 1;
    for (const auto& [term, n] : c) ++df[term];
    counts.push_back(std::move(c));
  }
  const double n = static_cast<double>(documents.size());
  for (const auto& [term, k] : df) idf_[term] = std::log((1 + n) / (1 + k)) + 1;
  for (auto& c : counts) {
    double norm = 0;
    for (auto& [term, v] : c) {
      v *= idf_[term];
      norm += v * v;
    }
    norm = std::sqrt(norm);
    if (norm > 0) {
      for (auto& [term, v] : c) v /= norm;
    }
    documents_.push_back(std::move(c));
  }
}

std::map<std::string, double> TfidfIndex::Vector(const std::string& text) const {
  std::map<std::string, double> v;
  for (const std::string& t : WordTokens(text)) {
    const auto it = idf_.find(t);
    if (it != idf_.end()) v[t] += it->second;
  }
  double norm = 0;
  for (const auto& [term, x] : v) norm += x * x;
  norm = std::sqrt(norm);
  if (norm > 0) {
    for (auto& [term, x] : v) x /= norm;
  }
  return v;
}

double TfidfIndex::Similarity(const std::string& query, int document) const {
  const std::map<std::string, double> q = Vector(query);
  const auto& d = documents_.at(document);
  double dot = 0;
  for (const auto& [term, x] : q) {
    const auto it = d.find(term);
    if (it != d.end()) dot += x * it->second;
  }
  return dot;
}

TfidfIndex::Hit TfidfIndex::Best(const std::string& query) const {
  const std::map<std::string, double> q = Vector(query);
  Hit best{0, -1};
  double best_rounded = -INFINITY;
  for (int i = 0; i < size(); ++i) {
    double dot = 0;
    for (const auto& [term, x] : q) {
      const auto it = documents_[i].find(term);
      if (it != documents_[i].end()) dot += x * it->second;
    }
    const double rounded = std::round(dot * 1e12) / 1e12;
    if (rounded > best_rounded) {
      best = {i, dot};
      best_rounded = rounded;
    }
  }
  return best;
}

InstructionCorpus TrainInstructions(const tasks::Catalog& catalog) {
  InstructionCorpus corpus;
  for (const tasks::Scene& scene : catalog.scenes) {
    if (scene.split != tasks::Split::kTrain) continue;
    for (const tasks::Task& task : scene.tasks) {
      corpus.instructions.push_back(task.instruction);
      corpus.tasks.push_back(task.id);
    }
  }
  return corpus;
}

RandomSkillPolicy::RandomSkillPolicy(LibraryProvider library) : provider_(std::move(library)) {
  if (!provider_.get) throw std::invalid_argument("random-skill: no library provider");
}

PolicyInfo RandomSkillPolicy::Start() {
  PolicyInfo info;
  info.name = "random-skill";
  info.protocol = "builtin";
  info.observations.wrist_image = false;
  info.parameters = {{"policy", "random-skill"},
                     {"library", provider_.description},
                     {"selection", "mt19937_64(episode seed)() % 12, replayed open loop"},
                     {"privileged", false}};
  return info;
}

void RandomSkillPolicy::BeginEpisode(const EpisodeContext& context) {
  library_ = GetLibrary(provider_, context, "random-skill");
  std::mt19937_64 rng(context.seed);
  episode_ = static_cast<int>(rng() % static_cast<std::uint64_t>(library_->size()));
}

int RandomSkillPolicy::motion() const { return library_->episodes()[episode_].motion(); }

ActionChunk RandomSkillPolicy::Infer(const Observation& observation) {
  const common::Stopwatch t0;
  const LibraryEpisode& e = library_->episodes()[episode_];
  if (observation.step >= e.frames()) {
    throw PolicyError(ErrorReason::kPolicyFailed, "random-skill: asked for step " +
                                                      std::to_string(observation.step) + " of a " +
                                                      std::to_string(e.frames()) + "-step motion");
  }
  ActionChunk chunk;
  chunk.actions.assign(e.actions.begin() + observation.step, e.actions.end());
  chunk.timing = {{"motion", e.motion()}};
  chunk.latency_ms = t0.milliseconds();
  return chunk;
}

InstructionRecallPolicy::InstructionRecallPolicy(LibraryProvider library,
                                                 std::shared_ptr<const InstructionCorpus> corpus,
                                                 std::shared_ptr<const TfidfIndex> index)
    : provider_(std::move(library)), corpus_(std::move(corpus)), index_(std::move(index)) {
  if (!provider_.get) throw std::invalid_argument("instruction-recall: no library provider");
  if (!corpus_ || !index_ || static_cast<int>(corpus_->instructions.size()) != index_->size()) {
    throw std::invalid_argument("instruction-recall: the corpus and the index disagree");
  }
}

PolicyInfo InstructionRecallPolicy::Start() {
  PolicyInfo info;
  info.name = "instruction-recall";
  info.protocol = "builtin";
  info.observations.wrist_image = false;
  info.parameters = {
      {"policy", "instruction-recall"},
      {"library", provider_.description},
      {"corpus", "train instructions (" + std::to_string(corpus_->instructions.size()) + ")"},
      {"similarity", "tf-idf cosine over word tokens, smoothed idf"},
      {"privileged", false}};
  return info;
}

void InstructionRecallPolicy::BeginEpisode(const EpisodeContext& context) {
  library_ = GetLibrary(provider_, context, "instruction-recall");
  const TfidfIndex::Hit hit = index_->Best(context.task->instruction);
  retrieved_ = corpus_->tasks[hit.document];
  similarity_ = hit.similarity;
  episode_ = library_->FindMotion(retrieved_.index);
  if (episode_ < 0) {
    throw PolicyError(ErrorReason::kPolicyFailed, "instruction-recall: library '" +
                                                      library_->name() + "' has no motion " +
                                                      std::to_string(retrieved_.index) +
                                                      " (retrieved " + retrieved_.ToString() + ")");
  }
}

ActionChunk InstructionRecallPolicy::Infer(const Observation& observation) {
  const common::Stopwatch t0;
  const LibraryEpisode& e = library_->episodes()[episode_];
  const LibraryMatch m = library_->NearestInEpisode(observation.joint_positions, episode_);
  ActionChunk chunk;
  chunk.actions.assign(e.actions.begin() + m.frame, e.actions.end());
  chunk.timing = {{"retrieved", retrieved_.ToString()},
                  {"similarity", similarity_},
                  {"frame", m.frame},
                  {"distance", m.distance}};
  chunk.latency_ms = t0.milliseconds();
  return chunk;
}

}  // namespace wiser::policies
