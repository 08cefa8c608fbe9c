#include "benchmark/cli/eval_flags.h"

#include <chrono>
#include <cstdio>

#include "benchmark/cli/scene_flags.h"
#include "tasks/control_modes.h"

namespace wiser::benchmark {

void EvalFlags::Register(FlagParser& flags) {
  tasks.Register(flags, "both");
  flags.AddString("run-dir", &config.run_dir,
                  "run folder to write (re-running the same command resumes it)");
  flags.AddString("label", &config.label, "name of the run in tables (default: the policy)");
  flags.AddInt("rounds", &config.rounds, "episodes per task", 1, 1000);
  flags.AddInt("seed", &seed, "run seed (episode seeds derive from it, the task and the round)", 0,
               1 << 30);
  flags.AddInt("replan-steps", &config.replan_steps,
               "actions executed per chunk before the next query (0: the policy's "
               "replan_steps metadata, else 20)",
               0, scenes::kEpisodeSteps);
  flags.AddString("control-mode", &config.control_mode,
                  "the action space of a policy whose metadata declares no control_mode: " +
                      tasks::ControlModeNames() +
                      " (docs/policies.md#control-modes); default: the policy's control_mode "
                      "metadata, else pd_joint_pos. A policy that declares another mode is "
                      "refused");
  flags.AddInt("wrist-size", &config.wrist_size, "wrist camera width and height in pixels", 16,
               1024);
  flags.AddInt("physics-version", &config.physics_version,
               "physics version to simulate with (recorded in run.json; replay uses the run's)",
               scenes::kOldestPhysicsVersion, scenes::kLatestPhysicsVersion);
  AddRobotFlag(flags, &config.robot);
  flags.AddString("shard", &shard,
                  "evaluate slice i/n of the plan (default: SLURM_ARRAY_TASK_ID / "
                  "SLURM_ARRAY_TASK_COUNT if set, else 0/1)");
  flags.AddInt("jobs", &config.jobs, "parallel workers (each with its own simulator and policy)", 1,
               64);
  flags.AddDouble("step-timeout", &config.step_timeout_s, "seconds to wait for each policy reply",
                  0.05, 86400);
  flags.AddDouble("connect-timeout", &config.connect_timeout_s,
                  "seconds to keep retrying the connection (eval), or to wait for a valid "
                  "policy to dial in, the whole wait (serve)",
                  0.1, 86400);
  flags.AddInt("max-message-mb", &config.max_message_mb,
               "largest WebSocket message accepted from the policy (MiB)", 1, 4096);
  flags.AddChoice("on-error", &config.on_error,
                  "after an episode ends in error: continue with the next, or stop the run",
                  {"continue", "stop"});
  flags.AddBool("retry-errors", &config.retry_errors,
                "when resuming, run the episodes whose latest attempt ended in error again (the "
                "earlier attempts stay in episodes.jsonl); false keeps them as they are");
  flags.AddInt("fail-fast", &config.fail_fast,
               "stop when the first N episodes all end in the same protocol error (bad_shape, "
               "handshake_invalid, ...) or all in server_error (the policy raised); 0 never stops",
               0, 1000000);
  flags.AddBool("allow-policy-change", &config.allow_policy_change,
                "resume even if the policy's identity (metadata, or a built-in policy's "
                "parameters and weights) differs from the run's; the change is recorded in "
                "run.json");
  flags.AddChoice("adapter", &adapter,
                  "socket policies: the observation keys, image size and gripper sign the policy "
                  "was trained with (docs/policies.md#adapters); over its wiser/adapter metadata",
                  policies::AdapterPresetNames());
  flags.AddOptionalInt("image-size", &image_size,
                       "socket policies: send RGB images resized with padding to N x N (0: as "
                       "rendered; absent: the adapter's)",
                       0, policies::kMaxAdapterImageSize);
  flags.AddChoice("gripper", &gripper,
                  "socket policies: the sign of the policy's gripper column (default: the "
                  "adapter's): open_positive (+1 open, wiser), close_positive (+1 closed, "
                  "LIBERO), closed_fraction (0 open .. 1 closed, DROID)",
                  policies::GripperConventionNames());
  flags.AddBool("videos", &config.videos, "write the main-camera MP4 of every episode");
  flags.AddBool("frames", &config.frames,
                "write the first and last main-camera frame of every episode (JPEG)");
}

tasks::Catalog EvalFlags::Finish(const std::vector<std::string>& command_line, bool need_run_dir) {
  if (need_run_dir && config.run_dir.empty()) throw UsageError("--run-dir is required");
  try {
    config.shard = shard.empty() ? ShardFromEnvironment() : ParseShard(shard);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--shard: ") + e.what());
  }
  if (!config.control_mode.empty()) {
    try {
      config.control_mode = tasks::ControlModeName(tasks::ParseControlMode(config.control_mode));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--control-mode: ") + e.what());
    }
  }
  config.seed = static_cast<std::uint64_t>(seed);
  config.selection = tasks.Selection();
  config.split_text = tasks.split;
  config.categories_text = tasks.categories;
  config.filter_text = tasks.filter;
  config.picture_cache = tasks.picture_cache;
  config.command_line = command_line;
  if (!adapter.empty()) config.adapter_flags.preset = adapter;
  config.adapter_flags.image_size = image_size;
  if (!gripper.empty()) {
    config.adapter_flags.gripper = policies::ParseGripperConvention(gripper, "--gripper");
  }
  tasks::Catalog catalog = tasks.Load();
  tasks.SelectOrExplain(catalog);
  return catalog;
}

policies::SocketOptions EvalFlags::Socket() const {
  policies::SocketOptions o;
  o.step_timeout = std::chrono::milliseconds(static_cast<long long>(config.step_timeout_s * 1e3));
  o.connect_timeout =
      std::chrono::milliseconds(static_cast<long long>(config.connect_timeout_s * 1e3));
  o.max_message_bytes = static_cast<std::size_t>(config.max_message_mb) << 20;
  o.adapter_flags = config.adapter_flags;
  o.control_mode = config.control_mode;
  o.log = [](const std::string& line) { std::fprintf(stderr, "\neval: %s\n", line.c_str()); };
  return o;
}

std::vector<std::string> CommandLine(const char* name, const std::vector<std::string>& args) {
  std::vector<std::string> line{"wiser", name};
  line.insert(line.end(), args.begin(), args.end());
  return line;
}

}  // namespace wiser::benchmark
