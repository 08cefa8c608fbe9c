// The environment behind the Python module `wiser` (python/module.cc): one
// catalog task as a Gymnasium-style environment the caller steps, and n of
// them stepped together. No Python in here: the module wraps these classes,
// and `wiser bench env` times them without Python to measure the module's
// overhead.
//
// An Environment owns its simulator, its renderer and the episode's Rollout
// (tasks/rollout.h, the one control loop: Reset() and Step()), and renders
// observations with benchmark::ObservationRenderer, as the episode runner
// does; so an episode stepped here with the actions of a run-folder episode
// reaches the same states bitwise. One thread at a time per Environment;
// distinct Environments may step on distinct threads at once
// (VectorEnvironment does).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "benchmark/observation_renderer.h"
#include "common/worker_threads.h"
#include "policies/observation_fields.h"
#include "policies/policy.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/catalog.h"
#include "tasks/control_modes.h"
#include "tasks/metrics.h"
#include "tasks/pictures.h"
#include "tasks/rollout.h"

namespace wiser::python {

// What reward Step() returns (docs/python.md#rewards).
enum class RewardMode {
  kSparse,  // 1 when the task is achieved at this step, else 0
  kDense,   // the staged reward in [0, 1]: reach, grasp, lift, place; 1 on success
};
// "sparse" / "dense"; ParseRewardMode throws std::invalid_argument naming the
// value and the valid ones.
const char* RewardModeName(RewardMode mode);
RewardMode ParseRewardMode(const std::string& name);

// The control mode of an environment (tasks/control_modes.h): its name, the
// width of its actions and each entry's bounds.
struct ControlSpec {
  tasks::ControlMode mode = tasks::ControlMode::kPdJointPos;
  std::string name;
  int action_size = 0;
  std::vector<std::array<double, 2>> bounds;  // [low, high] per action entry
};
// Throws std::invalid_argument naming the mode and the valid ones.
ControlSpec ResolveControlMode(const std::string& name, const scenes::World& world);
// The episode's rollout, whose Step() takes the control mode's actions.
std::unique_ptr<tasks::Rollout> MakeRollout(scenes::Simulation& sim, const tasks::Task& task,
                                            const ControlSpec& control);

// The observation names of make_env's `obs`: "image", "state" and the
// socket protocol's optional observations (wrist_image, first_image, depth,
// segmentation, point_cloud, tcp_pose). Each becomes the key
// "observation/<name>" (point_cloud also "observation/point_cloud_rgb").
std::vector<std::string> ObservationNames();

struct EnvOptions {
  std::vector<std::string> observations = {"image", "wrist_image", "state"};
  std::string control_mode = "pd_joint_pos";
  RewardMode reward_mode = RewardMode::kSparse;
  int episode_steps = scenes::kEpisodeSteps;
  int wrist_size = 128;
  int physics_version = scenes::kLatestPhysicsVersion;
  std::string picture_cache = tasks::DefaultPictureCache();
  std::string robot = "panda";  // scenes::RobotByName: panda or xarm6
};

// How an episode starts. Default: the benchmark's start, the reset pose.
// start_noise: the demonstration start of `episode` (tasks::DemoStart: the
// reset pose plus N(0, 0.05 rad) per arm joint for episode > 0), seeded by
// `seed`.
struct ResetOptions {
  std::uint64_t seed = 0;
  bool start_noise = false;
  int episode = 0;
};

// One array of an observation, as a space describes it: key, numpy dtype
// string, shape (-1 where the size varies: the point cloud's N).
struct FieldSpec {
  std::string key;
  std::string dtype;
  std::vector<std::int64_t> shape;
};

struct StepResult {
  std::shared_ptr<const policies::Observation> observation;
  double reward = 0;
  bool terminated = false;  // never: the benchmark runs its steps to the end (docs/python.md)
  bool truncated = false;   // the episode's last step (episode_steps) was taken
  tasks::StepMetrics metrics;
  bool success_once = false;
  int step = 0;              // control steps taken in this episode
  std::string failure_mode;  // reports::FailureModeName were the episode to end now
};

class Environment {
 public:
  // Builds the world of `task_id` ("split/category/index") of `catalog`.
  // Throws std::invalid_argument for a malformed task id (naming the valid
  // form), an unknown category (listing the valid ones), an unknown
  // observation name or control mode (listing the valid ones), and what the
  // world builder and the renderer throw.
  Environment(std::shared_ptr<const tasks::Catalog> catalog, const std::string& task_id,
              EnvOptions options);
  ~Environment();

