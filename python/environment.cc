#include "python/environment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "benchmark/episode_runner.h"
#include "common/text.h"
#include "reports/failure_modes.h"
#include "scenes/layout.h"
#include "tasks/scene_setup.h"

namespace wiser::python {
namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

// Dense reward constants (docs/python.md#rewards).
constexpr double kDistanceScale = 5.0;  // 1 - tanh(5 d): 0.5 at d = 0.11 m
constexpr double kLiftHeightM = 0.05;   // the lift stage is full 5 cm above the cube's rest
constexpr double kDenseStages = 5.0;

}  // namespace

const char* RewardModeName(RewardMode mode) {
  return mode == RewardMode::kSparse ? "sparse" : "dense";
}

RewardMode ParseRewardMode(const std::string& name) {
  if (name == "sparse") return RewardMode::kSparse;
  if (name == "dense") return RewardMode::kDense;
  throw std::invalid_argument("wiser: unknown reward_mode '" + name + "'; valid: sparse, dense");
}

// The control-mode seam: these two functions are all the environment knows
// of control modes (tasks/control_modes.h has them).
ControlSpec ResolveControlMode(const std::string& name, const scenes::World& world) {
  ControlSpec spec;
  try {
    spec.mode = tasks::ParseControlMode(name);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("wiser: ") + e.what());
  }
  spec.name = tasks::ControlModeName(spec.mode);
  spec.action_size = tasks::ActionSize(spec.mode, world.robot());
  spec.bounds = tasks::ActionBounds(spec.mode, world);
  return spec;
}

std::unique_ptr<tasks::Rollout> MakeRollout(scenes::Simulation& sim, const tasks::Task& task,
                                            const ControlSpec& control) {
  return std::make_unique<tasks::Rollout>(sim, task.id.cube_slot(), task.id.picture_slot(),
                                          control.mode);
}

std::vector<std::string> ObservationNames() {
  return {"image", "wrist_image",  "state",       "first_image",
          "depth", "segmentation", "point_cloud", "tcp_pose"};
}

Environment::Environment(std::shared_ptr<const tasks::Catalog> catalog, const std::string& task_id,
                         EnvOptions options)
    : catalog_(std::move(catalog)), options_(std::move(options)) {
  const tasks::TaskId id = tasks::TaskId::Parse(task_id);
  try {
    task_ = &catalog_->Find(id);
  } catch (const std::out_of_range& e) {
    throw std::invalid_argument(std::string("wiser: task '") + task_id + "': " + e.what());
  }
  policies::ObservationRequest& r = info_.observations;
  r.wrist_image = false;
  const std::vector<std::string> valid = ObservationNames();
  for (const std::string& name : options_.observations) {
    if (std::find(valid.begin(), valid.end(), name) == valid.end()) {
      throw std::invalid_argument("wiser: unknown observation '" + name +
                                  "'; valid: " + Join(valid));
    }
    main_image_ |= name == "image";
    state_ |= name == "state";
    if (name != "image" && name != "state") r.Add(name);
  }
  needs_main_ = main_image_ || r.first_image || r.depth || r.segmentation || r.point_cloud;
  if (options_.episode_steps < 1) {
    throw std::invalid_argument("wiser: max_episode_steps must be >= 1, got " +
                                std::to_string(options_.episode_steps));
  }
  tasks::WorldOptions world_options;
  world_options.picture_cache = options_.picture_cache;
  world_options.physics = scenes::PhysicsOptions::ForVersion(options_.physics_version);
  world_options.wrist_size = options_.wrist_size;
  world_options.robot = options_.robot;
  world_ = tasks::BuildWorld(catalog_->Find(task_->id.split, task_->id.category), world_options);
  control_ = ResolveControlMode(options_.control_mode, *world_);
  sim_ = std::make_unique<scenes::Simulation>(world_);
  renderer_ = std::make_unique<scenes::Renderer>(world_->visuals());
  observations_ = std::make_unique<benchmark::ObservationRenderer>(
      *world_, *renderer_, info_.observations, scenes::PointCloudOptions{});
  context_.task = task_;
  context_.sim = sim_.get();
  context_.world = world_;

  // The spaces, from the field table: an observation of the right sizes.
  policies::Observation shapes;
  shapes.episode = &context_;
  const scenes::CameraSpec& main = world_->main_camera();
  const scenes::CameraSpec& wrist = world_->wrist_camera();
  shapes.main_rgb = {main.width, main.height, {}};
  shapes.first_rgb = shapes.main_rgb;
  shapes.wrist_rgb = {wrist.width, wrist.height, {}};
  shapes.main_depth = {main.width, main.height, {}};
  shapes.main_segmentation = {main.width, main.height, {}};
  for (const policies::ObservationField& f : Fields(shapes)) {
    FieldSpec spec{f.key, f.dtype, f.shape};
    if (f.key.rfind("observation/point_cloud", 0) == 0) spec.shape[0] = -1;
    spec_.push_back(std::move(spec));
  }
}

