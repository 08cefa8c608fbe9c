// One evaluation run: the plan (tasks x rounds, sharded), the workers that
// run it through EpisodeRunner, the run folder and resume. Used by `wiser
// eval` (built-in or dialed socket policies), `wiser serve` (policies that
// dial in) and `wiser sweep`, which print the result (benchmark/cli/).
//
// Resume: a run folder that already holds the run is continued; what runs is
// the work selection's (benchmark/work_selection.h). Every policy connection
// is checked by the identity guard (benchmark/identity_guard.h), and the stop
// rule (benchmark/stop_rule.h) decides when errors end the run early.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "benchmark/episode_runner.h"
#include "benchmark/identity_guard.h"
#include "policies/policy.h"
#include "runs/run_header.h"
#include "tasks/catalog.h"
#include "tasks/pictures.h"
#include "tasks/task_selection.h"

namespace wiser::common {
class Interrupts;
}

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
  std::string command = "eval";  // names the progress and the summary: eval, serve, sweep
  std::string policy;            // "expert", "socket" (dial) or "dial-in"
  std::string label;             // shown in reports
  std::string endpoint;          // ws://... for socket policies (operational)
  tasks::TaskSelection selection;
  std::string split_text = "both";
  std::string categories_text, filter_text;
  int rounds = 1;
  std::uint64_t seed = 0;
  int replan_steps = 0;  // 0: the policy's declaration, else 20
  // --control-mode (canonical name): the mode of a policy that declares
  // none; "" = the policy's declaration, else pd_joint_pos. A policy that
  // declares another mode stops the run.
  std::string control_mode;
  int wrist_size = 128;
  int physics_version = scenes::kLatestPhysicsVersion;
  std::string robot = "panda";  // --robot (scenes/robot.h)
  Shard shard;
  // Socket policies: the adapter flags (over the metadata's choice).
  policies::AdapterChoice adapter_flags;
  // Operational: how, not what.
  int jobs = 1;
  double step_timeout_s = 30;
  double connect_timeout_s = 60;
  int max_message_mb = 64;
  std::string on_error = "continue";  // or "stop"
  bool retry_errors = true;           // run error episodes of a resumed run again
  int fail_fast = 3;  // stop if the first N share a protocol error or server_error; 0 off
  bool allow_policy_change = false;  // resume with another policy identity (recorded)
  bool videos = false;
  bool frames = true;
  std::string picture_cache = tasks::DefaultPictureCache();
  std::string run_dir;
  std::vector<std::string> command_line;
};

struct EvaluationResult {
  int planned = 0;           // episodes of the plan (this shard)
  int episodes_run = 0;      // this invocation
  int episodes_kept = 0;     // results already in the folder, kept
  int episodes_retried = 0;  // errors already in the folder, run again
  int errors = 0;            // outcome error, this invocation
  bool stopped = false;      // --on-error stop, fail-fast, or a run-stopping policy error
  std::string stop_reason;
  // The run's label: config.label, else the folder's, else the default set at
  // the first connection (DefaultRunLabel); "" if no policy ever connected.
  std::string label;
  std::string control_mode = "pd_joint_pos";  // the run's (context.control_mode)
  // The folder as it stands at the end.
  int folder_errors = 0;   // planned episodes whose latest attempt is an error
  int folder_missing = 0;  // planned episodes without a record
  // The folder's latest record of each episode (runs::RunFolder::records).
  std::vector<runs::EpisodeRecord> records;
  // 0 if every planned episode has a result and none is an error, else 1.
  int ExitCode() const { return !stopped && folder_errors == 0 && folder_missing == 0 ? 0 : 1; }
};

// The plan of a run: every selected task once per round, round-major, in
// catalog order; then the shard's slice (plan_index % n == i).
std::vector<EpisodeJob> PlanEpisodes(const tasks::Catalog& catalog, const EvaluationConfig& config);

// Runs (or resumes) the evaluation into config.run_dir. `factory` makes one
// policy per worker. Prints progress, policy errors and why the run stopped
// to stderr; returns the counts and the folder as it stands at the end.
// Throws std::invalid_argument for an empty plan, std::runtime_error for
// harness failures (unwritable folder, config mismatch on resume) and
// PolicyChanged (the identity guard).
//
// With `interrupts` (not owned), a SIGINT or SIGTERM while it runs waits for
// the write under way (a record, run.json), prints how many planned episodes
// the folder holds (the episodes under way are not recorded) and the command
// that resumes (config.command_line), and the process exits 130 or 143.
EvaluationResult RunEvaluation(const tasks::Catalog& catalog, const EvaluationConfig& config,
                               const policies::PolicyFactory& factory,
                               common::Interrupts* interrupts = nullptr);

// The line that says how to resume the run of `config`: "resume with: wiser
// eval ..." (its command line, quoted for a POSIX shell).
std::string ResumeHint(const EvaluationConfig& config);

// The context block of a run (versions, build, host, date).
runs::RunContext BuildContext(const std::vector<std::string>& command_line);

}  // namespace wiser::benchmark
