// Replay verification: re-simulate every episode of a run folder from its
// recorded start joints and actions and compare the final metrics and state
// hash with what the run recorded. This is how runs delivered as logs only
// (a baseline someone else ran) earn their place on the leaderboard.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tasks/catalog.h"

namespace wiser::benchmark {

struct ReplayVerdict {
  std::string run_dir;
  int episodes = 0;
  int verified = 0;
  int unverifiable = 0;     // records with nothing to simulate (the policy never started)
  int physics_version = 0;  // the version the run was made with, and replayed with
  std::string control_mode = "pd_joint_pos";  // the run's, whose rows replay converts again
  std::string robot = "panda";                // the run's (config.robot), replayed with
  std::vector<std::string> mismatches;  // "test/animal/4#0: final_state_hash a vs b"
  std::vector<std::string> problems;    // run-level: catalog version, torn lines
  bool ok() const { return mismatches.empty() && problems.empty() && episodes > 0; }
  nlohmann::json ToJson() const;
};

// Replays `run_dir` with `jobs` threads, with the physics version the run
// was made with (config.physics_version; 1 for runs that predate the field)
// and in its control mode (context.control_mode: the policy's own rows are
// converted again and the joint actions compared with the recorded ones),
// and writes RUN/replay.json. Throws std::runtime_error if the folder is not
// a readable run or names a physics version this build does not have.
// `command` is the command line recorded in replay.json's context; empty:
// `wiser replay RUN --jobs JOBS`. The run's robot (config.robot) replays it;
// `expected_robot`, when not empty, must be that robot (std::runtime_error
// naming both otherwise), and a URDF whose SHA-256 differs from the run's
// (context.robot_urdf_sha256) is a problem of the verdict.
ReplayVerdict ReplayRun(const tasks::Catalog& catalog, const std::string& run_dir,
                        const std::string& picture_cache, int jobs,
                        std::vector<std::string> command = {},
                        const std::string& expected_robot = "");

}  // namespace wiser::benchmark