Environment::~Environment() = default;

bool Environment::Wants(const std::string& key) const {
  if (key == "observation/image") return main_image_;
  if (key == "observation/state") return state_;
  return key.rfind("observation/", 0) == 0;  // the optional ones: as info_ requests
}

std::vector<policies::ObservationField> Environment::Fields(
    const policies::Observation& observation) const {
  std::vector<policies::ObservationField> fields;
  for (policies::ObservationField& f : policies::ObservationFields(observation, info_)) {
    if (Wants(f.key)) fields.push_back(std::move(f));
  }
  return fields;
}

std::shared_ptr<const policies::Observation> Environment::Observe(int step) {
  scenes::RenderOutput main;
  if (needs_main_) main = observations_->RenderMain(*sim_, true);
  if (step == 0 && info_.observations.first_image) first_rgb_ = main.rgb;
  return std::make_shared<const policies::Observation>(
      observations_->Observe(step, &context_, *sim_, std::move(main), first_rgb_));
}

std::shared_ptr<const policies::Observation> Environment::Reset(const ResetOptions& reset) {
  const scenes::JointVector start =
      reset.start_noise ? tasks::DemoStart(task_->id, reset.episode, reset.seed, world_->robot())
                        : world_->robot().reset;
  context_.episode = reset.episode;
  context_.seed = reset.seed;
  failed_ = false;
  rollout_ = MakeRollout(*sim_, *task_, control_);
  rollout_->Reset(start);
  return Observe(0);
}

int Environment::steps_taken() const { return rollout_ ? rollout_->steps() : 0; }

bool Environment::episode_over() const {
  return !rollout_ || failed_ || rollout_->steps() >= options_.episode_steps;
}

StepResult Environment::Step(const std::vector<double>& action) {
  if (static_cast<int>(action.size()) != control_.action_size) {
    throw std::invalid_argument("wiser: action must have shape (" +
                                std::to_string(control_.action_size) + ",) for control_mode '" +
                                control_.name + "', got (" + std::to_string(action.size()) + ",)");
  }
  if (!rollout_) throw std::logic_error("wiser: step() before reset()");
  if (failed_) {
    throw std::logic_error("wiser: the episode ended when the physics failed; call reset()");
  }
  if (rollout_->steps() >= options_.episode_steps) {
    throw std::logic_error("wiser: the episode is over (" + std::to_string(rollout_->steps()) +
                           " of " + std::to_string(options_.episode_steps) +
                           " steps taken, truncated); call reset()");
  }
  StepResult result;
  try {
    result.metrics = rollout_->Step(action);
  } catch (const std::invalid_argument&) {
    throw;  // a bad action, the state unchanged
  } catch (const std::exception&) {
    failed_ = true;
    throw;
  }
  result.step = rollout_->steps();
  result.truncated = result.step >= options_.episode_steps;
  result.reward = Reward(result.metrics);
  const tasks::EpisodeMetrics& m = rollout_->metrics();
  result.success_once = m.success_once;
  runs::EpisodeRecord record = benchmark::EpisodeRecordHeader({task_, context_.episode});
  record.outcome = benchmark::OutcomeOf(m, false);
  record.metrics = benchmark::RecordMetricsOf(m, *sim_);
  result.failure_mode = reports::FailureModeName(reports::ClassifyEpisode(record));
  result.observation = Observe(result.step);
  return result;
}

