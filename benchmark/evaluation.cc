#include "benchmark/evaluation.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/version.hpp>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <msgpack/version.hpp>
#include <mutex>
#include <opencv2/core/version.hpp>
#include <set>

#include "benchmark/progress.h"
#include "common/parallel_for.h"
#include "common/revision.h"
#include "common/text.h"
#include "runs/counts.h"
#include "runs/json_fields.h"
#include "runs/run_folder.h"
#include "scenes/point_cloud/point_cloud.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {
namespace fs = std::filesystem;

int ParseNonNegative(const std::string& text, const std::string& what) {
  size_t used = 0;
  int v = -1;
  try {
    v = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || v < 0) {
    throw std::invalid_argument(what + " '" + text + "' is not a non-negative integer");
  }
  return v;
}

runs::RunConfig RunConfigOf(const tasks::Catalog& catalog, const EvaluationConfig& c) {
  runs::RunConfig r;
  r.policy = c.policy;
  r.label = c.label;
  r.catalog_version = catalog.version;
  r.selection = {c.split_text, c.categories_text, c.filter_text};
  r.rounds = c.rounds;
  r.seed = c.seed;
  r.replan_steps_flag = c.replan_steps;
  r.episode_steps = scenes::kEpisodeSteps;
  r.main_camera = {scenes::kMainCameraWidth, scenes::kMainCameraHeight};
  r.wrist_camera = {c.wrist_size, c.wrist_size};
  r.physics_version = c.physics_version;
  r.shard = c.shard.ToString();
  return r;
}

runs::RunOperational RunOperationalOf(const EvaluationConfig& c) {
  runs::RunOperational o;
  o.endpoint = c.endpoint;
  o.jobs = c.jobs;
  o.step_timeout_s = c.step_timeout_s;
  o.connect_timeout_s = c.connect_timeout_s;
  o.max_message_mb = c.max_message_mb;
  o.on_error = c.on_error;
  o.retry_errors = c.retry_errors;
  o.fail_fast = c.fail_fast;
  o.videos = c.videos;
  o.frames = c.frames;
  o.picture_cache = c.picture_cache;
  return o;
}

nlohmann::json PolicyInfoJson(const policies::PolicyInfo& info) {
  return {{"name", info.name},
          {"protocol", info.protocol},
          {"endpoint", info.endpoint},
          {"metadata", info.metadata},
          {"declared_replan_steps",
           info.replan_steps ? nlohmann::json(*info.replan_steps) : nlohmann::json(nullptr)},
          {"observations", info.observations.ToJson()},
          {"episode_events", info.episode_events},
          {"parameters", info.parameters},
          {"weights", info.weights}};
}

// A policy's detail (a traceback, say) as it was sent, indented under the
// error line.
std::string Indented(const std::string& text) {
  std::string out = "    ";
  for (const char c : text) {
    out += c;
    if (c == '\n') out += "    ";
  }
  return out;
}

// The record of an episode that never started (the policy could not be
// reached or refused the handshake).
runs::EpisodeRecord UnstartedRecord(const EpisodeJob& job, const policies::PolicyError& e) {
  runs::EpisodeRecord record = EpisodeRecordHeader(job);
  record.outcome = runs::Outcome::kError;
  record.reason = policies::ErrorReasonName(e.reason());
  record.detail = e.what();
  return record;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

Shard ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos) {
    throw std::invalid_argument("shard '" + text + "' must look like i/n, e.g. 0/4");
  }
  Shard s;
  s.index = ParseNonNegative(text.substr(0, slash), "shard index in '" + text + "':");
  s.count = ParseNonNegative(text.substr(slash + 1), "shard count in '" + text + "':");
  if (s.count < 1 || s.index >= s.count) {
    throw std::invalid_argument("shard '" + text + "': need 0 <= i < n");
  }
  return s;
}

