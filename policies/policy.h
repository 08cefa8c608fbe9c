// The policy interface every evaluated policy implements: built-in ones
// (expert, baselines, GWM-MPC) and socket policies alike, so all of them go
// through the same episode runner and produce the same run logs.
//
// Lock-step: the runner calls BeginEpisode once per episode, then Infer at
// step 0 and after every `replan_steps` executed actions; each reply is an
// action chunk (H x 8) of which the runner executes the first replan_steps
// rows. A Policy is used by one runner thread at a time; the runner creates
// one per worker through a PolicyFactory.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "policies/adapters.h"
#include "scenes/image.h"
#include "scenes/point_cloud/point_cloud.h"
#include "scenes/simulation.h"
#include "tasks/catalog.h"

namespace wiser::policies {

// Why an episode ended in error, as written in run logs (exact strings).
enum class ErrorReason {
  kConnectFailed,     // connect_failed: nothing answered within the connect timeout
  kHandshakeInvalid,  // handshake_invalid: the metadata frame is not a msgpack map
  kReplyNotMsgpack,   // reply_not_msgpack: undecodable or truncated reply
  kMessageTooLarge,   // message_too_large: a frame over the size limit
  kMissingActions,    // missing_actions: reply map without `actions`
  kBadDtype,          // bad_dtype: actions not a float32/float64 array
  kBadShape,          // bad_shape: actions not (H, 8)
  kEmptyChunk,        // empty_chunk: H = 0
  kNonFiniteAction,   // non_finite_action: NaN or Inf in the executed rows
  kServerError,       // server_error: a text frame from the server (its text is the detail)
  kStepTimeout,       // step_timeout: no reply within the per-step timeout
  kDisconnected,      // disconnected: the connection closed mid-episode
  kPolicyFailed,      // policy_failed: a built-in policy threw
  kSimulationFailed,  // simulation_failed: the integrator failed or the state became non-finite
};
const char* ErrorReasonName(ErrorReason reason);
// Parses a name written by ErrorReasonName; throws std::invalid_argument
// listing the valid names.
ErrorReason ParseErrorReason(const std::string& name);
// Whether `reason` (a name of ErrorReasonName) says that the policy does not
// follow the protocol: its handshake or replies are malformed
// (handshake_invalid, reply_not_msgpack, message_too_large, missing_actions,
// bad_dtype, bad_shape, empty_chunk), rather than that one episode went wrong
// (a timeout, a disconnect, a NaN action, a crash of the model).
bool IsProtocolError(const std::string& reason);
// Whether the first --fail-fast episodes all ending in `reason` stop the run:
// a protocol error (IsProtocolError), or server_error, the policy raising (a
// model that raises on every query, e.g. a wrong checkpoint or an API
// mismatch, would fail every episode the same way).
bool FailsFast(const std::string& reason);

// A policy failure that ends the episode with outcome `error`.
class PolicyError : public std::runtime_error {
 public:
  PolicyError(ErrorReason reason, const std::string& detail)
      : std::runtime_error(detail), reason_(reason) {}
  ErrorReason reason() const { return reason_; }
  // True when no further episode can run (nothing to talk to, or a protocol
  // mismatch at the handshake): the run stops whatever --on-error says.
  bool stops_run() const {
    return reason_ == ErrorReason::kConnectFailed || reason_ == ErrorReason::kHandshakeInvalid;
  }

 private:
  ErrorReason reason_;
};

// Optional observations a policy may ask for (beyond the main image, the
// state and the prompt).
struct ObservationRequest {
  bool wrist_image = true;
  bool first_image = false;
  bool depth = false;
  bool segmentation = false;
  bool point_cloud = false;
  bool tcp_pose = false;

  // The names used in metadata `wiser/observations`.
  std::vector<std::string> Names() const;
  // Requests the optional observation `name` (a name of Names()); false if
  // there is none of that name.
  bool Add(const std::string& name);
  nlohmann::json ToJson() const;
};

// What a policy declares about itself (socket policies: from the handshake
// metadata).
struct PolicyInfo {
  std::string name;      // "expert", "socket", ...
  std::string protocol;  // "builtin", "openpi-websocket/1"
  std::string endpoint;  // ws://host:port, or "" for built-in policies
  nlohmann::json metadata = nlohmann::json::object();  // as received (arrays summarised)
  std::optional<int> replan_steps;                     // declared by the policy, if it did
  // The control mode of its action rows (tasks/control_modes.h), by its
  // canonical name: declared by the policy (metadata `control_mode`), or the
  // --control-mode of a policy that declares none; unset: pd_joint_pos.
  std::optional<std::string> control_mode;
  ObservationRequest observations;
  bool episode_events = false;
  // The observation keys, image size and gripper sign the policy reads and
  // writes (socket policies; resolved from its metadata and the flags).
  Adapter adapter;
  // Built-in policies: their parameters, for provenance.
  nlohmann::json parameters = nlohmann::json::object();
  // Learned weights the policy loaded: file name -> common::FileSha256Digest.
  // With the name, metadata and parameters, the policy's identity, which a
  // resumed run must keep (runs::PolicyIdentity).
  nlohmann::json weights = nlohmann::json::object();
};

// The episode about to start. `sim` and `world` are simulator truth: only
// privileged built-in policies (the expert) may read them.
struct EpisodeContext {
  const tasks::Task* task = nullptr;
  int episode = 0;
  std::uint64_t seed = 0;  // of this episode: MixSeed(run seed, task id, episode)
  const scenes::Simulation* sim = nullptr;
  std::shared_ptr<const scenes::World> world;
};

// One query's observation, rendered by the runner.
struct Observation {
  int step = 0;  // control step about to be taken (0..119)
  const EpisodeContext* episode = nullptr;
  scenes::ImageRgb8 main_rgb;            // 448 x 224
  scenes::ImageRgb8 wrist_rgb;           // empty unless requested
  scenes::ImageRgb8 first_rgb;           // empty unless requested
  scenes::ImageDepth main_depth;         // empty unless requested
  scenes::ImageLabel main_segmentation;  // empty unless requested
  scenes::PointCloud point_cloud;        // empty unless requested
  scenes::JointVector joint_positions{};  // layout of scenes/robot.h
  Eigen::Isometry3d X_WTcp = Eigen::Isometry3d::Identity();
  // The robot (not privileged: what a policy must know to read the state
  // and size its actions): its name, arm joints and base position in W.
  std::string robot = "panda";
  int arm_joints = scenes::kNumArmJoints;
  Eigen::Vector3d p_WBase = scenes::kRobotBase;
};

struct ActionChunk {
  std::vector<std::vector<double>> actions;  // H rows of the control mode's width (Panda: 8)
  double latency_ms = 0;  // measured round trip (socket) or compute time (built-in)
  nlohmann::json timing = nlohmann::json::object();  // the policy's own timing maps, if any
};

class Policy {
 public:
  virtual ~Policy() = default;
  // Connects (socket policies) and returns what the policy declares.
  // Throws PolicyError.
  virtual PolicyInfo Start() = 0;
  // Called before each episode's first Infer. Throws PolicyError.
  virtual void BeginEpisode(const EpisodeContext& context) = 0;
  // Throws PolicyError.
  virtual ActionChunk Infer(const Observation& observation) = 0;
  // Called after each episode; `errored` tells socket policies to drop a
  // connection that may be out of step so the next episode reconnects.
  virtual void EndEpisode(bool errored) {}
};

using PolicyFactory = std::function<std::unique_ptr<Policy>()>;

}  // namespace wiser::policies
