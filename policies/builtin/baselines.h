// Two reference policies built from the proposal library (demo_library.h),
// to place GWM-MPC's numbers between chance and language-as-a-label:
//
//   random-skill        follows one of the 12 demonstrated motions, picked
//                       from the episode seed, replayed open loop: success
//                       about 1/12 on both splits (the paper's "random
//                       trajectory retrieval").
//   instruction-recall  retrieves the training demonstration whose
//                       instruction is most similar to the episode's (TF-IDF
//                       cosine over word tokens of the 288 training
//                       instructions) and replays that motion from the
//                       nearest library state at every query: language used
//                       as a label. Near perfect on train (the instruction is
//                       in the corpus), near chance on test (new phrasings).
//
// Neither reads simulator truth. Threading: one runner thread per policy;
// the library and the retrieval index are immutable and shared.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "policies/builtin/demo_library.h"
#include "policies/builtin/gwm_mpc_policy.h"
#include "policies/policy.h"
#include "tasks/catalog.h"

namespace wiser::policies {

// Lower-case word tokens: maximal runs of ASCII letters and digits.
std::vector<std::string> WordTokens(const std::string& text);

// TF-IDF retrieval over a fixed corpus: raw term counts times the smoothed
// idf ln((1 + n) / (1 + df)) + 1, L2-normalised; similarity = cosine. Terms
// not in the corpus are ignored. Immutable after construction.
class TfidfIndex {
 public:
  // Throws std::invalid_argument for an empty corpus.
  explicit TfidfIndex(const std::vector<std::string>& documents);
  struct Hit {
    int document = 0;
    double similarity = 0;
  };
  // The most similar document; the lowest index among equal similarities
  // (compared after rounding to 12 decimals, so summation order cannot
  // decide a tie).
  Hit Best(const std::string& query) const;
  double Similarity(const std::string& query, int document) const;
  int size() const { return static_cast<int>(documents_.size()); }

 private:
  std::map<std::string, double> Vector(const std::string& text) const;
  std::map<std::string, double> idf_;
  std::vector<std::map<std::string, double>> documents_;  // normalised vectors
};

// The training instructions of a catalog (every train scene, catalog order)
// and their tasks.
struct InstructionCorpus {
  std::vector<std::string> instructions;
  std::vector<tasks::TaskId> tasks;
};
InstructionCorpus TrainInstructions(const tasks::Catalog& catalog);

class RandomSkillPolicy : public Policy {
 public:
  // Throws std::invalid_argument for an empty provider.
  explicit RandomSkillPolicy(LibraryProvider library);
  PolicyInfo Start() override;
  // Picks the motion: std::mt19937_64(context.seed)() % library size.
  void BeginEpisode(const EpisodeContext& context) override;
  // The rest of the motion from observation.step (open loop).
  ActionChunk Infer(const Observation& observation) override;
  int motion() const;  // of the current episode

 private:
  LibraryProvider provider_;
  std::shared_ptr<const DemoLibrary> library_;
  int episode_ = 0;
};

class InstructionRecallPolicy : public Policy {
 public:
  // `corpus` and `index` describe the same documents. Throws
  // std::invalid_argument for an empty provider or mismatched sizes.
  InstructionRecallPolicy(LibraryProvider library, std::shared_ptr<const InstructionCorpus> corpus,
                          std::shared_ptr<const TfidfIndex> index);
  PolicyInfo Start() override;
  // Retrieves the motion of the most similar training instruction. Throws
  // PolicyError(kPolicyFailed) if the library lacks that motion.
  void BeginEpisode(const EpisodeContext& context) override;
  // The motion's actions from its nearest frame to the current state.
  ActionChunk Infer(const Observation& observation) override;
  const tasks::TaskId& retrieved() const { return retrieved_; }
  double similarity() const { return similarity_; }

 private:
  LibraryProvider provider_;
  std::shared_ptr<const InstructionCorpus> corpus_;
  std::shared_ptr<const TfidfIndex> index_;
  std::shared_ptr<const DemoLibrary> library_;
  int episode_ = 0;
  tasks::TaskId retrieved_;
  double similarity_ = 0;
};

}  // namespace wiser::policies
