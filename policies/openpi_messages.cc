#include "policies/openpi_messages.h"

#include <cstring>
#include <sstream>

#include "policies/metadata_rules.h"
#include "policies/transport/ndarray.h"
#include "policies/transport/value_json.h"
#include "scenes/layout.h"
#include "tasks/control_modes.h"

namespace wiser::policies {
namespace {

using transport::NdArray;
using transport::Value;

template <typename T>
Value Array(const char* dtype, std::vector<std::int64_t> shape, const T* data, size_t count) {
  NdArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(data), count * sizeof(T));
  return transport::EncodeNdArray(a);
}

Value ImageValue(const scenes::ImageRgb8& image) {
  return Array("|u1", {image.height, image.width, 3}, image.data.data(), image.data.size());
}

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    s += (i ? ", " : "") + std::to_string(shape[i]);
  }
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

PolicyInfo ParseMetadata(const Value& metadata, const AdapterChoice& adapter_flags) {
  if (metadata.type() != Value::Type::kMap) {
    throw PolicyError(ErrorReason::kHandshakeInvalid,
                      "handshake: metadata must be a msgpack map, got " + metadata.TypeName());
  }
  if (const auto problem = MetadataProblem(metadata)) {
    throw PolicyError(ErrorReason::kHandshakeInvalid, "handshake: metadata " + *problem);
  }
  // Valid from here on (metadata_rules.cc).
  PolicyInfo info;
  info.name = "socket";
  info.protocol = kOpenpiProtocol;
  info.metadata = transport::ValueToJson(metadata);
  if (const Value* v = metadata.Find("replan_steps")) {
    info.replan_steps = static_cast<int>(v->as_int());
  }
  if (const Value* v = metadata.Find("needs_wrist_camera")) {
    info.observations.wrist_image = v->as_bool();
  }
  if (const Value* v = metadata.Find("wiser/episode_events")) info.episode_events = v->as_bool();
  if (const Value* v = metadata.Find("control_mode")) {
    info.control_mode = tasks::ControlModeName(tasks::ParseControlMode(v->as_str()));
  }
  AdapterChoice chosen;
  if (const Value* v = metadata.Find("wiser/adapter")) chosen.preset = v->as_str();
  if (const Value* v = metadata.Find("wiser/image_size")) {
    chosen.image_size = static_cast<int>(v->as_int());
  }
  if (const Value* v = metadata.Find("wiser/gripper")) {
    chosen.gripper = ParseGripperConvention(v->as_str(), "wiser/gripper");
  }
  info.adapter = ResolveAdapter(chosen, adapter_flags);
  if (const Value* v = metadata.Find("wiser/observations")) {
    ObservationRequest& r = info.observations;
    for (const Value& name : v->as_array()) {
      const std::string& n = name.as_str();
      r.first_image |= n == "first_image";
      r.depth |= n == "depth";
      r.segmentation |= n == "segmentation";
      r.point_cloud |= n == "point_cloud";
      r.tcp_pose |= n == "tcp_pose";
      r.wrist_image |= n == "wrist_image";
    }
  }
  return info;
}

