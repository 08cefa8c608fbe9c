// The episode record: one line of RUN/episodes.jsonl, everything needed to
// report an episode and to replay it. Written by the episode runner, read by
// resume, merge, replay and the reports, all through this one type.
//
// The JSON form (docs/policies.md lists the fields for users) is canonical:
// keys sorted, numbers at round-trip precision, so ToJson(FromJson(line))
// writes the line again byte for byte. Keys this build does not know are kept
// in `extra` and written back. Plain values; thread-compatible.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wiser::runs {

// How an episode ended: exactly one of these (STYLE: errors are failures in
// every rate and are also counted on their own).
enum class Outcome { kSuccess, kFailure, kError };
const char* OutcomeName(Outcome outcome);  // "success", "failure", "error"
// Throws std::invalid_argument "outcome 'x' is not valid; valid: success,
// failure, error".
Outcome ParseOutcome(const std::string& text);

// Record sizes the format fixes: 7 arm joints + 2 fingers, 7 arm targets + 1
// gripper command, 4 cubes. A robot with fewer arm joints (the xArm6) keeps
// the layout: start_joints is its JointVector (arm joints, unused zeros, the
// two fingers at 7 and 8: scenes/robot.h) and an action row is its action
// (arm targets, then the gripper) padded with zeros to 8 numbers.
inline constexpr int kRecordJoints = 9;
inline constexpr int kRecordActionSize = 8;
inline constexpr int kRecordCubes = 4;

// The final-step metrics of an episode and the diagnostics behind the failure
// modes. Records of episodes that never started hold only grasp, reach and
// success (has_diagnostics false).
struct RecordMetrics {
  bool grasp = false;
  bool reach = false;
  bool success = false;
  bool has_diagnostics = false;
  bool success_once = false;
  int first_grasp_step = -1;      // first step the target was grasped, -1 never
  int held_cube_end = -1;         // cube slot held at the end, -1 none
  int cube_nearest_picture = -1;  // picture slot nearest the target cube at the end
  int tcp_nearest_picture = -1;
  double cube_to_goal_m = 0;
  double tcp_to_goal_m = 0;
  std::array<double, kRecordCubes> cubes_moved_m{};  // displacement of each cube slot
  int steps = 0;                                     // control steps executed
  // One character per step, '1' where the flag held.
  std::string grasp_flags, reach_flags, success_flags;
  nlohmann::json extra = nlohmann::json::object();

  nlohmann::json ToJson() const;
};

// One policy query.
struct QueryRecord {
  int step = 0;           // control step of the query
  int rows = 0;           // rows of the chunk the policy answered
  double latency_ms = 0;  // round trip (socket) or compute time (built-in)
  nlohmann::json timing;  // the policy's own timing maps; null when it sent none
};

// The executed action rows that were out of range and clamped into it
// (scenes::ClampedActionEntries): arm targets beyond the joint limits, a
// gripper value outside [-1, 1]. In another control mode, the entries of the
// policy's own rows that the mode clipped (tasks::ConvertedAction::clipped;
// entries beyond the mode's width stay 0). Recorded since the field was
// added, and only for episodes where at least one row was clamped.
struct ClampCounts {
  int rows = 0;                                 // rows with at least one entry clamped
  std::array<int, kRecordActionSize> entries{};  // rows in which entry c was clamped
};

struct EpisodeTiming {
  double wall_s = 0;
  double policy_s = 0;
  double render_s = 0;
  double physics_s = 0;
  double env_steps_per_s = 0;
};

struct EpisodeRecord {
  // What was run.
  std::string task_id;  // "test/animal/4" = split/category/index
  std::string split;    // "train" or "test"
  std::string category;
  int index = 0;    // 0..11: cube slot = index / 3, picture slot = index % 3
  int episode = 0;  // round
  int plan_index = 0;
  std::uint64_t seed = 0;
  std::string instruction;
  bool cube_by_colour = false;   // cube named by colour (else by position)
  bool picture_literal = false;  // literal picture phrase (else world knowledge)
  // 1 for the first run of the episode; a resume that runs an errored episode
  // again appends a record with the next number. The highest attempt is the
  // episode's result; earlier ones stay in the file.
  int attempt = 1;

  // How it ended.
  Outcome outcome = Outcome::kFailure;
  std::string reason;  // error code for outcome error, else ""
  std::string detail;

  // What happened; absent (empty) in records of episodes that never started.
  std::optional<int> replan_steps;
  std::optional<std::vector<double>> start_joints;             // kRecordJoints numbers
  // The pd_joint_pos actions executed, one per step, whatever the run's
  // control mode (so every reader works on any run).
  std::vector<std::array<double, kRecordActionSize>> actions;
  // In a control mode other than pd_joint_pos (run.json config
  // control_mode): the policy's own rows in its mode, one per executed step,
  // which `actions` are the conversions of; replay converts them again.
  // Empty (and absent from the JSON) in pd_joint_pos.
  std::vector<std::vector<double>> mode_actions;
  // Steps whose IK did not converge, so that the arm kept its targets
  // (end-effector modes); absent in other modes.
  std::optional<int> ik_failures;
  RecordMetrics metrics;
  std::string final_state_hash;  // 16 hex digits; "" when absent
  std::vector<QueryRecord> queries;
  std::optional<EpisodeTiming> timing;
  // Absent when no row was clamped, and in records written before the field.
  std::optional<ClampCounts> clamped;

  nlohmann::json extra = nlohmann::json::object();  // keys this build does not know

  int cube_slot() const { return index / 3; }
  int picture_slot() const { return index % 3; }
  // "test/animal/4#0": the episode's identity in a run.
  std::string Key() const;
  // The media stem: "test_animal_04_ep0".
  std::string Stem() const;

  nlohmann::json ToJson() const;
  // Parses and validates one record; `where` starts every error message
  // ("run 'x': episodes.jsonl line 3"). Throws std::runtime_error naming the
  // missing or mistyped field, an invalid split, index or outcome, a task id
  // that disagrees with split/category/index, an outcome that contradicts
  // metrics.success, actions / start joints of the wrong length, or
  // mode_actions whose rows differ in width or number from the actions.
  static EpisodeRecord FromJson(const nlohmann::json& json, const std::string& where);
};

// "test/animal/4#0".
std::string EpisodeKey(const std::string& task_id, int episode);
// "test_animal_04_ep0": the file stem of an episode's media (frames, videos).
std::string EpisodeStem(const std::string& split, const std::string& category, int index,
                        int episode);

}  // namespace wiser::runs
