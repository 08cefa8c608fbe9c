// Run folders as the reports read them: run.json, episodes.jsonl and, when
// present, replay.json and the media folders (see benchmark/run_log.h for
// the writer's side). This library reads result files only; it links no
// simulator, so the records are parsed here rather than through the
// benchmark's own reader.
//
// A RunData is a plain value: loading is the only I/O. Thread-compatible.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wiser::reports {

// The run.json schema this build reads.
inline constexpr int kRunSchemaVersion = 1;

enum class Outcome { kSuccess, kFailure, kError };
const char* OutcomeName(Outcome outcome);  // "success", "failure", "error"

// One episode record of episodes.jsonl, reduced to what the reports use.
struct EpisodeRecord {
  std::string task_id;  // "test/animal/4"
  std::string split;    // "train" or "test"
  std::string category;
  int index = 0;  // 0..11: cube slot = index / 3, picture slot = index % 3
  int episode = 0;
  int plan_index = 0;
  std::string instruction;
  bool cube_by_colour = false;   // cube named by colour (else by position)
  bool picture_literal = false;  // literal picture phrase (else world knowledge)
  Outcome outcome = Outcome::kFailure;
  std::string reason;  // error code for outcome error, else ""
  std::string detail;
  // Final-step metrics.
  bool grasp = false;
  bool reach = false;
  bool success = false;
  // Diagnostics; absent in records of episodes that never started.
  bool has_diagnostics = false;
  int first_grasp_step = -1;              // first step the target was grasped, -1 never
  int held_cube_end = -1;                 // cube slot held at the end, -1 none
  int cube_nearest_picture = -1;          // picture slot nearest the target cube at the end
  std::array<double, 4> cubes_moved_m{};  // displacement of each cube slot from its start
  int steps = 0;                          // control steps executed
  // Timing; absent in records of episodes that never started.
  bool has_timing = false;
  double wall_s = 0;
  std::vector<double> latencies_ms;  // one per policy query

  int cube_slot() const { return index / 3; }
  int picture_slot() const { return index % 3; }
  // The media stem: "test_animal_04_ep0".
  std::string Stem() const;
};

struct RunData {
  std::string dir;                       // as given
  std::string name;                      // the folder's last component
  nlohmann::json header;                 // run.json as read
  std::vector<EpisodeRecord> records;    // in file order; duplicates dropped
  std::vector<std::string> problems;     // torn or repeated lines, unreadable replay.json
  std::optional<nlohmann::json> replay;  // replay.json, if present and valid JSON
  int planned_episodes = -1;             // context.planned_episodes; -1 if absent

  const nlohmann::json& config() const;   // header["config"] (an empty object if absent)
  const nlohmann::json& context() const;  // header["context"] (an empty object if absent)
};

// Reads a run folder. Throws std::runtime_error with a message that names the
// folder and what is wrong if run.json is missing or not JSON, its
// schema_version is not kRunSchemaVersion, or an episode record lacks a field
// the reports need (naming the line and the field). A torn last line or a
// repeated episode is recorded in `problems`, as the writer does.
RunData LoadRun(const std::string& dir);

// Parses one record; `where` prefixes error messages. Throws
// std::runtime_error naming the missing or mistyped field.
EpisodeRecord ParseEpisodeRecord(const nlohmann::json& record, const std::string& where);

}  // namespace wiser::reports
