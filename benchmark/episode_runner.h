// The episode runner: the WISER protocol for one episode of any Policy.
//
// Reset to the retract pose, then 120 control steps at 20 Hz: the policy is
// queried at step 0 and after every `replan_steps` executed actions, and
// answers with an action chunk whose first min(replan_steps, H) rows are
// executed. Observations are rendered only at query steps (and at every step
// when a video is recorded). Metrics are computed after every step; tables
// use the values at the final step. The result is one episode record
// (runs/episode_record.h) holding everything needed to replay and report the
// episode.
//
// An EpisodeRunner owns one simulator and one renderer for the scene it last
// ran (rebuilt when the scene changes): use one per worker thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "policies/policy.h"
#include "runs/episode_record.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/catalog.h"
#include "tasks/control_modes.h"
#include "tasks/metrics.h"
#include "tasks/pictures.h"

namespace wiser::benchmark {

struct RunnerOptions {
  int replan_steps = 20;  // resolved (flag, else policy, else 20)
  // The policy's action space, resolved (flag, else policy, else
  // pd_joint_pos): its rows are converted to joint actions each step; the
  // record keeps both (runs/episode_record.h).
  tasks::ControlMode control_mode = tasks::ControlMode::kPdJointPos;
  int episode_steps = scenes::kEpisodeSteps;
  int wrist_size = 128;  // wrist camera width = height (px)
  int physics_version = scenes::kLatestPhysicsVersion;
  std::string robot = "panda";  // scenes::RobotByName name
  std::string picture_cache = tasks::DefaultPictureCache();
  std::string video_dir;   // if set: write split_category_index_epN.mp4 here
  std::string frames_dir;  // if set: write the first and last main-camera frames (JPEG)
  scenes::PointCloudOptions point_cloud;
};

struct EpisodeJob {
  const tasks::Task* task = nullptr;
  int episode = 0;         // round index
  std::uint64_t seed = 0;  // MixSeed(run seed, task id, episode)
  int plan_index = 0;      // position in the run's plan (for canonical order)
  int attempt = 1;         // 1 + the episode's earlier records in the run folder
};

// A record with what every episode record starts with: task id, split,
// category, index, episode, plan index, seed, attempt, instruction and
// phrasing flags.
runs::EpisodeRecord EpisodeRecordHeader(const EpisodeJob& job);

// File stem of an episode's media: "test_animal_04_ep0".
std::string EpisodeStem(const tasks::TaskId& id, int episode);

class EpisodeRunner {
 public:
  EpisodeRunner(const tasks::Catalog& catalog, RunnerOptions options);
  ~EpisodeRunner();

  // Runs one episode and returns its record. Policy errors end the episode
  // with outcome "error" and a reason; they are not thrown. Throws only for
  // harness failures (the scene cannot be built, media cannot be written).
  runs::EpisodeRecord Run(policies::Policy& policy, const policies::PolicyInfo& info,
                          const EpisodeJob& job);

  // The GL renderer string of the current scene's renderer (for the run
  // context); builds the first scene's renderer if none exists yet.
  std::string GlRenderer(const tasks::Task& any_task);

  // What was clamped, for a warning: "3 of 120 action rows were out of range
  // and clamped: joint 1 (panda_joint1, valid [-2.8973, 2.8973] rad) in 3
  // rows, gripper (valid [-1, 1]) in 1 row"; in another control mode it
  // names the mode's entries ("pd_ee_delta_pose entry dx (valid [-1, 1])").
  // Precondition: Run was called.
  std::string ClampText(const runs::ClampCounts& clamped, int rows) const;

 private:
  void UseScene(const tasks::Task& task);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The outcome of an episode: error if it ended in one (`errored`), else
// success when the task is achieved at the final step, else failure. The one
// mapping of every run record (`wiser eval`, `serve`, `sweep`) and of `wiser
// expert`'s table.
runs::Outcome OutcomeOf(const tasks::EpisodeMetrics& metrics, bool errored);

// What every record and replay agrees on: the final metrics and diagnostics
// of an episode (EpisodeMetrics at the final step, plus how far each cube
// moved).
runs::RecordMetrics RecordMetricsOf(const tasks::EpisodeMetrics& metrics,
                                    const scenes::Simulation& sim);

struct ReplayedEpisode {
  runs::RecordMetrics metrics;
  std::string final_state_hash;
  // Another control mode: where the joint actions converted again differ
  // from the recorded `actions` ("step 12 entry 3: 0.1 (replayed) vs 0.2
  // (recorded)"); "" when they agree bitwise.
  std::string action_mismatch;
};
// Re-simulates `record` (its start joints and actions) in `sim` (a simulator
// of the record's scene) and returns the metrics and state hash the runner
// would have recorded. In a control mode other than pd_joint_pos it
// re-simulates the policy's own rows (`mode_actions`), converting them again,
// and compares the joint actions with the recorded ones. Throws
// std::runtime_error if the record has no start joints, or has no (or too
// few) mode_actions in such a mode.
ReplayedEpisode ReplayRecord(scenes::Simulation& sim, const tasks::Task& task,
                             const runs::EpisodeRecord& record,
                             tasks::ControlMode mode = tasks::ControlMode::kPdJointPos);

}  // namespace wiser::benchmark
