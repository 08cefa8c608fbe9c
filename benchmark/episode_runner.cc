#include "benchmark/episode_runner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "benchmark/observation_renderer.h"
#include "common/file_io.h"
#include "common/stopwatch.h"
#include "common/text.h"
#include "tasks/rollout.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

namespace fs = std::filesystem;
using common::Stopwatch;

cv::Mat ToBgr(const scenes::ImageRgb8& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

void WriteJpeg(const std::string& path, const scenes::ImageRgb8& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".jpg", ToBgr(image), bytes, {cv::IMWRITE_JPEG_QUALITY, 90})) {
    throw std::runtime_error("cannot encode JPEG for '" + path + "'");
  }
  common::WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

// An MP4 of the main camera, written under a temporary name and renamed when
// complete.
class Video {
 public:
  Video(const std::string& path, int width, int height) : path_(path) {
    temp_ =
        (fs::path(path).parent_path() / (".part-" + fs::path(path).filename().string())).string();
    // H.264 plays in every browser; MPEG-4 part 2 is the fallback where
    // OpenCV's FFmpeg has no H.264 encoder.
    for (const int fourcc : {cv::VideoWriter::fourcc('a', 'v', 'c', '1'),
                             cv::VideoWriter::fourcc('m', 'p', '4', 'v')}) {
      writer_.open(temp_, fourcc, scenes::kControlHz, cv::Size(width, height));
      if (writer_.isOpened()) break;
    }
    if (!writer_.isOpened()) {
      throw std::runtime_error("cannot open video '" + temp_ +
                               "' for writing (OpenCV without an MP4 encoder?)");
    }
  }
  void Add(const scenes::ImageRgb8& frame) { writer_.write(ToBgr(frame)); }
  void Finish() {
    writer_.release();
    common::CommitTemporaryFile(temp_, path_);
  }
  ~Video() {
    if (writer_.isOpened()) {
      writer_.release();
      std::error_code ec;
      fs::remove(temp_, ec);
    }
  }

 private:
  std::string path_, temp_;
  cv::VideoWriter writer_;
};

std::string FlagString(const std::vector<tasks::StepMetrics>& steps,
                       bool tasks::StepMetrics::*flag) {
  std::string s;
  s.reserve(steps.size());
  for (const auto& m : steps) s.push_back(m.*flag ? '1' : '0');
  return s;
}

// The policy as a rollout's action source, and the observer that renders its
// observations (at query steps, and at every step for a video) and records
// the executed actions and the queries into the episode record.
class PolicyActions : public tasks::ActionSource, public tasks::RolloutObserver {
 public:
  PolicyActions(policies::Policy& policy, const policies::PolicyInfo& info,
                const policies::EpisodeContext& context, const scenes::World& world,
                scenes::Renderer& renderer, const RunnerOptions& options, Video* video,
                runs::EpisodeRecord* record)
      : policy_(policy),
        context_(context),
        options_(options),
        video_(video),
        record_(*record),
        world_(world),
        observations_(world, renderer, info.observations, options.point_cloud) {}

  void Begin(const scenes::JointVector&, const scenes::Simulation&) override {
    const Stopwatch t;
    policy_.BeginEpisode(context_);
    policy_s_ += t.seconds();
  }

  void BeforeStep(int step, bool query, const scenes::Simulation& sim) override {
    if (!video_ && !query) return;
    frame_ = RenderMain(sim, query);
    if (step == 0) first_rgb_ = frame_.rgb;
    if (video_) video_->Add(frame_.rgb);
  }

  std::vector<std::vector<double>> Next(int step, int max_rows,
                                        const scenes::Simulation& sim) override;

  void OnStepFailed(int step, const std::exception& error) override {
    throw policies::PolicyError(policies::ErrorReason::kSimulationFailed,
                                "step " + std::to_string(step) + ": " + error.what());
  }

  void AfterControlStep(int, const std::vector<double>& mode_action,
                        const tasks::ConvertedAction& executed, const scenes::Simulation&,
                        const tasks::StepMetrics&) override {
    std::array<double, runs::kRecordActionSize> row{};
    std::copy(executed.joint_action.begin(), executed.joint_action.end(), row.begin());
    record_.actions.push_back(row);
    if (options_.control_mode != tasks::ControlMode::kPdJointPos) {
      record_.mode_actions.push_back(mode_action);
      record_.ik_failures = record_.ik_failures.value_or(0) + (executed.ik_failed ? 1 : 0);
    }
    if (!executed.clipped.empty()) {
      if (!record_.clamped) record_.clamped = runs::ClampCounts{};
      ++record_.clamped->rows;
      for (const int c : executed.clipped) ++record_.clamped->entries[static_cast<size_t>(c)];
    }
  }

