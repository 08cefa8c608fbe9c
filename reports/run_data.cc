#include "reports/run_data.h"

namespace wiser::reports {

RunData LoadRun(const std::string& dir) {
  runs::RunFolder folder = runs::ReadRunFolder(dir);
  RunData run;
  run.dir = folder.dir;
  run.name = folder.name;
  run.config_json = folder.header.config.ToJson();
  run.context_json = folder.header.context.ToJson();
  run.planned_episodes = folder.header.context.planned_episodes;
  run.header = std::move(folder.header);
  run.records = std::move(folder.records);
  run.earlier_attempts = static_cast<int>(folder.earlier_attempts.size());
  run.problems = std::move(folder.problems);
  if (!folder.replay_problem.empty()) run.problems.push_back(folder.replay_problem);
  run.replay = std::move(folder.replay);
  return run;
}

}  // namespace wiser::reports
