// One evaluation run: the plan (tasks x rounds, sharded), the workers that
// run it through EpisodeRunner, the run folder, resume and the summary.
// Used by `wiser eval` (built-in or dialed socket policies), `wiser serve`
// (policies that dial in) and the benches.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "benchmark/episode_runner.h"
#include "policies/policy.h"
#include "runs/run_header.h"
#include "tasks/catalog.h"
#include "tasks/task_selection.h"

namespace wiser::benchmark {

struct Shard {
  int index = 0;
  int count = 1;
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};
// Parses "i/n" with 0 <= i < n; throws std::invalid_argument naming the value.
Shard ParseShard(const std::string& text);
// The shard from SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (and
// SLURM_ARRAY_TASK_MIN, if the array does not start at 0), or 0/1 if unset.
// Throws std::invalid_argument naming the variable for unusable values.
Shard ShardFromEnvironment();

struct EvaluationConfig {
  std::string policy;    // "expert", "socket" (dial) or "dial-in"
  std::string label;     // shown in reports
  std::string endpoint;  // ws://... for socket policies (operational)
  tasks::TaskSelection selection;
  std::string split_text = "test";
  std::string categories_text, filter_text;
  int rounds = 1;
  std::uint64_t seed = 0;
  int replan_steps = 0;  // 0: the policy's declaration, else 20
  int wrist_size = 128;
  Shard shard;
  // Operational: how, not what.
  int jobs = 1;
  double step_timeout_s = 30;
  double connect_timeout_s = 60;
  int max_message_mb = 64;
  std::string on_error = "continue";  // or "stop"
  bool videos = false;
  bool frames = true;
  std::string picture_cache = "wiser-cache/pictures";
  std::string run_dir;
  std::vector<std::string> command_line;
};

struct EvaluationResult {
  int episodes_run = 0;   // this invocation
  int episodes_kept = 0;  // already in the folder (resume)
  int errors = 0;         // outcome error, this invocation
  bool stopped = false;   // --on-error stop, or a run-stopping policy error
  std::string stop_reason;
};

// The plan of a run: every selected task once per round, round-major, in
// catalog order; then the shard's slice (plan_index % n == i).
std::vector<EpisodeJob> PlanEpisodes(const tasks::Catalog& catalog, const EvaluationConfig& config);

// Runs (or resumes) the evaluation into config.run_dir. `factory` makes one
// policy per worker. Prints progress to stderr and the Grasp / Reach /
// Success summary of the whole run folder to stdout. Throws
// std::runtime_error for harness failures (unwritable folder, config
// mismatch on resume).
EvaluationResult RunEvaluation(const tasks::Catalog& catalog, const EvaluationConfig& config,
                               const policies::PolicyFactory& factory);

// The context block of a run (versions, build, host, date).
runs::RunContext BuildContext(const std::vector<std::string>& command_line);

// Prints the per-split table of a run's final records (runs::SplitTable,
// with env steps/s) under `title` to stdout.
void PrintRunSummary(const std::string& title, const std::vector<runs::EpisodeRecord>& records);

}  // namespace wiser::benchmark
