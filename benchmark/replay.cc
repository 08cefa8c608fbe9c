#include "benchmark/replay.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>

#include "benchmark/episode_runner.h"
#include "benchmark/evaluation.h"
#include "benchmark/progress.h"
#include "common/digest.h"
#include "common/file_io.h"
#include "common/parallel_for.h"
#include "runs/json_fields.h"
#include "runs/run_folder.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {

nlohmann::json ReplayVerdict::ToJson() const {
  return {{"schema_version", 1},          {"verdict", ok() ? "verified" : "mismatch"},
          {"episodes", episodes},         {"verified", verified},
          {"unverifiable", unverifiable}, {"mismatches", mismatches},
          {"problems", problems},         {"physics_version", physics_version},
          {"control_mode", control_mode}, {"robot", robot}};
}

ReplayVerdict ReplayRun(const tasks::Catalog& catalog, const std::string& run_dir,
                        const std::string& picture_cache, int jobs,
                        std::vector<std::string> command, const std::string& expected_robot) {
  const runs::RunFolder run = runs::ReadRunFolder(run_dir);
  ReplayVerdict verdict;
  verdict.run_dir = run_dir;
  verdict.problems = run.problems;
  const std::string version = run.header.config.catalog_version;
  if (version != catalog.version) {
    verdict.problems.push_back("the run used catalog version '" + version + "', this catalog is '" +
                               catalog.version + "'");
  }
  const int physics_version = run.header.config.physics_version;
  if (physics_version < scenes::kOldestPhysicsVersion ||
      physics_version > scenes::kLatestPhysicsVersion) {
    throw std::runtime_error("run '" + run_dir + "': config.physics_version " +
                             std::to_string(physics_version) +
                             " is not supported; this wiser simulates versions " +
                             std::to_string(scenes::kOldestPhysicsVersion) + ".." +
                             std::to_string(scenes::kLatestPhysicsVersion));
  }
  verdict.physics_version = physics_version;
  const std::string& robot = run.header.config.robot;
  scenes::RobotSpec robot_spec;
  try {
    robot_spec = scenes::RobotByName(robot);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("run '" + run_dir + "': config.robot: " + e.what());
  }
  if (!expected_robot.empty() && expected_robot != robot) {
    throw std::runtime_error("replay: run '" + run_dir + "' is a log of robot '" + robot +
                             "', not of --robot " + expected_robot + "; replay it with --robot " +
                             robot + " or without --robot");
  }
  verdict.robot = robot;
  const std::string& recorded_urdf = run.header.context.robot_urdf_sha256;
  if (!recorded_urdf.empty()) {
    const std::string current = common::FileSha256Digest(robot_spec.urdf_path);
    if (current != recorded_urdf) {
      verdict.problems.push_back("the run's " + robot + " URDF had SHA-256 " + recorded_urdf +
                                 ", " + robot_spec.urdf_path + " now has " + current);
    }
  }
  tasks::ControlMode mode = tasks::ControlMode::kPdJointPos;
  try {
    mode = tasks::ParseControlMode(run.header.ControlMode());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("run '" + run_dir + "': context.control_mode: " + e.what());
  }
  verdict.control_mode = tasks::ControlModeName(mode);
  verdict.episodes = static_cast<int>(run.records.size());
  // Group records by scene so each worker builds a world once per scene.
  std::map<std::pair<std::string, std::string>, std::vector<const runs::EpisodeRecord*>> by_scene;
  for (const auto& r : run.records) by_scene[{r.split, r.category}].push_back(&r);
  std::vector<std::vector<const runs::EpisodeRecord*>> groups;
  for (auto& [key, list] : by_scene) groups.push_back(std::move(list));

  std::mutex mutex;  // guards done and verdict
  size_t done = 0;
  Progress progress("replay", run.records.size());
  // One item per scene: its world is built once, by the worker replaying it.
  common::ParallelFor(groups.size(), jobs, [&](int, size_t g) {
    std::shared_ptr<const scenes::World> world;
    std::unique_ptr<scenes::Simulation> sim;
    for (const runs::EpisodeRecord* record : groups[g]) {
      const std::string key = record->Key();
      std::string mismatch;
      bool unverifiable = false;
      try {
        const tasks::Task& task = catalog.Find(tasks::TaskId::Parse(record->task_id));
        if (!record->start_joints) {
          unverifiable = true;
        } else {
          if (!sim) {
            const tasks::Scene& scene = catalog.Find(task.id.split, task.id.category);
            tasks::WorldOptions options;
            options.picture_cache = picture_cache;
            options.physics = scenes::PhysicsOptions::ForVersion(physics_version);
            options.robot = robot;
            world = tasks::BuildWorld(scene, options);
            sim = std::make_unique<scenes::Simulation>(world);
          }
          const ReplayedEpisode replayed = ReplayRecord(*sim, task, *record, mode);
          if (!replayed.action_mismatch.empty()) mismatch = replayed.action_mismatch;
          if (replayed.final_state_hash != record->final_state_hash) {
            mismatch += std::string(mismatch.empty() ? "" : "; ") + "final_state_hash " +
                        replayed.final_state_hash + " (replayed) vs " +
                        runs::CanonicalJson(record->final_state_hash) + " (recorded)";
          }
          for (const auto& d : runs::JsonDifferences(replayed.metrics.ToJson(),
                                                     record->metrics.ToJson(), "metrics")) {
            mismatch += (mismatch.empty() ? "" : "; ") + d + " (replayed vs recorded)";
          }
        }
      } catch (const std::exception& e) {
        mismatch = std::string("cannot replay: ") + e.what();
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (unverifiable) {
        ++verdict.unverifiable;
      } else if (mismatch.empty()) {
        ++verdict.verified;
      } else {
        verdict.mismatches.push_back(key + ": " + mismatch);
      }
      std::string detail = std::to_string(verdict.verified) + " verified";
      if (!verdict.mismatches.empty()) {
        detail += ", " + std::to_string(verdict.mismatches.size()) + " mismatched";
      }
      if (verdict.unverifiable > 0) {
        detail += ", " + std::to_string(verdict.unverifiable) + " unverifiable";
      }
      progress.Update(++done, detail);
    }
  });
  progress.Finish();
  std::sort(verdict.mismatches.begin(), verdict.mismatches.end());
  nlohmann::json out = verdict.ToJson();
  if (command.empty()) command = {"wiser", "replay", run_dir, "--jobs", std::to_string(jobs)};
  out["context"] = BuildContext(command).ToJson();
  common::WriteFileAtomically(runs::ReplayPath(run_dir), runs::PrettyJson(out));
  return verdict;
}

}  // namespace wiser::benchmark