Value EncodeObservation(const Observation& o, const PolicyInfo& info) {
  Value m = Value::Map({});
  const Adapter& adapter = info.adapter;
  const auto image = [&](const scenes::ImageRgb8& rgb) {
    return ImageValue(adapter.image_size > 0 ? ResizeWithPad(rgb, adapter.image_size) : rgb);
  };
  const ObservationRequest& r = info.observations;
  switch (adapter.keys) {
    case ObservationKeys::kWiser: {
      m.Set("observation/image", image(o.main_rgb));
      if (r.wrist_image) m.Set("observation/wrist_image", image(o.wrist_rgb));
      std::array<float, scenes::kNumJoints> state{};
      for (int i = 0; i < scenes::kNumJoints; ++i) {
        state[i] = static_cast<float>(o.joint_positions[i]);
      }
      m.Set("observation/state", Array("<f4", {scenes::kNumJoints}, state.data(), state.size()));
      break;
    }
    case ObservationKeys::kDroid: {
      // openpi's pi0_droid inputs: one exterior camera, the wrist camera, 7
      // joint positions and the gripper as a closed fraction.
      m.Set("observation/exterior_image_1_left", image(o.main_rgb));
      if (r.wrist_image) m.Set("observation/wrist_image_left", image(o.wrist_rgb));
      std::array<float, scenes::kNumArmJoints> joints{};
      for (int i = 0; i < scenes::kNumArmJoints; ++i) {
        joints[i] = static_cast<float>(o.joint_positions[i]);
      }
      m.Set("observation/joint_position",
            Array("<f4", {scenes::kNumArmJoints}, joints.data(), joints.size()));
      const std::array<float, 1> gripper{static_cast<float>(
          DroidGripperPosition(o.joint_positions[scenes::kNumArmJoints]))};
      m.Set("observation/gripper_position", Array("<f4", {1}, gripper.data(), gripper.size()));
      break;
    }
    case ObservationKeys::kLibero: {
      // openpi's pi0_libero inputs: the agent-view and wrist images and an
      // 8-number state: TCP position in the robot base frame (m), its
      // orientation as an axis-angle vector (rad), and the two finger
      // positions with robosuite's signs (left +, right -).
      m.Set("observation/image", image(o.main_rgb));
      if (r.wrist_image) m.Set("observation/wrist_image", image(o.wrist_rgb));
      const Eigen::Vector3d p = o.X_WTcp.translation() - scenes::kRobotBase;
      const Eigen::AngleAxisd aa(o.X_WTcp.linear());
      const Eigen::Vector3d rotation = aa.axis() * aa.angle();
      const std::array<float, 8> state{
          float(p.x()),        float(p.y()),        float(p.z()),
          float(rotation.x()), float(rotation.y()), float(rotation.z()),
          float(o.joint_positions[scenes::kNumArmJoints]),
          float(-o.joint_positions[scenes::kNumArmJoints + 1])};
      m.Set("observation/state", Array("<f4", {8}, state.data(), state.size()));
      break;
    }
  }
  if (r.first_image) m.Set("observation/first_image", image(o.first_rgb));
  if (r.depth) {
    m.Set("observation/depth", Array("<f4", {o.main_depth.height, o.main_depth.width},
                                     o.main_depth.data.data(), o.main_depth.data.size()));
  }
  if (r.segmentation) {
    m.Set("observation/segmentation",
          Array("<u2", {o.main_segmentation.height, o.main_segmentation.width},
                o.main_segmentation.data.data(), o.main_segmentation.data.size()));
  }
  if (r.point_cloud) {
    const auto n = static_cast<std::int64_t>(o.point_cloud.size());
    m.Set("observation/point_cloud",
          Array("<f4", {n, 3}, o.point_cloud.xyz_W.data(), o.point_cloud.xyz_W.size()));
    m.Set("observation/point_cloud_rgb",
          Array("|u1", {n, 3}, o.point_cloud.rgb.data(), o.point_cloud.rgb.size()));
  }
  if (r.tcp_pose) {
    const Eigen::Vector3d p = o.X_WTcp.translation();
    const Eigen::Quaterniond q(o.X_WTcp.linear());
    const std::array<float, 7> pose{float(p.x()), float(p.y()), float(p.z()), float(q.w()),
                                    float(q.x()), float(q.y()), float(q.z())};
    m.Set("observation/tcp_pose", Array("<f4", {7}, pose.data(), pose.size()));
  }
  m.Set("prompt", Value::Str(o.episode->task->instruction));
  m.Set("wiser/task_id", Value::Str(o.episode->task->id.ToString()));
  m.Set("wiser/episode", Value::Int(o.episode->episode));
  m.Set("wiser/step", Value::Int(o.step));
  if (info.episode_events) m.Set("endpoint", Value::Str("infer"));
  return m;
}