  // Starts an episode and returns its first observation.
  std::shared_ptr<const policies::Observation> Reset(const ResetOptions& reset = {});
  // Takes one control step with `action` (the control mode's numbers).
  // Throws std::invalid_argument naming the expected and the given size,
  // std::logic_error before Reset() or after the episode's last step (naming
  // the step), and std::runtime_error when the physics fails (the episode is
  // then over: Reset() again).
  StepResult Step(const std::vector<double>& action);
  // The main camera at the current state (render()'s frame).
  scenes::ImageRgb8 RenderFrame();

  // The fields of `observation` the options ask for (keys observation/*), in
  // wire order.
  std::vector<policies::ObservationField> Fields(const policies::Observation& observation) const;
  // The arrays of every observation, from the field table.
  const std::vector<FieldSpec>& observation_spec() const { return spec_; }
  const ControlSpec& control() const { return control_; }
  const tasks::Task& task() const { return *task_; }
  const EnvOptions& options() const { return options_; }
  int steps_taken() const;
  bool episode_over() const;

 private:
  bool Wants(const std::string& key) const;
  std::shared_ptr<const policies::Observation> Observe(int step);
  double Reward(const tasks::StepMetrics& metrics) const;

  std::shared_ptr<const tasks::Catalog> catalog_;
  const tasks::Task* task_ = nullptr;
  EnvOptions options_;
  policies::PolicyInfo info_;  // what ObservationFields reads: the optional observations
  bool main_image_ = false, state_ = false, needs_main_ = false;
  std::shared_ptr<const scenes::World> world_;
  std::unique_ptr<scenes::Simulation> sim_;
  std::unique_ptr<scenes::Renderer> renderer_;
  std::unique_ptr<benchmark::ObservationRenderer> observations_;
  policies::EpisodeContext context_;
  ControlSpec control_;
  std::vector<FieldSpec> spec_;
  std::unique_ptr<tasks::Rollout> rollout_;
  scenes::ImageRgb8 first_rgb_;
  bool failed_ = false;  // the physics failed in this episode
};

// n Environments stepped at once on `threads` threads that stay
// (common::WorkerThreads: environment i always on thread i % threads),
// with auto-reset in Gymnasium's next-step mode: the Step() after an
// environment's last step resets it (its action is ignored) and returns its
// first observation with reward 0 and terminated = truncated = false.
class VectorEnvironment {
 public:
  // One Environment per task id (task_ids.size() of them). Throws what
  // Environment throws, and std::invalid_argument for an empty list.
  VectorEnvironment(std::shared_ptr<const tasks::Catalog> catalog,
                    const std::vector<std::string>& task_ids, const EnvOptions& options,
                    int threads);

  // Resets environment i with seed seeds[i] (Environment::Reset).
  std::vector<std::shared_ptr<const policies::Observation>> Reset(
      const std::vector<ResetOptions>& resets);
  // Steps environment i with actions[i]; auto-resets those whose previous
  // step was their last, with their last reset options and the next episode
  // index (a start_noise reset so gets a fresh start).
  // Throws std::invalid_argument for a wrong count or size (naming them),
  // and the first error an environment threw.
  std::vector<StepResult> Step(const std::vector<std::vector<double>>& actions);

  int size() const { return static_cast<int>(envs_.size()); }
  Environment& at(int i) { return *envs_.at(static_cast<size_t>(i)); }

 private:
  std::vector<std::unique_ptr<Environment>> envs_;
  std::vector<ResetOptions> resets_;  // each environment's last reset, advanced per auto-reset
  std::unique_ptr<common::WorkerThreads> workers_;
};

}  // namespace wiser::python