double Environment::Reward(const tasks::StepMetrics& m) const {
  if (m.success) return 1.0;
  if (options_.reward_mode == RewardMode::kSparse) return 0.0;
  const int cube = task_->id.cube_slot();
  const Eigen::Vector3d p_WCube = sim_->CubePoses()[static_cast<size_t>(cube)].translation();
  const Eigen::Vector3d p_WTcp = sim_->Robot().X_WTcp.translation();
  const double reach = 1.0 - std::tanh(kDistanceScale * (p_WTcp - p_WCube).norm());
  const double grasped = m.grasp ? 1.0 : 0.0;
  const double lift =
      std::clamp((p_WCube.z() - scenes::CubeRestPosition(cube).z()) / kLiftHeightM, 0.0, 1.0);
  const double place = 1.0 - std::tanh(kDistanceScale * m.cube_to_goal_m);
  return (reach + grasped + grasped * std::max(lift, place) + grasped * place) / kDenseStages;
}

scenes::ImageRgb8 Environment::RenderFrame() { return observations_->RenderMain(*sim_, false).rgb; }

VectorEnvironment::VectorEnvironment(std::shared_ptr<const tasks::Catalog> catalog,
                                     const std::vector<std::string>& task_ids,
                                     const EnvOptions& options, int threads) {
  if (task_ids.empty()) throw std::invalid_argument("wiser.VectorEnv: no task ids; give n >= 1");
  for (const std::string& id : task_ids) {
    envs_.push_back(std::make_unique<Environment>(catalog, id, options));
  }
  resets_.resize(envs_.size());
  workers_ = std::make_unique<common::WorkerThreads>(
      std::min(std::max(1, threads), static_cast<int>(envs_.size())));
}

std::vector<std::shared_ptr<const policies::Observation>> VectorEnvironment::Reset(
    const std::vector<ResetOptions>& resets) {
  if (resets.size() != envs_.size()) {
    throw std::invalid_argument("wiser.VectorEnv: " + std::to_string(resets.size()) +
                                " reset options for " + std::to_string(envs_.size()) +
                                " environments");
  }
  resets_ = resets;
  std::vector<std::shared_ptr<const policies::Observation>> out(envs_.size());
  workers_->Run(envs_.size(), [&](std::size_t i) { out[i] = envs_[i]->Reset(resets_[i]); });
  return out;
}

std::vector<StepResult> VectorEnvironment::Step(const std::vector<std::vector<double>>& actions) {
  if (actions.size() != envs_.size()) {
    throw std::invalid_argument("wiser.VectorEnv: actions must have shape (" +
                                std::to_string(envs_.size()) + ", " +
                                std::to_string(envs_[0]->control().action_size) + "), got " +
                                std::to_string(actions.size()) + " rows");
  }
  for (const auto& a : actions) {
    if (static_cast<int>(a.size()) != envs_[0]->control().action_size) {
      throw std::invalid_argument("wiser.VectorEnv: actions must have shape " +
                                  policies::ShapeText({static_cast<std::int64_t>(envs_.size()),
                                                       envs_[0]->control().action_size}) +
                                  ", got rows of " + std::to_string(a.size()));
    }
  }
  std::vector<StepResult> out(envs_.size());
  workers_->Run(envs_.size(), [&](std::size_t i) {
    Environment& env = *envs_[i];
    if (env.episode_over()) {  // next-step auto-reset
      ++resets_[i].episode;
      out[i].observation = env.Reset(resets_[i]);
      return;
    }
    out[i] = env.Step(actions[i]);
  });
  return out;
}

}  // namespace wiser::python
