#include "benchmark/episode_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "scenes/atomic_file.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string Hex64(std::uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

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
  scenes::WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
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
    scenes::CommitTemporaryFile(temp_, path_);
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

nlohmann::json JointsJson(const scenes::JointVector& q) {
  return nlohmann::json(std::vector<double>(q.begin(), q.end()));
}

std::string FlagString(const std::vector<tasks::StepMetrics>& steps,
                       bool tasks::StepMetrics::*flag) {
  std::string s;
  s.reserve(steps.size());
  for (const auto& m : steps) s.push_back(m.*flag ? '1' : '0');
  return s;
}

}  // namespace

nlohmann::json EpisodeRecordHeader(const EpisodeJob& job) {
  const tasks::Task& t = *job.task;
  return {{"task_id", t.id.ToString()},
          {"split", tasks::SplitName(t.id.split)},
          {"category", t.id.category},
          {"index", t.id.index},
          {"episode", job.episode},
          {"plan_index", job.plan_index},
          {"seed", job.seed},
          {"instruction", t.instruction},
          {"cube_by_colour", t.cube_by_colour},
          {"picture_literal", t.picture_literal}};
}

std::string EpisodeStem(const tasks::TaskId& id, int episode) {
  char index[8];
  std::snprintf(index, sizeof index, "%02d", id.index);
  return std::string(tasks::SplitName(id.split)) + "_" + id.category + "_" + index + "_ep" +
         std::to_string(episode);
}

nlohmann::json MetricsJson(const tasks::EpisodeMetrics& m, const scenes::Simulation& sim) {
  nlohmann::json cubes_moved = nlohmann::json::array();
  const auto poses = sim.CubePoses();
  for (int c = 0; c < scenes::kNumCubes; ++c) {
    cubes_moved.push_back((poses[c].translation() - scenes::CubeRestPosition(c)).norm());
  }
  return {{"grasp", m.grasp},
          {"reach", m.reach},
          {"success", m.success},
          {"success_once", m.success_once},
          {"first_grasp_step", m.first_grasp_step},
          {"held_cube_end", m.held_cube_end},
          {"cube_nearest_picture", m.cube_nearest_picture},
          {"tcp_nearest_picture", m.tcp_nearest_picture},
          {"cube_to_goal_m", m.cube_to_goal_m},
          {"tcp_to_goal_m", m.tcp_to_goal_m},
          {"cubes_moved_m", cubes_moved},
          {"steps", m.steps},
          {"step_flags",
           {{"grasp", FlagString(m.per_step, &tasks::StepMetrics::grasp)},
            {"reach", FlagString(m.per_step, &tasks::StepMetrics::reach)},
            {"success", FlagString(m.per_step, &tasks::StepMetrics::success)}}}};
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
  impl_->world = scenes::World::Build(description);
  impl_->sim = std::make_unique<scenes::Simulation>(impl_->world);
  impl_->renderer = std::make_unique<scenes::Renderer>(impl_->world->visuals());
  impl_->scene = &scene;
}

std::string EpisodeRunner::GlRenderer(const tasks::Task& any_task) {
  if (!impl_->renderer) UseScene(any_task);
  return impl_->renderer->GlRenderer() + " / " + impl_->renderer->GlVersion();
}

