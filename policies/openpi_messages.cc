#include "policies/openpi_messages.h"

#include <cstring>
#include <sstream>

#include "policies/metadata_rules.h"
#include "policies/observation_fields.h"
#include "policies/transport/ndarray.h"
#include "policies/transport/value_json.h"
#include "scenes/layout.h"
#include "scenes/world.h"
#include "tasks/control_modes.h"

namespace wiser::policies {
namespace {

using transport::NdArray;
using transport::Value;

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
    // Every name is a valid one here (metadata_rules.cc).
    for (const Value& name : v->as_array()) info.observations.Add(name.as_str());
  }
  return info;
}

Value EncodeObservation(const Observation& o, const PolicyInfo& info) {
  Value m = Value::Map({});
  for (const ObservationField& f : ObservationFields(o, info)) {
    switch (f.kind) {
      case ObservationField::Kind::kArray: {
        NdArray a;
        a.dtype = f.dtype;
        a.shape = f.shape;
        a.data.assign(f.Data(), f.bytes);
        m.Set(f.key, transport::EncodeNdArray(a));
        break;
      }
      case ObservationField::Kind::kString:
        m.Set(f.key, Value::Str(f.owned));
        break;
      case ObservationField::Kind::kInt:
        m.Set(f.key, Value::Int(f.integer));
        break;
    }
  }
  if (info.episode_events) m.Set("endpoint", Value::Str("infer"));
  return m;
}

Value EncodeResetEvent(const EpisodeContext& c) {
  Value m = Value::Map({});
  m.Set("endpoint", Value::Str("reset"));
  m.Set("prompt", Value::Str(c.task->instruction));
  m.Set("wiser/task_id", Value::Str(c.task->id.ToString()));
  m.Set("wiser/episode", Value::Int(c.episode));
  if (c.world) {
    // The robot and its sizes: the state and pd_joint_pos action widths.
    const scenes::RobotSpec& robot = c.world->robot();
    m.Set("wiser/robot", Value::Str(robot.name));
    m.Set("wiser/state_size", Value::Int(robot.state_size()));
    m.Set("wiser/action_size", Value::Int(robot.action_size()));
  }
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
