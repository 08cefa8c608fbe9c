#include "benchmark/episode_runner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/file_io.h"
#include "common/stopwatch.h"
#include "common/text.h"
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
  scenes::SceneDescription description = tasks::DescribeScene(scene, impl_->options.picture_cache);
  description.wrist_width = description.wrist_height = impl_->options.wrist_size;
  description.physics = scenes::PhysicsOptions::ForVersion(impl_->options.physics_version);
  impl_->world = scenes::World::Build(description);
  impl_->sim = std::make_unique<scenes::Simulation>(impl_->world);
  impl_->renderer = std::make_unique<scenes::Renderer>(impl_->world->visuals());
  impl_->scene = &scene;
}

std::string EpisodeRunner::GlRenderer(const tasks::Task& any_task) {
  if (!impl_->renderer) UseScene(any_task);
  return impl_->renderer->GlRenderer() + " / " + impl_->renderer->GlVersion();
}

runs::EpisodeRecord EpisodeRunner::Run(policies::Policy& policy, const policies::PolicyInfo& info,
                                       const EpisodeJob& job) {
  using policies::ErrorReason;
  using policies::PolicyError;
  const tasks::Task& task = *job.task;
  UseScene(task);
  const RunnerOptions& opt = impl_->options;
  scenes::Simulation& sim = *impl_->sim;
  scenes::Renderer& renderer = *impl_->renderer;
  const scenes::World& world = *impl_->world;
  const scenes::CameraSpec main = world.main_camera(), wrist = world.wrist_camera();
  const Eigen::Isometry3d X_WMain = world.X_WMainCamera();
  const policies::ObservationRequest& want = info.observations;

  const Stopwatch episode_time;
  const scenes::JointVector start(scenes::kResetJoints);
  sim.Reset(start);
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
                                    main.width, main.height);
  }

  tasks::EpisodeMetricsAccumulator metrics(task.id.cube_slot(), task.id.picture_slot());
  runs::EpisodeRecord record = EpisodeRecordHeader(job);
  bool errored = false;
  double policy_s = 0, render_s = 0, physics_s = 0;
  scenes::ImageRgb8 first_rgb, last_rgb;

  const auto render_main = [&](bool extras) {
    const Stopwatch t;
    scenes::RenderRequest request;
    request.depth = extras && (want.depth || want.point_cloud);
    request.segmentation = extras && want.segmentation;
    scenes::RenderOutput out = renderer.Render(main, X_WMain, sim.VisualPoses(), request);
    render_s += t.seconds();
    return out;
  };

  try {
    {
      const Stopwatch t;
      policy.BeginEpisode(context);
      policy_s += t.seconds();
    }
    int step = 0;
    std::vector<std::vector<double>> pending;  // rows of the current chunk still to execute
    scenes::RenderOutput frame;                // main camera before the current step
    bool have_frame = false;
    while (step < opt.episode_steps) {
      const bool query = pending.empty();
      if (video || query) {
        frame = render_main(query);
        have_frame = true;
        if (step == 0) first_rgb = frame.rgb;
        if (video) video->Add(frame.rgb);
      }
      if (query) {
        policies::Observation obs;
        obs.step = step;
        obs.episode = &context;
        const scenes::RobotObservation robot = sim.Robot();
        obs.joint_positions = robot.q;
        obs.X_WTcp = robot.X_WTcp;
        obs.main_rgb = frame.rgb;
        obs.main_depth = std::move(frame.depth);
        obs.main_segmentation = std::move(frame.segmentation);
        if (want.first_image) obs.first_rgb = first_rgb;
        const Stopwatch t;
        if (want.wrist_image) {
          obs.wrist_rgb = renderer.Render(wrist, sim.WristCameraPose(), sim.VisualPoses(), {}).rgb;
        }
        if (want.point_cloud) {
          obs.point_cloud = scenes::BuildPointCloud(obs.main_depth, &obs.main_rgb, main, X_WMain,
                                                    opt.point_cloud);
        }
        render_s += t.seconds();
        const Stopwatch t_policy;
        policies::ActionChunk chunk = policy.Infer(obs);
        policy_s += t_policy.seconds();
        const int rows = static_cast<int>(chunk.actions.size());
        const int n = std::min({opt.replan_steps, rows, opt.episode_steps - step});
        runs::QueryRecord q;
        q.step = step;
        q.rows = rows;
        q.latency_ms = chunk.latency_ms;
        if (!chunk.timing.empty()) q.timing = chunk.timing;
        record.queries.push_back(std::move(q));
        for (int r = 0; r < n; ++r) {
          for (int c = 0; c < scenes::kActionSize; ++c) {
            if (!std::isfinite(chunk.actions[r][c])) {
              throw PolicyError(ErrorReason::kNonFiniteAction,
                                "action row " + std::to_string(r) + " (step " +
                                    std::to_string(step + r) + ") column " + std::to_string(c) +
                                    " is " + std::to_string(chunk.actions[r][c]) +
                                    "; actions must be finite");
            }
          }
        }
        pending.assign(chunk.actions.begin(), chunk.actions.begin() + n);
        std::reverse(pending.begin(), pending.end());  // pop from the back
      }
      const std::vector<double> action = std::move(pending.back());
      pending.pop_back();
      const Stopwatch t;
      try {
        sim.Step(action);
      } catch (const std::exception& e) {
        throw PolicyError(ErrorReason::kSimulationFailed,
                          "step " + std::to_string(step) + ": " + e.what());
      }
      metrics.Add(tasks::MetricInputFrom(sim));
      physics_s += t.seconds();
      std::array<double, runs::kRecordActionSize> row{};
      std::copy(action.begin(), action.end(), row.begin());
      record.actions.push_back(row);
      ++step;
      (void)have_frame;
    }
    record.outcome = metrics.result().success ? runs::Outcome::kSuccess : runs::Outcome::kFailure;
  } catch (const PolicyError& e) {
    errored = true;
    record.outcome = runs::Outcome::kError;
    record.reason = policies::ErrorReasonName(e.reason());
    record.detail = e.what();
  }
  policy.EndEpisode(errored);
  if (video || !opt.frames_dir.empty()) last_rgb = render_main(false).rgb;
  if (video) {
    video->Add(last_rgb);
    video->Finish();
  }
  if (!opt.frames_dir.empty()) {
    fs::create_directories(opt.frames_dir);
    if (!first_rgb.data.empty()) {
      WriteJpeg((fs::path(opt.frames_dir) / (stem + "_first.jpg")).string(), first_rgb);
    }
    WriteJpeg((fs::path(opt.frames_dir) / (stem + "_last.jpg")).string(), last_rgb);
  }
  const double wall_s = episode_time.seconds();
  const int steps = static_cast<int>(record.actions.size());
  record.replan_steps = opt.replan_steps;
  record.start_joints = std::vector<double>(start.begin(), start.end());
  record.metrics = RecordMetricsOf(metrics.result(), sim);
  record.final_state_hash = common::Hex64(sim.StateHash());
  record.timing =
      runs::EpisodeTiming{wall_s, policy_s, render_s, physics_s, wall_s > 0 ? steps / wall_s : 0.0};
  return record;
}

ReplayedEpisode ReplayRecord(scenes::Simulation& sim, const tasks::Task& task,
                             const runs::EpisodeRecord& record) {
  static_assert(scenes::kActionSize == runs::kRecordActionSize &&
                scenes::kNumJoints == runs::kRecordJoints);
  if (!record.start_joints) {
    throw std::runtime_error("episode " + task.id.ToString() + ": record has no 'start_joints'");
  }
  scenes::JointVector start{};
  std::copy(record.start_joints->begin(), record.start_joints->end(), start.begin());
  sim.Reset(start);
  tasks::EpisodeMetricsAccumulator metrics(task.id.cube_slot(), task.id.picture_slot());
  for (const auto& a : record.actions) {
    sim.Step(std::vector<double>(a.begin(), a.end()));
    metrics.Add(tasks::MetricInputFrom(sim));
  }
  return {RecordMetricsOf(metrics.result(), sim), common::Hex64(sim.StateHash())};
}

}  // namespace wiser::benchmark