nlohmann::json EpisodeRunner::Run(policies::Policy& policy, const policies::PolicyInfo& info,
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

  const auto t_start = Clock::now();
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
  nlohmann::json actions = nlohmann::json::array();
  nlohmann::json queries = nlohmann::json::array();
  std::string outcome, reason, detail;
  double policy_s = 0, render_s = 0, physics_s = 0;
  scenes::ImageRgb8 first_rgb, last_rgb;

  const auto render_main = [&](bool extras) {
    const auto t = Clock::now();
    scenes::RenderRequest request;
    request.depth = extras && (want.depth || want.point_cloud);
    request.segmentation = extras && want.segmentation;
    scenes::RenderOutput out = renderer.Render(main, X_WMain, sim.VisualPoses(), request);
    render_s += SecondsSince(t);
    return out;
  };

  try {
    {
      const auto t = Clock::now();
      policy.BeginEpisode(context);
      policy_s += SecondsSince(t);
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
        const auto t = Clock::now();
        if (want.wrist_image) {
          obs.wrist_rgb = renderer.Render(wrist, sim.WristCameraPose(), sim.VisualPoses(), {}).rgb;
        }
        if (want.point_cloud) {
          obs.point_cloud = scenes::BuildPointCloud(obs.main_depth, &obs.main_rgb, main, X_WMain,
                                                    opt.point_cloud);
        }
        render_s += SecondsSince(t);
        const auto t_policy = Clock::now();
        policies::ActionChunk chunk = policy.Infer(obs);
        policy_s += SecondsSince(t_policy);
        const int rows = static_cast<int>(chunk.actions.size());
        const int n = std::min({opt.replan_steps, rows, opt.episode_steps - step});
        nlohmann::json q = {{"step", step}, {"rows", rows}, {"latency_ms", chunk.latency_ms}};
        if (!chunk.timing.empty()) q["timing"] = chunk.timing;
        queries.push_back(std::move(q));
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
      const auto t = Clock::now();
      try {
        sim.Step(action);
      } catch (const std::exception& e) {
        throw PolicyError(ErrorReason::kSimulationFailed,
                          "step " + std::to_string(step) + ": " + e.what());
      }
      metrics.Add(tasks::MetricInputFrom(sim));
      physics_s += SecondsSince(t);
      actions.push_back(action);
      ++step;
      (void)have_frame;
    }
    outcome = metrics.result().success ? "success" : "failure";
  } catch (const PolicyError& e) {
    outcome = "error";
    reason = policies::ErrorReasonName(e.reason());
    detail = e.what();
  }
  policy.EndEpisode(outcome == "error");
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
  const double wall_s = SecondsSince(t_start);
  const tasks::EpisodeMetrics& m = metrics.result();
  const int steps = static_cast<int>(actions.size());
  nlohmann::json record = EpisodeRecordHeader(job);
  record.update(nlohmann::json{{"outcome", outcome},
                               {"reason", reason},
                               {"detail", detail},
                               {"replan_steps", opt.replan_steps},
                               {"start_joints", JointsJson(start)},
                               {"actions", actions},
                               {"metrics", MetricsJson(m, sim)},
                               {"final_state_hash", Hex64(sim.StateHash())},
                               {"queries", queries},
                               {"timing",
                                {{"wall_s", wall_s},
                                 {"policy_s", policy_s},
                                 {"render_s", render_s},
                                 {"physics_s", physics_s},
                                 {"env_steps_per_s", wall_s > 0 ? steps / wall_s : 0.0}}}});
  return record;
}

nlohmann::json ReplayRecord(scenes::Simulation& sim, const tasks::Task& task,
                            const nlohmann::json& record) {
  const auto field = [&](const char* name) -> const nlohmann::json& {
    if (!record.contains(name)) {
      throw std::runtime_error("episode " + task.id.ToString() + ": record has no '" +
                               std::string(name) + "'");
    }
    return record[name];
  };
  scenes::JointVector start{};
  const auto& q = field("start_joints");
  if (!q.is_array() || q.size() != scenes::kNumJoints) {
    throw std::runtime_error("episode " + task.id.ToString() + ": start_joints must hold " +
                             std::to_string(scenes::kNumJoints) + " numbers");
  }
  for (int i = 0; i < scenes::kNumJoints; ++i) start[i] = q[i].get<double>();
  sim.Reset(start);
  tasks::EpisodeMetricsAccumulator metrics(task.id.cube_slot(), task.id.picture_slot());
  const auto& actions = field("actions");
  if (!actions.is_array()) {
    throw std::runtime_error("episode " + task.id.ToString() + ": actions must be a list");
  }
  for (size_t i = 0; i < actions.size(); ++i) {
    const auto& a = actions[i];
    if (!a.is_array() || a.size() != scenes::kActionSize) {
      throw std::runtime_error("episode " + task.id.ToString() + ": action " + std::to_string(i) +
                               " must hold 8 numbers");
    }
    sim.Step(a.get<std::vector<double>>());
    metrics.Add(tasks::MetricInputFrom(sim));
  }
  return {{"metrics", MetricsJson(metrics.result(), sim)},
          {"final_state_hash", Hex64(sim.StateHash())}};
}

}  // namespace wiser::benchmark