  // The main camera; with depth and segmentation as the policy asked when
  // `extras`.
  scenes::RenderOutput RenderMain(const scenes::Simulation& sim, bool extras) {
    return observations_.RenderMain(sim, extras);
  }

  const scenes::ImageRgb8& first_rgb() const { return first_rgb_; }
  double policy_seconds() const { return policy_s_; }
  double render_seconds() const { return observations_.render_seconds(); }

 private:
  policies::Policy& policy_;
  const policies::EpisodeContext& context_;
  const RunnerOptions& options_;
  Video* video_;
  runs::EpisodeRecord& record_;
  const scenes::World& world_;
  ObservationRenderer observations_;
  scenes::RenderOutput frame_;  // main camera before the current step
  scenes::ImageRgb8 first_rgb_;
  double policy_s_ = 0;
};

std::vector<std::vector<double>> PolicyActions::Next(int step, int max_rows,
                                                     const scenes::Simulation& sim) {
  using policies::ErrorReason;
  using policies::PolicyError;
  // frame_ is rendered again before the next query; its pixels move into the
  // observation.
  const policies::Observation obs =
      observations_.Observe(step, &context_, sim, std::move(frame_), first_rgb_);
  const Stopwatch t_policy;
  policies::ActionChunk chunk = policy_.Infer(obs);
  policy_s_ += t_policy.seconds();
  const int rows = static_cast<int>(chunk.actions.size());
  const int n = std::min({options_.replan_steps, rows, max_rows});
  runs::QueryRecord q;
  q.step = step;
  q.rows = rows;
  q.latency_ms = chunk.latency_ms;
  if (!chunk.timing.empty()) q.timing = chunk.timing;
  record_.queries.push_back(std::move(q));
  const size_t width =
      static_cast<size_t>(tasks::ActionSize(options_.control_mode, world_.robot()));
  for (int r = 0; r < n; ++r) {
    if (chunk.actions[r].size() != width) {
      throw PolicyError(
          ErrorReason::kBadShape,
          "action row " + std::to_string(r) + " (step " + std::to_string(step + r) + ") has " +
              std::to_string(chunk.actions[r].size()) + " numbers; control mode " +
              tasks::ControlModeName(options_.control_mode) + " takes " + std::to_string(width));
    }
    for (size_t c = 0; c < width; ++c) {
      if (!std::isfinite(chunk.actions[r][c])) {
        throw PolicyError(ErrorReason::kNonFiniteAction,
                          "action row " + std::to_string(r) + " (step " + std::to_string(step + r) +
                              ") column " + std::to_string(c) + " is " +
                              std::to_string(chunk.actions[r][c]) + "; actions must be finite");
      }
    }
  }
  chunk.actions.resize(n);
  return std::move(chunk.actions);
}

}  // namespace

runs::EpisodeRecord EpisodeRecordHeader(const EpisodeJob& job) {
  const tasks::Task& t = *job.task;
  runs::EpisodeRecord r;
  r.task_id = t.id.ToString();
  r.split = tasks::SplitName(t.id.split);
  r.category = t.id.category;
  r.index = t.id.index;
  r.episode = job.episode;
  r.plan_index = job.plan_index;
  r.seed = job.seed;
  r.attempt = job.attempt;
  r.instruction = t.instruction;
  r.cube_by_colour = t.cube_by_colour;
  r.picture_literal = t.picture_literal;
  return r;
}

std::string EpisodeStem(const tasks::TaskId& id, int episode) {
  return runs::EpisodeStem(tasks::SplitName(id.split), id.category, id.index, episode);
}

runs::Outcome OutcomeOf(const tasks::EpisodeMetrics& metrics, bool errored) {
  if (errored) return runs::Outcome::kError;
  return metrics.success ? runs::Outcome::kSuccess : runs::Outcome::kFailure;
}

runs::RecordMetrics RecordMetricsOf(const tasks::EpisodeMetrics& m, const scenes::Simulation& sim) {
  static_assert(scenes::kNumCubes == runs::kRecordCubes);
  runs::RecordMetrics r;
  r.grasp = m.grasp;
  r.reach = m.reach;
  r.success = m.success;
  r.has_diagnostics = true;
  r.success_once = m.success_once;
  r.first_grasp_step = m.first_grasp_step;
  r.held_cube_end = m.held_cube_end;
  r.cube_nearest_picture = m.cube_nearest_picture;
  r.tcp_nearest_picture = m.tcp_nearest_picture;
  r.cube_to_goal_m = m.cube_to_goal_m;
  r.tcp_to_goal_m = m.tcp_to_goal_m;
  const auto poses = sim.CubePoses();
  for (int c = 0; c < scenes::kNumCubes; ++c) {
    r.cubes_moved_m[c] = (poses[c].translation() - scenes::CubeRestPosition(c)).norm();
  }
  r.steps = m.steps;
  r.grasp_flags = FlagString(m.per_step, &tasks::StepMetrics::grasp);
  r.reach_flags = FlagString(m.per_step, &tasks::StepMetrics::reach);
  r.success_flags = FlagString(m.per_step, &tasks::StepMetrics::success);
  return r;
}

