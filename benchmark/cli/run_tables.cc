#include "benchmark/cli/run_tables.h"

#include <cstdio>
#include <map>
#include <utility>

#include "runs/counts.h"

namespace wiser::benchmark {

void PrintRunSummary(const std::string& title, const std::vector<runs::EpisodeRecord>& records) {
  // Rollout speed per split: control steps over episode wall time.
  std::map<std::string, std::pair<double, double>> speed;  // split -> (steps, wall s)
  for (const runs::EpisodeRecord& r : records) {
    if (!r.timing) continue;
    speed[r.split].first += static_cast<double>(r.actions.size());
    speed[r.split].second += r.timing->wall_s;
  }
  runs::SplitTableColumn fps{"env steps/s", {}};
  for (const auto& [split, s] : speed) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f", s.second > 0 ? s.first / s.second : 0.0);
    fps.by_split[split] = text;
  }
  std::printf("%s\n%s", title.c_str(),
              runs::SplitTable(runs::CountBySplit(records), false, {fps}).c_str());
  const runs::ClampTotals clamped = runs::CountClamped(records);
  if (clamped.rows > 0) {
    std::printf("clamped: %s out of range (joint limits, gripper [-1, 1]) and clamped\n",
                clamped.Text().c_str());
  }
}

void PrintEvaluationSummary(const EvaluationConfig& config, const EvaluationResult& result) {
  const std::string label =
      result.label.empty() ? config.policy + " (no policy connected)" : result.label;
  const std::string mode =
      result.control_mode == "pd_joint_pos" ? "" : ", control mode " + result.control_mode;
  PrintRunSummary("wiser " + config.command + "  " + label + "  (" +
                      std::to_string(result.records.size()) + " of " +
                      std::to_string(result.planned) + " planned episodes in " + config.run_dir +
                      mode + ")",
                  result.records);
  if (result.folder_errors > 0) {
    std::fprintf(stderr, "%s: %d episodes in %s ended in error; %s\n", config.command.c_str(),
                 result.folder_errors, config.run_dir.c_str(),
                 config.retry_errors ? "running the same command again runs them again"
                                     : "kept (--retry-errors=false)");
  }
  if (result.ExitCode() != 0) {
    std::fprintf(stderr, "%s: %s\n", config.command.c_str(), ResumeHint(config).c_str());
  }
}

}  // namespace wiser::benchmark