Shard ShardFromEnvironment() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (id == nullptr && count == nullptr) return {};
  if (id == nullptr || count == nullptr) {
    throw std::invalid_argument(
        "SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT must both be set to shard from SLURM "
        "(or pass --shard i/n)");
  }
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  Shard s;
  const int first = min ? ParseNonNegative(min, "SLURM_ARRAY_TASK_MIN") : 0;
  s.index = ParseNonNegative(id, "SLURM_ARRAY_TASK_ID") - first;
  s.count = ParseNonNegative(count, "SLURM_ARRAY_TASK_COUNT");
  if (s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw std::invalid_argument("SLURM array task " + std::string(id) + " (min " +
                                std::to_string(first) + ") is outside a count of " + count);
  }
  return s;
}

std::vector<EpisodeJob> PlanEpisodes(const tasks::Catalog& catalog, const EvaluationConfig& c) {
  const std::vector<const tasks::Task*> tasks = tasks::SelectTasks(catalog, c.selection);
  std::vector<EpisodeJob> plan;
  int index = 0;
  for (int round = 0; round < c.rounds; ++round) {
    for (const tasks::Task* t : tasks) {
      if (index % c.shard.count == c.shard.index) {
        EpisodeJob job;
        job.task = t;
        job.episode = round;
        job.seed = tasks::MixSeed(c.seed, t->id.ToString(), static_cast<std::uint64_t>(round));
        job.plan_index = index;
        plan.push_back(job);
      }
      ++index;
    }
  }
  return plan;
}

runs::PolicyIdentity IdentityOf(const std::string& kind, const policies::PolicyInfo& info) {
  runs::PolicyIdentity identity;
  identity.kind = kind;
  identity.name = info.name;
  identity.protocol = info.protocol;
  identity.metadata = info.metadata;
  identity.parameters = info.parameters;
  identity.weights = info.weights;
  identity.Seal();
  return identity;
}

runs::RunContext BuildContext(const std::vector<std::string>& command_line) {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "unknown");
  runs::RunContext c;
  c.wiser_version = WISER_VERSION;
  c.git_revision = common::GitRevision();
  c.build_type = WISER_BUILD_TYPE;
  c.compiler = std::string("GCC ") + __VERSION__;
  c.libraries = {{"physics", scenes::PhysicsLibraryVersions()},
                 {"opencv", CV_VERSION},
                 {"boost", BOOST_LIB_VERSION},
                 {"msgpack", msgpack_version()},
                 {"pcl", scenes::PclVersion()}};
  c.date = UtcNow();
  c.host = host;
  c.command_line = command_line;
  return c;
}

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
}

