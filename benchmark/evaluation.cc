#include "benchmark/evaluation.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/version.hpp>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <msgpack/version.hpp>
#include <mutex>
#include <opencv2/core/version.hpp>

#include "benchmark/progress.h"
#include "benchmark/stop_rule.h"
#include "benchmark/work_selection.h"
#include "common/digest.h"
#include "common/interrupts.h"
#include "common/parallel_for.h"
#include "common/revision.h"
#include "common/text.h"
#include "runs/counts.h"
#include "runs/json_fields.h"
#include "runs/run_folder.h"
#include "scenes/point_cloud/point_cloud.h"
#include "tasks/control_modes.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {

namespace fs = std::filesystem;
namespace {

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
  r.control_mode_flag = c.control_mode;
  r.episode_steps = scenes::kEpisodeSteps;
  r.main_camera = {scenes::kMainCameraWidth, scenes::kMainCameraHeight};
  r.wrist_camera = {c.wrist_size, c.wrist_size};
  r.physics_version = c.physics_version;
  r.robot = c.robot;
  r.shard = c.shard.ToString();
  r.adapter_flags = c.adapter_flags.ToJson();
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
  nlohmann::json j = {{"name", info.name},
          {"protocol", info.protocol},
          {"endpoint", info.endpoint},
          {"metadata", info.metadata},
          {"declared_replan_steps",
           info.replan_steps ? nlohmann::json(*info.replan_steps) : nlohmann::json(nullptr)},
          {"observations", info.observations.ToJson()},
          {"episode_events", info.episode_events},
          {"parameters", info.parameters},
          {"weights", info.weights}};
  // Written only when the policy reads other conventions than wiser's.
  if (!info.adapter.IsIdentity()) {
    j["adapter"] = info.adapter.ToJson();
    j["adapter"]["description"] = info.adapter.Describe();
  }
  return j;
}

