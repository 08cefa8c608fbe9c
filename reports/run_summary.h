// RunSummary: everything the tables and pages show about one run, computed
// once from its RunData: Grasp / Reach / Success per split and per breakdown,
// failure modes, timing, provenance, verification and whether the run follows
// the standard protocol. A plain value; thread-compatible.
//
// Counting rules: runs::Counts (runs/counts.h), the same for every table.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/failure_modes.h"
#include "reports/run_data.h"
#include "runs/counts.h"

namespace wiser::reports {

// The standard protocol: every task of both splits once, as the paper ran it.
inline constexpr int kStandardEpisodes = 576;  // 2 splits x 24 categories x 12 tasks
inline constexpr int kStandardEpisodeSteps = 120;
inline constexpr int kStandardMainCamera[2] = {448, 224};   // width, height
inline constexpr int kStandardWristCamera[2] = {128, 128};  // width, height

struct ReportOptions {
  // The catalog version runs must have been evaluated on to be compared;
  // empty: not checked.
  std::string catalog_version;
  // Category order for the per-category rows; empty: order of first
  // appearance in the records (the plan order). Categories the runs have
  // that the list lacks follow in order of appearance.
  std::vector<std::string> category_order;
  // Git revision of this build: a replay.json from another revision counts as
  // stale. Empty: any revision is accepted.
  std::string git_revision;
  // This host's name: with git_revision, marks runs evaluated here as live.
  // Empty: no run counts as live.
  std::string host;
};

// kLive: no replay.json, and the run was evaluated by this very build on this
// host (its context says so): nothing was delivered as logs, so there is
// nothing to verify by replay.
enum class Verification { kVerified, kMismatch, kStale, kNotReplayed, kLive };
const char* VerificationName(Verification v);  // "verified", "mismatch", "stale", "not_replayed"

// Who produced the run: from config.policy and context.policy.
inline constexpr size_t kShortTextChars = 48;

struct Provenance {
  std::string policy;    // config.policy: "expert", "socket", "dial-in", ...
  std::string name;      // context.policy.name
  std::string protocol;  // context.policy.protocol
  std::string endpoint;
  // The policy's action space (run.json context.control_mode; runs made
  // before control modes: pd_joint_pos). Text() and ShortText() end with it
  // in brackets where it is another: "tiny-vla [pd_ee_delta_pose]".
  std::string control_mode = "pd_joint_pos";
  // The robot (run.json config.robot; absent: the Panda, "panda"). The site
  // and reports name it where it is another.
  std::string robot = "panda";
  bool privileged = false;  // context.policy.parameters.privileged == true
  // Scalar parameters (except privileged) and the backend/model-like keys of
  // the policy's metadata, as "key=value" in key order.
  std::vector<std::string> details;
  // "expert (builtin; above_m=0.05, ...)"
  std::string Text() const;
  // The name (the metadata's `policy` when it has one) and what model it
  // runs, digests cut to 8 hex digits, for tables that must stay narrow:
  // "tiny-vla (checkpoint=sha256:0123abcd)", "socket (model=tiny-vla)",
  // "gwm-mpc"; at most kShortTextChars characters.
  std::string ShortText() const;
  // The metadata details that name a model (checkpoint=..., model=...), kept
  // apart for ShortText.
  std::vector<std::string> model_details;
  // The seed paper's group that the policy declares itself the counterpart
  // of (the string "compares_with" in its metadata or parameters, e.g.
  // "VLA"): the reference tables list the run beside that group's rows.
  std::string compares_with;
  // A scorer trained here (parameters.backend with trained_here true, e.g. the
  // mini backend): "wiser-mini (weights sha256:0123abcd...; zero-shot on the
  // catalog: colours_in_scene_of_4=1.00, ...)"; empty otherwise.
  std::string scorer;
  // The conventions the policy was adapted with (context.policy.adapter's
  // description: "droid keys, 224x224 padded, gripper 0 open / 1 closed");
  // empty for wiser's own.
  std::string adapter;
};

// One cell of the per-task grid: the episodes of one task.
struct TaskCell {
  std::vector<const EpisodeRecord*> episodes;  // by episode number
};

struct RunSummary {
  // Identity.
  std::string dir;
  std::string name;
  std::string label;
  // Set when the folder could not be read at all (then nothing else is).
  std::string load_error;
  bool readable() const { return load_error.empty(); }

  Provenance provenance;
  Verification verification = Verification::kNotReplayed;
  std::string verification_text;  // "verified (576 episodes, git 1234abcd)"
  // Why the run is not comparable at all: incomplete, other catalog, no
  // episodes. Such runs are never averaged into a ranking.
  std::vector<std::string> exclusions;
  // How a complete, comparable run departs from the standard protocol
  // ("split test (standard: both)"); such runs are listed unranked.
  std::vector<std::string> deviations;
  std::vector<std::string> warnings;  // torn lines, duplicates, bad replay.json
  bool comparable() const { return readable() && exclusions.empty(); }
  bool standard() const { return comparable() && deviations.empty(); }

  // The policy's pinned identity (digest; empty for schema 1 runs) and how
  // often a resume accepted another (--allow-policy-change).
  std::string identity_digest;
  int identity_changes = 0;
  // Attempts of episodes that ended in error and were run again; they stay
  // in the folder and count nowhere.
  int earlier_attempts = 0;

  nlohmann::json config = nlohmann::json::object();   // copied from run.json
  nlohmann::json context = nlohmann::json::object();  // copied from run.json
  int planned_episodes = -1;

  std::vector<EpisodeRecord> records;
  std::vector<std::string> categories;  // row order

  std::map<std::string, Counts> by_split;  // "train", "test"
  // (split, category) -> counts
  std::map<std::pair<std::string, std::string>, Counts> by_category;
  // (split, "colour" | "positional")
  std::map<std::pair<std::string, std::string>, Counts> by_cube_phrase;
  // (split, "literal" | "knowledge")
  std::map<std::pair<std::string, std::string>, Counts> by_picture_phrase;
  // split -> failure mode -> count (kNone not stored)
  std::map<std::string, std::map<FailureMode, int>> failure_modes;
  // split -> error reason code -> count
  std::map<std::string, std::map<std::string, int>> error_reasons;

  // Rollout speed: total control steps / total episode wall time (per worker),
  // over episodes with timing. has_fps false if none had timing.
  bool has_fps = false;
  double env_steps_per_s = 0;
  // Median policy query latency over every query of the run.
  bool has_latency = false;
  double median_latency_ms = 0;
  int queries = 0;
  // Out-of-range action rows the simulator clamped (records that carry the
  // count; older runs count none).
  runs::ClampTotals clamped;

  int episodes() const { return static_cast<int>(records.size()); }
  int errors() const;
  // The width of the policy's action rows (mode_actions of the records; 8
  // where it acted in pd_joint_pos), for the clamped entries' names.
  int ActionWidth() const;
  // The split's counts, or empty counts if the run has none there.
  const Counts& Split(const std::string& split) const;
  // split -> category -> index -> episodes
  std::map<std::string, std::map<std::string, std::map<int, TaskCell>>> Grid() const;
};

// Summarises a loaded run.
RunSummary Summarize(const RunData& run, const ReportOptions& options);

// Loads and summarises; a folder that cannot be read gives a summary with
// load_error set (the leaderboard shows it as such) instead of throwing.
RunSummary LoadAndSummarize(const std::string& dir, const ReportOptions& options);

}  // namespace wiser::reports