EvaluationResult RunEvaluation(const tasks::Catalog& catalog, const EvaluationConfig& config,
                               const policies::PolicyFactory& factory) {
  const std::vector<EpisodeJob> plan = PlanEpisodes(catalog, config);
  if (plan.empty()) throw std::invalid_argument("no episode to run: the selection is empty");
  runs::RunHeader header;
  header.config = RunConfigOf(catalog, config);
  header.operational = RunOperationalOf(config);
  header.context = BuildContext(config.command_line);
  header.context.planned_episodes = static_cast<int>(plan.size());
  runs::RunWriter log(config.run_dir, header);
  const bool resumed = log.resumed();

  // What the folder holds decides what runs: episodes without a record, and
  // (unless --retry-errors=false) those whose latest attempt ended in error,
  // as their next attempt.
  std::map<std::string, const runs::EpisodeRecord*> held;
  for (const runs::EpisodeRecord& r : log.existing().records) held[r.Key()] = &r;
  std::vector<EpisodeJob> todo;
  EvaluationResult result;
  result.planned = static_cast<int>(plan.size());
  for (EpisodeJob job : plan) {
    const auto it = held.find(runs::EpisodeKey(job.task->id.ToString(), job.episode));
    if (it == held.end()) {
      todo.push_back(job);
    } else if (it->second->outcome == runs::Outcome::kError && config.retry_errors) {
      job.attempt = it->second->attempt + 1;
      todo.push_back(job);
      ++result.episodes_retried;
    } else {
      ++result.episodes_kept;
    }
  }
  std::string held_text = std::to_string(result.episodes_kept + result.episodes_retried) +
                          " already in " + config.run_dir;
  if (result.episodes_retried > 0) {
    held_text += " (" + std::to_string(result.episodes_retried) +
                 " ended in error and run again; --retry-errors=false keeps them)";
  }
  std::fprintf(stderr, "%s: %zu episodes planned (shard %s), %s, %zu to run\n",
               config.command.c_str(), plan.size(), config.shard.ToString().c_str(),
               held_text.c_str(), todo.size());

  // guards result, successes, first_outcomes, context_written and the
  // identity checks (one worker at a time reads and updates the header)
  std::mutex mutex;
  int successes = 0;
  std::vector<std::string>
      first_outcomes;  // reason ("" for no error) of this session's first episodes
  std::atomic<bool> stop{false};
  bool context_written = false;
  Progress progress(config.command, plan.size(), plan.size() - todo.size());
  // Each worker keeps its policy (connection) and runner from one episode to
  // the next; a policy error drops both so the next episode starts afresh.
  struct Worker {
    std::unique_ptr<policies::Policy> policy;
    std::unique_ptr<EpisodeRunner> runner;
    policies::PolicyInfo info;
  };
  std::vector<Worker> workers(static_cast<size_t>(std::max(1, config.jobs)));
  const auto start_policy = [&](Worker& w, const EpisodeJob& job) {
    if (!w.policy) w.policy = factory();
    w.info = w.policy->Start();
    RunnerOptions options;
    options.replan_steps = config.replan_steps > 0 ? config.replan_steps
                           : w.info.replan_steps   ? *w.info.replan_steps
                                                   : 20;
    options.wrist_size = config.wrist_size;
    options.physics_version = config.physics_version;
    options.picture_cache = config.picture_cache;
    if (config.videos) options.video_dir = runs::VideosDir(config.run_dir);
    if (config.frames) options.frames_dir = runs::FramesDir(config.run_dir);
    w.runner = std::make_unique<EpisodeRunner>(catalog, options);
    const std::string gl = w.runner->GlRenderer(*job.task);
    std::lock_guard<std::mutex> lock(mutex);
    const runs::RunHeader stored = log.header();
    if (stored.context.replan_steps && *stored.context.replan_steps != options.replan_steps) {
      const std::string used = std::to_string(*stored.context.replan_steps);
      throw std::runtime_error("the run in " + config.run_dir + " used replan_steps " + used +
                               ", the policy now gives " + std::to_string(options.replan_steps) +
                               "; use another --run-dir or --replan-steps " + used);
    }
    // Every connection (and reconnection) must be the policy the run was
    // started with.
    const runs::PolicyIdentity identity = IdentityOf(config.policy, w.info);
    if (!stored.identity) {
      log.UpdateHeader([&](runs::RunHeader& h) { h.identity = identity; });
    } else if (stored.identity->digest != identity.digest) {
      const std::vector<std::string> differences =
          runs::JsonDifferences(stored.identity->Content(), identity.Content(), "identity");
      const std::string listed = "\n  " + common::Join(differences, "\n  ");
      if (!config.allow_policy_change) {
        throw PolicyChanged("the policy is not the one the run in " + config.run_dir +
                            " was made with (the run vs now):" + listed +
                            "\nuse another --run-dir, or --allow-policy-change to go on and "
                            "record the change in run.json");
      }
      const int before = static_cast<int>(runs::ReadRunFolder(config.run_dir).records.size());
      log.UpdateHeader([&](runs::RunHeader& h) {
        h.identity_changes.push_back(
            {UtcNow(), stored.identity->digest, identity.digest, differences, before});
        h.identity = identity;
      });
      progress.Message(config.command + ": warning: the policy changed (--allow-policy-change; " +
                       "recorded in run.json identity_changes):" + listed);
    }
    if (!context_written) {
      const policies::PolicyInfo& info = w.info;
      log.UpdateHeader([&](runs::RunHeader& h) {
        runs::RunContext& context = h.context;
        if (!context.replan_steps) {
          context.replan_steps = options.replan_steps;
          context.policy = PolicyInfoJson(info);
          context.gl_renderer = gl;
          context.protocol = info.protocol;
        }
        if (resumed) context.resumed_at.push_back(UtcNow());
      });
      context_written = true;
      progress.Message(config.command + ": policy " + info.name + " (" + info.protocol +
                       "), replan_steps " + std::to_string(options.replan_steps) +
                       (config.replan_steps > 0 ? " (--replan-steps)"
                        : info.replan_steps     ? " (declared by the policy)"
                                                : " (default)"));
    }
  };
  const auto run_episode = [&](int worker_index, size_t item) {
    Worker& w = workers[static_cast<size_t>(worker_index)];
    const EpisodeJob& job = todo[item];
    runs::EpisodeRecord record;
    try {
      if (!w.runner) start_policy(w, job);
      record = w.runner->Run(*w.policy, w.info, job);
    } catch (const policies::PolicyError& e) {
      record = UnstartedRecord(job, e);
      w.policy.reset();  // start over with a fresh connection next time
      w.runner.reset();
    } catch (const PolicyChanged&) {
      stop = true;
      throw;
    } catch (const std::exception& e) {
      stop = true;
      throw std::runtime_error(job.task->id.ToString() + " episode " + std::to_string(job.episode) +
                               ": " + e.what());
    }
    log.Append(record);
    std::lock_guard<std::mutex> lock(mutex);
    ++result.episodes_run;
    const bool error = record.outcome == runs::Outcome::kError;
    successes += record.outcome == runs::Outcome::kSuccess;
    if (static_cast<int>(first_outcomes.size()) < config.fail_fast) {
      first_outcomes.push_back(error ? record.reason : "");
    }
    if (error) {
      ++result.errors;
      const std::string& reason = record.reason;
      progress.Message(config.command + ": " + job.task->id.ToString() + " episode " +
                       std::to_string(job.episode) + ": error " + reason + ":\n" +
                       Indented(record.detail));
      const bool stops_run = reason == "connect_failed" || reason == "handshake_invalid";
      const bool fails_fast = config.fail_fast > 0 &&
                              static_cast<int>(first_outcomes.size()) == config.fail_fast &&
                              policies::FailsFast(reason) &&
                              std::all_of(first_outcomes.begin(), first_outcomes.end(),
                                          [&](const std::string& r) { return r == reason; });
      if (!result.stopped && (stops_run || fails_fast || config.on_error == "stop")) {
        stop = true;
        result.stopped = true;
        const std::string policy_fault =
            policies::IsProtocolError(reason)
                ? "the policy does not follow the protocol (docs/policies.md, Errors)"
                : "the policy raised each time (its traceback is above)";
        result.stop_reason =
            stops_run ? reason + " (the policy cannot be reached or refused the protocol)"
            : fails_fast
                ? "the first " + std::to_string(config.fail_fast) + " episodes all ended in " +
                      reason + ": " + policy_fault +
                      "; fix it and run the same command again (--fail-fast 0 never stops)"
                : "--on-error stop";
      }
    }
    progress.Update(
        static_cast<std::size_t>(result.episodes_run),
        std::to_string(successes) + " success, " + std::to_string(result.errors) + " errors");
  };
  try {
    common::ParallelFor(todo.size(), config.jobs, run_episode, &stop);
  } catch (...) {
    progress.Finish();
    throw;
  }
  progress.Finish();
  if (result.stopped) {
    std::fprintf(stderr, "%s: stopped after %d episodes: %s\n", config.command.c_str(),
                 result.episodes_run, result.stop_reason.c_str());
  }
  // The exit code and the table come from the folder as it now stands.
  const runs::RunFolder run = runs::ReadRunFolder(config.run_dir);
  std::set<std::string> recorded;
  for (const runs::EpisodeRecord& r : run.records) recorded.insert(r.Key());
  for (const EpisodeJob& job : plan) {
    if (!recorded.count(runs::EpisodeKey(job.task->id.ToString(), job.episode))) {
      ++result.folder_missing;
    }
  }
  result.folder_errors = run.errors();
  PrintRunSummary("wiser " + config.command + "  " + config.label + "  (" +
                      std::to_string(run.records.size()) + " of " + std::to_string(plan.size()) +
                      " planned episodes in " + config.run_dir + ")",
                  run.records);
  if (result.folder_errors > 0) {
    std::fprintf(stderr, "%s: %d episodes in %s ended in error; %s\n", config.command.c_str(),
                 result.folder_errors, config.run_dir.c_str(),
                 config.retry_errors ? "running the same command again runs them again"
                                     : "kept (--retry-errors=false)");
  }
  return result;
}

}  // namespace wiser::benchmark