struct EpisodeRunner::Impl {
  const tasks::Catalog* catalog = nullptr;
  RunnerOptions options;
  const tasks::Scene* scene = nullptr;
  std::shared_ptr<const scenes::World> world;
  std::unique_ptr<scenes::Simulation> sim;
  std::unique_ptr<scenes::Renderer> renderer;
};

EpisodeRunner::EpisodeRunner(const tasks::Catalog& catalog, RunnerOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->catalog = &catalog;
  impl_->options = std::move(options);
  if (impl_->options.replan_steps < 1) {
    throw std::invalid_argument("runner: replan_steps must be >= 1, got " +
                                std::to_string(impl_->options.replan_steps));
  }
}

EpisodeRunner::~EpisodeRunner() = default;

void EpisodeRunner::UseScene(const tasks::Task& task) {
  const tasks::Scene& scene = impl_->catalog->Find(task.id.split, task.id.category);
  if (impl_->scene == &scene) return;
  impl_->renderer.reset();
  impl_->sim.reset();
  impl_->world.reset();
  tasks::WorldOptions world_options;
  world_options.picture_cache = impl_->options.picture_cache;
  world_options.physics = scenes::PhysicsOptions::ForVersion(impl_->options.physics_version);
  world_options.wrist_size = impl_->options.wrist_size;
  world_options.robot = impl_->options.robot;
  impl_->world = tasks::BuildWorld(scene, world_options);
  impl_->sim = std::make_unique<scenes::Simulation>(impl_->world);
  impl_->renderer = std::make_unique<scenes::Renderer>(impl_->world->visuals());
  impl_->scene = &scene;
}

std::string EpisodeRunner::ClampText(const runs::ClampCounts& clamped, int rows) const {
  const auto rows_text = [](int n) { return std::to_string(n) + (n == 1 ? " row" : " rows"); };
  std::string text = std::to_string(clamped.rows) + " of " + std::to_string(rows) +
                     " action rows were out of range and clamped:";
  const char* separator = " ";
  const tasks::ControlMode mode = impl_->options.control_mode;
  const auto mode_bounds = tasks::ActionBounds(mode, *impl_->world);
  for (int c = 0; c < tasks::ActionSize(mode, impl_->world->robot()); ++c) {
    const int n = clamped.entries[static_cast<size_t>(c)];
    if (n == 0) continue;
    const std::array<double, 2> range = mode_bounds[static_cast<size_t>(c)];
    char bounds[64];
    std::snprintf(bounds, sizeof bounds, "[%.5g, %.5g]", range[0], range[1]);
    text += separator;
    if (mode != tasks::ControlMode::kPdJointPos) {
      text += std::string(tasks::ControlModeName(mode)) + " entry " +
              tasks::ActionEntryName(mode, *impl_->world, c) + " (valid " + bounds + ")";
    } else if (c == impl_->world->robot().arm_joints) {
      text += std::string("gripper (valid ") + bounds + ")";
    } else {
      text += "joint " + std::to_string(c + 1) + " (" +
              impl_->world->joints()[static_cast<size_t>(c)].name + ", valid " + bounds + " rad)";
    }
    text += " in " + rows_text(n);
    separator = ", ";
  }
  return text;
}

std::string EpisodeRunner::GlRenderer(const tasks::Task& any_task) {
  if (!impl_->renderer) UseScene(any_task);
  return impl_->renderer->GlRenderer() + " / " + impl_->renderer->GlVersion();
}