// The label of a run without --label: the `policy` its metadata declares,
// else what kind of policy it is.
std::string DefaultRunLabel(const std::string& policy, const nlohmann::json& metadata) {
  if (metadata.is_object() && metadata.contains("policy") && metadata["policy"].is_string() &&
      !metadata["policy"].get<std::string>().empty()) {
    return metadata["policy"].get<std::string>();
  }
  if (policy == "socket") return "socket policy";
  if (policy == "dial-in") return "dial-in policy";
  return policy;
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

// One invocation of a run: the folder's writer, the work, and the workers.
// Each worker keeps its policy (connection) and runner from one episode to
// the next; a policy error drops both so the next episode starts afresh.
class Evaluation {
 public:
  Evaluation(const tasks::Catalog& catalog, const EvaluationConfig& config,
             const policies::PolicyFactory& factory, std::vector<EpisodeJob> plan,
             runs::RunHeader header, common::Interrupts* interrupts)
      : interrupts_(interrupts),
        catalog_(catalog),
        config_(config),
        factory_(factory),
        plan_(std::move(plan)),
        log_(config.run_dir, std::move(header)),
        work_(SelectWork(plan_, log_.existing().records, config.retry_errors)),
        stop_rule_(config.fail_fast, config.on_error == "stop"),
        workers_(static_cast<size_t>(std::max(1, config.jobs))) {
    result_.planned = static_cast<int>(plan_.size());
    result_.episodes_kept = work_.kept;
    result_.episodes_retried = work_.retried;
  }

  EvaluationResult Run();

 private:
  struct Worker {
    std::unique_ptr<policies::Policy> policy;
    std::unique_ptr<EpisodeRunner> runner;
    policies::PolicyInfo info;
  };

  void AnnouncePlan() const;
  void StartPolicy(Worker& w, const EpisodeJob& job, Progress& progress);
  void GuardIdentity(const runs::RunHeader& stored, const policies::PolicyInfo& info,
                     Progress& progress);
  tasks::ControlMode ResolveControlMode(policies::PolicyInfo* info) const;
  void WriteContext(const policies::PolicyInfo& info, int replan_steps, const std::string& gl,
                    Progress& progress);
  void RunOne(int worker_index, size_t item, Progress& progress);
  void Count(const EpisodeJob& job, const runs::EpisodeRecord& record, Progress& progress);
  void Interrupted(int signo);

  common::Interrupts* const interrupts_;  // may be null
  // Held for every write to the folder (a record, run.json), and by the
  // interrupt handler until the process exits: no write is cut short and
  // none starts after it. Taken after mutex_ where both are held.
  std::mutex write_mutex_;
  const tasks::Catalog& catalog_;
  const EvaluationConfig& config_;
  const policies::PolicyFactory& factory_;
  const std::vector<EpisodeJob> plan_;
  runs::RunWriter log_;
  const WorkSelection work_;
  // guards result_, successes_, stop_rule_, context_written_ and the identity
  // checks (one worker at a time reads and updates the header)
  std::mutex mutex_;
  EvaluationResult result_;
  int successes_ = 0;
  StopRule stop_rule_;
  bool context_written_ = false;
  std::atomic<bool> stop_{false};
  std::atomic<bool> clamp_warned_{false};  // the run's first clamped episode was warned about
  std::vector<Worker> workers_;
};

void Evaluation::AnnouncePlan() const {
  std::string held_text =
      std::to_string(work_.kept + work_.retried) + " already in " + config_.run_dir;
  if (work_.retried > 0) {
    held_text += " (" + std::to_string(work_.retried) +
                 " ended in error and run again; --retry-errors=false keeps them)";
  }
  std::fprintf(stderr, "%s: %zu episodes planned (shard %s), %s, %zu to run\n",
               config_.command.c_str(), plan_.size(), config_.shard.ToString().c_str(),
               held_text.c_str(), work_.todo.size());
}

void Evaluation::StartPolicy(Worker& w, const EpisodeJob& job, Progress& progress) {
  if (!w.policy) w.policy = factory_();
  w.info = w.policy->Start();
  RunnerOptions options;
  options.replan_steps = config_.replan_steps > 0 ? config_.replan_steps
                         : w.info.replan_steps    ? *w.info.replan_steps
                                                  : 20;
  options.control_mode = ResolveControlMode(&w.info);
  options.wrist_size = config_.wrist_size;
  options.physics_version = config_.physics_version;
  options.robot = config_.robot;
  options.picture_cache = config_.picture_cache;
  if (config_.videos) options.video_dir = runs::VideosDir(config_.run_dir);
  if (config_.frames) options.frames_dir = runs::FramesDir(config_.run_dir);
  w.runner = std::make_unique<EpisodeRunner>(catalog_, options);
  const std::string gl = w.runner->GlRenderer(*job.task);
  std::lock_guard<std::mutex> lock(mutex_);
  const runs::RunHeader stored = log_.header();
  CheckReplanSteps(stored.context.replan_steps, options.replan_steps, config_.run_dir);
  if (stored.context.replan_steps) {  // a session started the run: its control mode stays
    CheckControlMode(stored.ControlMode(), tasks::ControlModeName(options.control_mode),
                     config_.run_dir);
  }
  GuardIdentity(stored, w.info, progress);
  if (!context_written_) WriteContext(w.info, options.replan_steps, gl, progress);
}

// The control mode of the policy's rows: what it declared (socket policies
// have checked it against --control-mode and applied the flag where it
// declared none), else the flag, else pd_joint_pos. Built-in policies act in
// pd_joint_pos unless they declare otherwise. Sets info->control_mode to
// the result; throws std::runtime_error when the flag contradicts the policy.
tasks::ControlMode Evaluation::ResolveControlMode(policies::PolicyInfo* info) const {
  if (!info->control_mode && info->protocol == "builtin") info->control_mode = "pd_joint_pos";
  if (!config_.control_mode.empty() && info->control_mode &&
      *info->control_mode != config_.control_mode) {
    throw std::runtime_error("--control-mode " + config_.control_mode + ": the policy " +
                             info->name + " acts in " + *info->control_mode +
                             "; drop the flag or give --control-mode " + *info->control_mode);
  }
  if (!info->control_mode) {
    info->control_mode = config_.control_mode.empty() ? "pd_joint_pos" : config_.control_mode;
  }
  return tasks::ParseControlMode(*info->control_mode);
}

// Every connection (and reconnection) must be the policy the run was
// started with.
void Evaluation::GuardIdentity(const runs::RunHeader& stored, const policies::PolicyInfo& info,
                               Progress& progress) {
  const runs::PolicyIdentity identity = IdentityOf(config_.policy, info);
  const IdentityVerdict verdict =
      CheckIdentity(stored.identity, identity, config_.allow_policy_change, config_.run_dir);
  std::lock_guard<std::mutex> write(write_mutex_);
  if (verdict.kind == IdentityVerdict::Kind::kPin) {
    log_.UpdateHeader([&](runs::RunHeader& h) { h.identity = identity; });
  } else if (verdict.kind == IdentityVerdict::Kind::kChange) {
    const int before = static_cast<int>(runs::ReadRunFolder(config_.run_dir).records.size());
    log_.UpdateHeader([&](runs::RunHeader& h) {
      h.identity_changes.push_back(
          {UtcNow(), stored.identity->digest, identity.digest, verdict.differences, before});
      h.identity = identity;
    });
    progress.Message(
        config_.command + ": warning: the policy changed (--allow-policy-change; " +
        "recorded in run.json identity_changes):" + ListedDifferences(verdict.differences));
  }
}

// The first connection of this session completes the context: what the
// first session resolved, and the date of each resume.
void Evaluation::WriteContext(const policies::PolicyInfo& info, int replan_steps,
                              const std::string& gl, Progress& progress) {
  const bool resumed = log_.resumed();
  std::lock_guard<std::mutex> write(write_mutex_);
  log_.UpdateHeader([&](runs::RunHeader& h) {
    runs::RunContext& context = h.context;
    if (h.config.label.empty()) h.config.label = DefaultRunLabel(config_.policy, info.metadata);
    if (!context.replan_steps) {
      context.replan_steps = replan_steps;
      context.control_mode = info.control_mode.value_or("pd_joint_pos");
      context.policy = PolicyInfoJson(info);
      context.gl_renderer = gl;
      context.protocol = info.protocol;
    }
    if (resumed) context.resumed_at.push_back(UtcNow());
  });
  context_written_ = true;
  progress.Message(config_.command + ": policy " + info.name + " (" + info.protocol +
                   "), replan_steps " + std::to_string(replan_steps) +
                   (config_.replan_steps > 0 ? " (--replan-steps)"
                    : info.replan_steps      ? " (declared by the policy)"
                                             : " (default)"));
}

void Evaluation::RunOne(int worker_index, size_t item, Progress& progress) {
  Worker& w = workers_[static_cast<size_t>(worker_index)];
  const EpisodeJob& job = work_.todo[item];
  runs::EpisodeRecord record;
  try {
    if (!w.runner) StartPolicy(w, job, progress);
    record = w.runner->Run(*w.policy, w.info, job);
  } catch (const policies::PolicyError& e) {
    record = UnstartedRecord(job, e);
    w.policy.reset();  // start over with a fresh connection next time
    w.runner.reset();
  } catch (const PolicyChanged&) {
    stop_ = true;
    throw;
  } catch (const std::exception& e) {
    stop_ = true;
    throw std::runtime_error(job.task->id.ToString() + " episode " + std::to_string(job.episode) +
                             ": " + e.what());
  }
  {
    std::lock_guard<std::mutex> write(write_mutex_);
    log_.Append(record);
  }
  if (record.clamped && w.runner && !clamp_warned_.exchange(true)) {
    progress.Message(config_.command + ": warning: " + job.task->id.ToString() + " episode " +
                     std::to_string(job.episode) + ": " +
                     w.runner->ClampText(*record.clamped, static_cast<int>(record.actions.size())) +
                     " (actions are 7 arm joint targets in rad, then the gripper in [-1, 1]; "
                     "later episodes are counted in the report, not warned about)");
  }
  Count(job, record, progress);
}

// On the interrupt watcher's thread; the process exits when this returns.
// Reads the counts from the folder: mutex_ may be held by a worker that waits
// for write_mutex_.
void Evaluation::Interrupted(int signo) {
  std::lock_guard<std::mutex> write(write_mutex_);
  std::string recorded;
  try {
    const runs::RunFolder run = runs::ReadRunFolder(config_.run_dir);
    recorded = std::to_string(plan_.size() - CountMissing(plan_, run.records));
  } catch (const std::exception& e) {
    recorded = "(unknown: " + std::string(e.what()) + ")";
  }
  std::fprintf(stderr,
               "\n%s: interrupted by %s: %s of %zu planned episodes are recorded in %s (the "
               "episodes under way are not)\n%s: %s\n",
               config_.command.c_str(), common::Interrupts::SignalName(signo), recorded.c_str(),
               plan_.size(), config_.run_dir.c_str(), config_.command.c_str(),
               ResumeHint(config_).c_str());
}

// Counts an appended record, reports an error, and applies the stop rule.
void Evaluation::Count(const EpisodeJob& job, const runs::EpisodeRecord& record,
                       Progress& progress) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++result_.episodes_run;
  successes_ += record.outcome == runs::Outcome::kSuccess;
  if (record.outcome == runs::Outcome::kError) {
    ++result_.errors;
    progress.Message(config_.command + ": " + job.task->id.ToString() + " episode " +
                     std::to_string(job.episode) + ": error " + record.reason + ":\n" +
                     Indented(record.detail));
  }
  if (const auto reason = stop_rule_.Observe(record.outcome, record.reason)) {
    stop_ = true;
    result_.stopped = true;
    result_.stop_reason = *reason;
  }
  progress.Update(
      static_cast<std::size_t>(result_.episodes_run),
      std::to_string(successes_) + " success, " + std::to_string(result_.errors) + " errors");
}

