// `wiser expert`: the privileged expert on the selected tasks, with the
// per-split Grasp / Reach / Success table.
//
// Not an alias of `wiser eval --policy expert`, on purpose: it runs the
// demonstration starts (--starts demo: a reset and five noisy starts per
// train task, tasks::DemoStart), which an evaluation plan has no place for,
// writes no run folder and renders nothing (the expert needs no
// observations), so it checks the whole catalog in a fraction of eval's time.
// What it shares with eval: the world (tasks::BuildWorld), the rollout
// (tasks::RunExpertEpisode is a tasks::Rollout), the record metrics
// (RecordMetricsOf) and the outcome mapping (OutcomeOf).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/scene_flags.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/episode_runner.h"
#include "benchmark/progress.h"
#include "common/parallel_for.h"
#include "common/stopwatch.h"
#include "runs/counts.h"
#include "scenes/simulation.h"
#include "tasks/expert.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

struct Job {
  const tasks::Task* task = nullptr;
  int episode = 0;  // start index (0 = reset)
};

struct Outcome {
  tasks::EpisodeMetrics metrics;  // without per_step
  runs::RecordMetrics record;     // RecordMetricsOf, at the episode's end
  int ik_failures = 0;
  std::string error;
};

}  // namespace

int ExpertCommand(const std::vector<std::string>& args) {
  TaskFlags task_flags;
  std::string starts = "reset";
  int jobs = 2;
  int seed = 0;
  FlagParser flags("expert",
                   "Run the privileged expert on the selected tasks and print the per-split\n"
                   "Grasp / Reach / Success table (values at the final step). Exit 1 if any\n"
                   "episode fails.");
  task_flags.Register(flags);
  flags.AddChoice("starts", &starts,
                  "start states: reset (each task once) or demo (the demonstration starts: 6 "
                  "per train task, 1 per test task)",
                  {"reset", "demo"});
  flags.AddInt("jobs", &jobs, "worker threads, each with its own simulator", 1, 64);
  flags.AddInt("seed", &seed, "seed of the demonstration start noise", 0, 1 << 30);
  std::string control_mode_name = "pd_joint_pos";
  std::vector<std::string> mode_names;
  for (const tasks::ControlMode m : tasks::AllControlModes()) {
    mode_names.push_back(tasks::ControlModeName(m));
  }
  flags.AddChoice("control-mode", &control_mode_name,
                  "the expert's action space: pd_joint_pos (its plan as it is) or, as a scripted "
                  "controller, each step's action in the mode aiming at the plan's next joint "
                  "target (docs/policies.md#control-modes)",
                  mode_names);
  int physics_version = scenes::kLatestPhysicsVersion;
  flags.AddInt("physics-version", &physics_version, "physics version to simulate with",
               scenes::kOldestPhysicsVersion, scenes::kLatestPhysicsVersion);
  std::string robot = "panda";
  AddRobotFlag(flags, &robot);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const scenes::RobotSpec robot_spec = scenes::RobotByName(robot);
  const tasks::ControlMode control_mode = tasks::ParseControlMode(control_mode_name);
  const tasks::Catalog catalog = task_flags.Load();
  const std::vector<const tasks::Task*> selected = task_flags.SelectOrExplain(catalog);

  std::vector<Job> work;
  for (const tasks::Task* task : selected) {
    const int n = starts == "demo" && task->id.split == tasks::Split::kTrain ? 6 : 1;
    for (int e = 0; e < n; ++e) work.push_back({task, e});
  }
  std::vector<Outcome> outcomes(work.size());
  // Workers take whole scenes so each builds a world once per scene.
  std::vector<std::vector<size_t>> by_scene;
  {
    std::map<std::pair<int, int>, size_t> scene_index;
    for (size_t i = 0; i < work.size(); ++i) {
      const tasks::Task& t = *work[i].task;
      const tasks::Scene& scene = catalog.Find(t.id.split, t.id.category);
      const auto key = std::make_pair(scene.category_index, static_cast<int>(scene.split));
      auto [it, inserted] = scene_index.emplace(key, by_scene.size());
      if (inserted) by_scene.emplace_back();
      by_scene[it->second].push_back(i);
    }
  }
  std::mutex mutex;  // guards the progress counter
  size_t done = 0;
  const common::Stopwatch wall;
  Progress progress("expert", work.size());
  // One item per scene: its world is built once, by the worker running it.
  common::ParallelFor(by_scene.size(), jobs, [&](int, size_t s) {
    const tasks::Task& first = *work[by_scene[s].front()].task;
    const tasks::Scene& scene = catalog.Find(first.id.split, first.id.category);
    std::shared_ptr<const scenes::World> world;
    std::string scene_error;
    try {
      tasks::WorldOptions options;
      options.picture_cache = task_flags.picture_cache;
      options.physics = scenes::PhysicsOptions::ForVersion(physics_version);
      options.robot = robot;
      world = tasks::BuildWorld(scene, options);
    } catch (const std::exception& e) {
      scene_error = e.what();
    }
    std::unique_ptr<scenes::Simulation> sim;
    if (world) sim = std::make_unique<scenes::Simulation>(world);
    for (const size_t i : by_scene[s]) {
      const Job& job = work[i];
      if (!scene_error.empty()) {
        outcomes[i].error = scene_error;
      } else {
        try {
          const scenes::JointVector q = tasks::DemoStart(
              job.task->id, job.episode, static_cast<std::uint64_t>(seed), robot_spec);
          tasks::ExpertEpisode episode =
              tasks::RunExpertEpisode(*sim, world, job.task->id.cube_slot(),
                                      job.task->id.picture_slot(), q, {}, control_mode);
          outcomes[i].metrics = std::move(episode.metrics);
          outcomes[i].ik_failures = episode.ik_failures;
          outcomes[i].record = RecordMetricsOf(outcomes[i].metrics, *sim);
          outcomes[i].metrics.per_step.clear();
        } catch (const std::exception& e) {
          outcomes[i].error = e.what();
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      progress.Update(done);
    }
  });
  const double wall_s = wall.seconds();
  progress.Finish();

  std::map<std::string, runs::Counts> totals;
  int failures = 0;
  long long ik_failures = 0;
  for (size_t i = 0; i < work.size(); ++i) {
    const Outcome& o = outcomes[i];
    ik_failures += o.ik_failures;
    const runs::Outcome outcome = OutcomeOf(o.metrics, !o.error.empty());
    totals[tasks::SplitName(work[i].task->id.split)].Add(outcome, o.record);
    if (outcome == runs::Outcome::kError) {
      ++failures;
      std::printf("error  %s start %d: %s\n", work[i].task->id.ToString().c_str(), work[i].episode,
                  o.error.c_str());
    } else if (outcome == runs::Outcome::kFailure) {
      ++failures;
      std::printf("failed %s start %d: grasp %d reach %d, cube %.4f m from goal, held cube %d\n",
                  work[i].task->id.ToString().c_str(), work[i].episode, o.metrics.grasp,
                  o.metrics.reach, o.metrics.cube_to_goal_m, o.metrics.held_cube_end);
    }
  }
  std::string mode_text;
  if (control_mode != tasks::ControlMode::kPdJointPos) {
    mode_text = std::string(", control mode ") + tasks::ControlModeName(control_mode) + ", " +
                std::to_string(ik_failures) + " IK failures";
  }
  std::printf(
      "wiser expert  (catalog %s, robot %s, physics v%d, starts %s%s, %zu episodes, %.1f s wall, "
      "%d jobs)\n%s",
      catalog.version.c_str(), robot.c_str(), physics_version, starts.c_str(), mode_text.c_str(),
      work.size(), wall_s, jobs, runs::SplitTable(totals, true).c_str());
  return failures == 0 ? 0 : 1;
}

}  // namespace wiser::benchmark
