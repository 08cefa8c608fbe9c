// The run header: RUN/run.json, what a run is (config), how it was obtained
// (operational), where and with what (context), and who produced it (the
// policy's pinned identity).
//
//   config       defines the results: a resume must match it exactly, and
//                merge joins only shards whose configs agree but for `shard`
//   operational  workers, timeouts, media; free to change between sessions
//   context      versions, build, host, date, the policy as it declared
//                itself, the replan steps used, planned episodes
//   identity     the policy's metadata (socket policies) or parameters and
//                weight digests (built-in ones) and their SHA-256 digest,
//                pinned by the first session; `identity_changes` lists every
//                change a resume accepted with --allow-policy-change
//
// To add a field: a member with its default, one line in ToJson and one in
// FromJson (run_header.cc). Keys this build does not know are kept in each
// block's `extra` and written back, so a rewrite loses nothing.
//
// Schema versions this build reads: 1 (before attempts and identities) and 2;
// it writes 2. Plain values; thread-compatible.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wiser::runs {

inline constexpr int kRunSchemaVersion = 2;        // written
inline constexpr int kOldestRunSchemaVersion = 1;  // still read

struct RunSelection {
  std::string split = "both";  // train, test or both
  std::string categories;      // comma-separated; "" = all
  std::string filter;          // regex on task ids; "" = all
};

struct RunConfig {
  std::string policy;  // "expert", "gwm-mpc", ..., "socket" (dialed), "dial-in"
  std::string label;   // shown in tables
  std::string catalog_version;
  RunSelection selection;
  int rounds = 1;
  std::uint64_t seed = 0;
  int replan_steps_flag = 0;  // --replan-steps; 0 = the policy's declaration
  std::string control_mode_flag;  // --control-mode; "" (not written) = the policy's declaration
  int episode_steps = 120;
  std::array<int, 2> main_camera{448, 224};  // width, height
  std::array<int, 2> wrist_camera{128, 128};
  // The simulator's physics version (scenes/world.h); replay re-simulates
  // with it. Runs made before it was recorded: 1.
  int physics_version = 1;
  // The robot (scenes/robot.h); replay and resume keep it. Written for robots
  // other than the Panda, so absent means the Panda (and runs made before it
  // was recorded read back as they were).
  std::string robot = "panda";
  std::string shard = "0/1";
  // The --adapter, --image-size and --gripper flags given
  // (policies::AdapterChoice::ToJson; written only when some were).
  nlohmann::json adapter_flags = nlohmann::json::object();
  nlohmann::json extra = nlohmann::json::object();

  nlohmann::json ToJson() const;
  static RunConfig FromJson(const nlohmann::json& json, const std::string& where);
};

struct RunOperational {
  std::string endpoint;
  int jobs = 1;
  double step_timeout_s = 30;
  double connect_timeout_s = 60;
  int max_message_mb = 64;
  std::string on_error = "continue";
  bool retry_errors = true;
  int fail_fast = 3;
  bool videos = false;
  bool frames = true;
  std::string picture_cache;
  nlohmann::json extra = nlohmann::json::object();

  nlohmann::json ToJson() const;
  static RunOperational FromJson(const nlohmann::json& json, const std::string& where);
};

struct RunContext {
  std::string wiser_version;
  std::string git_revision;
  std::string build_type;
  std::string compiler;
  nlohmann::json libraries = nlohmann::json::object();  // name -> version text
  std::string date;                                     // UTC, ISO 8601
  std::string host;
  std::vector<std::string> command_line;
  int planned_episodes = -1;        // -1: the run never started planning
  std::optional<int> replan_steps;  // resolved by the first session
  // The control mode of the policy's actions (tasks/control_modes.h),
  // resolved by the first session: --control-mode, else the policy's
  // `control_mode` metadata, else pd_joint_pos. Absent in runs made before
  // control modes (pd_joint_pos).
  std::optional<std::string> control_mode;
  // SHA-256 of the robot's URDF file when the run started (common/digest.h);
  // replay reports a URDF that changed since. Empty in runs made before it.
  std::string robot_urdf_sha256;
  nlohmann::json policy;            // the policy's declaration (null before it started)
  std::string gl_renderer;
  std::string protocol;
  std::vector<std::string> resumed_at;   // UTC dates of later sessions
  nlohmann::json merged_from;            // wiser merge: the shards (null otherwise)
  int upgraded_from_schema_version = 0;  // a resume rewrote an older run.json; 0 never
  nlohmann::json extra = nlohmann::json::object();

  nlohmann::json ToJson() const;
  static RunContext FromJson(const nlohmann::json& json, const std::string& where);
};

// What produced the results. Two sessions with equal digests ran the same
// policy as far as wiser can tell.
struct PolicyIdentity {
  std::string kind;                                      // config.policy
  std::string name;                                      // as the policy declared itself
  std::string protocol;                                  // "builtin", "openpi-websocket/1"
  nlohmann::json metadata = nlohmann::json::object();    // socket policies: the handshake map
  nlohmann::json parameters = nlohmann::json::object();  // built-in policies
  nlohmann::json weights = nlohmann::json::object();     // file name -> "sha256:..."
  std::string digest;  // Sha256Digest of the canonical JSON of everything above

  // The JSON that `digest` covers (everything but the digest).
  nlohmann::json Content() const;
  // Sets `digest` from Content().
  void Seal();
  nlohmann::json ToJson() const;
  static PolicyIdentity FromJson(const nlohmann::json& json, const std::string& where);
};

// A change of policy a resume accepted (--allow-policy-change).
struct IdentityChange {
  std::string date;
  std::string from_digest, to_digest;
  std::vector<std::string> differences;  // "identity.metadata.policy: "A" vs "B"" (was vs now)
  int episodes_before = 0;               // episode records in the folder when it changed
  nlohmann::json ToJson() const;
  static IdentityChange FromJson(const nlohmann::json& json, const std::string& where);
};

struct RunHeader {
  int schema_version = kRunSchemaVersion;  // as read; ToJson always writes kRunSchemaVersion
  RunConfig config;
  RunOperational operational;
  RunContext context;
  std::optional<PolicyIdentity> identity;
  std::vector<IdentityChange> identity_changes;
  nlohmann::json extra = nlohmann::json::object();

  // context.control_mode, or "pd_joint_pos" where it is absent.
  std::string ControlMode() const;

  nlohmann::json ToJson() const;
  // Throws std::runtime_error naming `where` and the field, or the
  // schema_version when this build cannot read it.
  static RunHeader FromJson(const nlohmann::json& json, const std::string& where);
};

}  // namespace wiser::runs
