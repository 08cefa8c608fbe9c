// The privileged expert as a Policy: at each episode start it plans the whole
// episode from simulator truth (tasks/expert.h) and answers every query with
// the rest of that plan. The upper bound of every table.
#pragma once

#include <vector>

#include "policies/policy.h"
#include "tasks/expert.h"

namespace wiser::policies {

class ExpertPolicy : public Policy {
 public:
  explicit ExpertPolicy(tasks::ExpertOptions options = {}) : options_(options) {}
  PolicyInfo Start() override;
  void BeginEpisode(const EpisodeContext& context) override;
  ActionChunk Infer(const Observation& observation) override;

 private:
  tasks::ExpertOptions options_;
  std::vector<std::vector<double>> plan_;
};

}  // namespace wiser::policies