runs::EpisodeRecord EpisodeRunner::Run(policies::Policy& policy, const policies::PolicyInfo& info,
                                       const EpisodeJob& job) {
  const tasks::Task& task = *job.task;
  UseScene(task);
  const RunnerOptions& opt = impl_->options;
  scenes::Simulation& sim = *impl_->sim;
  const scenes::World& world = *impl_->world;

  const Stopwatch episode_time;
  const scenes::JointVector start = world.robot().reset;
  policies::EpisodeContext context;
  context.task = &task;
  context.episode = job.episode;
  context.seed = job.seed;
  context.sim = &sim;
  context.world = impl_->world;

  std::unique_ptr<Video> video;
  const std::string stem = EpisodeStem(task.id, job.episode);
  if (!opt.video_dir.empty()) {
    fs::create_directories(opt.video_dir);
    video = std::make_unique<Video>((fs::path(opt.video_dir) / (stem + ".mp4")).string(),
                                    world.main_camera().width, world.main_camera().height);
  }

  runs::EpisodeRecord record = EpisodeRecordHeader(job);
  PolicyActions actions(policy, info, context, world, *impl_->renderer, opt, video.get(), &record);
  tasks::Rollout rollout(sim, task.id.cube_slot(), task.id.picture_slot(), opt.control_mode);
  bool errored = false;
  try {
    rollout.Run(start, opt.episode_steps, actions, {&actions});
  } catch (const policies::PolicyError& e) {
    errored = true;
    record.reason = policies::ErrorReasonName(e.reason());
    record.detail = e.what();
  }
  record.outcome = OutcomeOf(rollout.metrics(), errored);
  policy.EndEpisode(errored);
  scenes::ImageRgb8 last_rgb;
  if (video || !opt.frames_dir.empty()) last_rgb = actions.RenderMain(sim, false).rgb;
  if (video) {
    video->Add(last_rgb);
    video->Finish();
  }
  if (!opt.frames_dir.empty()) {
    fs::create_directories(opt.frames_dir);
    if (!actions.first_rgb().data.empty()) {
      WriteJpeg((fs::path(opt.frames_dir) / (stem + "_first.jpg")).string(), actions.first_rgb());
    }
    WriteJpeg((fs::path(opt.frames_dir) / (stem + "_last.jpg")).string(), last_rgb);
  }
  const double wall_s = episode_time.seconds();
  const int steps = static_cast<int>(record.actions.size());
  record.replan_steps = opt.replan_steps;
  record.start_joints = std::vector<double>(start.begin(), start.end());
  record.metrics = RecordMetricsOf(rollout.metrics(), sim);
  record.final_state_hash = common::Hex64(sim.StateHash());
  record.timing = runs::EpisodeTiming{wall_s, actions.policy_seconds(), actions.render_seconds(),
                                      rollout.physics_seconds(), wall_s > 0 ? steps / wall_s : 0.0};
  return record;
}

namespace {

std::string ExactNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// Compares the joint actions a replay executes with the recorded ones.
class JointActionCheck : public tasks::RolloutObserver {
 public:
  explicit JointActionCheck(const runs::EpisodeRecord& record) : record_(record) {}
  void AfterStep(int step, const std::vector<double>& action, const scenes::Simulation&,
                 const tasks::StepMetrics&) override {
    if (!mismatch.empty() || step >= static_cast<int>(record_.actions.size())) return;
    // A recorded row is the action padded with zeros (runs/episode_record.h).
    const auto& recorded = record_.actions[static_cast<size_t>(step)];
    for (size_t c = 0; c < recorded.size(); ++c) {
      if (c >= action.size() ? recorded[c] != 0.0 : action[c] != recorded[c]) {
        mismatch = "actions: step " + std::to_string(step) + " entry " + std::to_string(c) + ": " +
                   (c < action.size() ? ExactNumber(action[c]) : "none") + " (replayed) vs " +
                   ExactNumber(recorded[c]) + " (recorded)";
        return;
      }
    }
  }
  std::string mismatch;

 private:
  const runs::EpisodeRecord& record_;
};

}  // namespace

ReplayedEpisode ReplayRecord(scenes::Simulation& sim, const tasks::Task& task,
                             const runs::EpisodeRecord& record, tasks::ControlMode mode) {
  static_assert(scenes::kActionSize == runs::kRecordActionSize &&
                scenes::kNumJoints == runs::kRecordJoints);
  if (!record.start_joints) {
    throw std::runtime_error("episode " + task.id.ToString() + ": record has no 'start_joints'");
  }
  scenes::JointVector start{};
  std::copy(record.start_joints->begin(), record.start_joints->end(), start.begin());
  std::vector<std::vector<double>> actions;
  actions.reserve(record.actions.size());
  if (mode == tasks::ControlMode::kPdJointPos) {
    const int width = sim.world().robot().action_size();
    for (const auto& a : record.actions) actions.emplace_back(a.begin(), a.begin() + width);
  } else {
    if (record.mode_actions.size() != record.actions.size()) {
      throw std::runtime_error("episode " + task.id.ToString() + ": the run's control mode is " +
                               tasks::ControlModeName(mode) + " but the record holds " +
                               std::to_string(record.mode_actions.size()) + " mode_actions for " +
                               std::to_string(record.actions.size()) + " actions");
    }
    actions = record.mode_actions;
  }
  tasks::FixedActions recorded(std::move(actions));
  tasks::Rollout rollout(sim, task.id.cube_slot(), task.id.picture_slot(), mode);
  JointActionCheck check(record);
  rollout.Run(start, static_cast<int>(record.actions.size()), recorded, {&check});
  return {RecordMetricsOf(rollout.metrics(), sim), common::Hex64(sim.StateHash()), check.mismatch};
}

}  // namespace wiser::benchmark