EvaluationResult Evaluation::Run() {
  // Cleared on every way out, before this object goes (SetHandler waits for a
  // handler under way).
  struct HandlerScope {
    common::Interrupts* interrupts;
    ~HandlerScope() {
      if (interrupts != nullptr) interrupts->SetHandler(nullptr);
    }
  } scope{interrupts_};
  if (interrupts_ != nullptr) {
    interrupts_->SetHandler([this](int signo) { Interrupted(signo); });
  }
  AnnouncePlan();
  Progress progress(config_.command, plan_.size(), plan_.size() - work_.todo.size());
  try {
    common::ParallelFor(
        work_.todo.size(), config_.jobs,
        [&](int worker, size_t item) { RunOne(worker, item, progress); }, &stop_);
  } catch (...) {
    progress.Finish();
    throw;
  }
  progress.Finish();
  if (result_.stopped) {
    std::fprintf(stderr, "%s: stopped after %d episodes: %s\n", config_.command.c_str(),
                 result_.episodes_run, result_.stop_reason.c_str());
  }
  // The exit code and the table come from the folder as it now stands.
  runs::RunFolder run = runs::ReadRunFolder(config_.run_dir);
  result_.folder_missing = CountMissing(plan_, run.records);
  result_.folder_errors = run.errors();
  result_.records = std::move(run.records);
  result_.label = run.header.config.label;
  result_.control_mode = run.header.ControlMode();
  return result_;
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

EvaluationResult RunEvaluation(const tasks::Catalog& catalog, const EvaluationConfig& config,
                               const policies::PolicyFactory& factory,
                               common::Interrupts* interrupts) {
  std::vector<EpisodeJob> plan = PlanEpisodes(catalog, config);
  if (plan.empty()) throw std::invalid_argument("no episode to run: the selection is empty");
  runs::RunHeader header;
  header.config = RunConfigOf(catalog, config);
  // Without --label a resume keeps the folder's label (the default the first
  // connection chose, or the fixed one of older builds), so the configs match.
  if (config.label.empty() && fs::exists(runs::HeaderPath(config.run_dir))) {
    header.config.label = runs::ReadRunFolder(config.run_dir).header.config.label;
  }
  header.operational = RunOperationalOf(config);
  header.context = BuildContext(config.command_line);
  header.context.robot_urdf_sha256 =
      common::FileSha256Digest(scenes::RobotByName(config.robot).urdf_path);
  header.context.planned_episodes = static_cast<int>(plan.size());
  Evaluation evaluation(catalog, config, factory, std::move(plan), std::move(header), interrupts);
  return evaluation.Run();
}

std::string ResumeHint(const EvaluationConfig& config) {
  return "resume with: " + common::ShellQuoted(config.command_line);
}

}  // namespace wiser::benchmark