Value EncodeResetEvent(const EpisodeContext& c) {
  Value m = Value::Map({});
  m.Set("endpoint", Value::Str("reset"));
  m.Set("prompt", Value::Str(c.task->instruction));
  m.Set("wiser/task_id", Value::Str(c.task->id.ToString()));
  m.Set("wiser/episode", Value::Int(c.episode));
  return m;
}

ActionChunk DecodeActionReply(const Value& reply, int width, const Adapter& adapter) {
  if (reply.type() != Value::Type::kMap) {
    throw PolicyError(ErrorReason::kMissingActions,
                      "reply: expected a map with 'actions', got " + reply.TypeName());
  }
  const Value* actions = reply.Find("actions");
  if (actions == nullptr) {
    std::string keys;
    for (const auto& [k, v] : reply.as_map()) {
      const std::string name = k.type() == Value::Type::kStr   ? k.as_str()
                               : k.type() == Value::Type::kBin ? k.as_bin()
                                                               : transport::ValueToJson(k).dump();
      keys += (keys.empty() ? "" : ", ") + name;
    }
    throw PolicyError(ErrorReason::kMissingActions, "reply: no 'actions' key; the reply has: " +
                                                        (keys.empty() ? "nothing" : keys));
  }
  if (!transport::IsNdArray(*actions)) {
    throw PolicyError(ErrorReason::kBadDtype,
                      "reply: 'actions' must be a numpy array (float32 or float64, shape (H, " +
                          std::to_string(width) + ")), got msgpack " + actions->TypeName());
  }
  NdArray a;
  try {
    a = transport::DecodeNdArray(*actions);
  } catch (const transport::DecodeError& e) {
    throw PolicyError(ErrorReason::kBadDtype, std::string("reply: 'actions': ") + e.what());
  }
  if (a.dtype != "<f4" && a.dtype != "<f8" && a.dtype != "=f4" && a.dtype != "=f8") {
    throw PolicyError(ErrorReason::kBadDtype, "reply: 'actions' has dtype " + a.dtype +
                                                  "; expected <f4 or <f8 (float32/64)");
  }
  if (a.shape.size() != 2 || a.shape[1] != width) {
    throw PolicyError(
        ErrorReason::kBadShape,
        "reply: 'actions' expected (H, " + std::to_string(width) + "), got " + ShapeText(a.shape) +
            (width == scenes::kActionSize
                 ? ""
                 : " (the policy's control mode takes " + std::to_string(width) + " numbers)"));
  }
  if (a.shape[0] == 0) {
    throw PolicyError(ErrorReason::kEmptyChunk, "reply: 'actions' has H = 0 rows; expected H >= 1");
  }
  ActionChunk chunk;
  const bool f4 = a.dtype.back() == '4';
  const size_t rows = static_cast<size_t>(a.shape[0]);
  chunk.actions.assign(rows, std::vector<double>(static_cast<size_t>(width)));
  for (size_t r = 0; r < rows; ++r) {
    for (int c = 0; c < width; ++c) {
      const size_t i = r * static_cast<size_t>(width) + c;
      if (f4) {
        float v;
        std::memcpy(&v, a.data.data() + i * 4, 4);
        chunk.actions[r][c] = v;
      } else {
        double v;
        std::memcpy(&v, a.data.data() + i * 8, 8);
        chunk.actions[r][c] = v;
      }
    }
  }
  if (adapter.gripper != GripperConvention::kOpenPositive) {
    for (auto& row : chunk.actions) row.back() = GripperToWiser(row.back(), adapter.gripper);
  }
  for (const char* key : {"policy_timing", "server_timing"}) {
    if (const Value* t = reply.Find(key)) chunk.timing[key] = transport::ValueToJson(*t);
  }
  return chunk;
}

}  // namespace wiser::policies
