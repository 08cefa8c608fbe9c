#include "policies/metadata_rules.h"

#include <algorithm>

#include "common/text.h"
#include "policies/adapters.h"
#include "policies/transport/value_json.h"
#include "scenes/layout.h"
#include "tasks/control_modes.h"

namespace wiser::policies {
namespace {

using transport::Value;
using transport::ValueToJson;

// `value` as one line of JSON, for the problem messages ("got [1, 2]").
std::string CompactJson(const Value& value) {
  return ValueToJson(value).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// What `control_mode` accepts: every mode's name, and robosuite's OSC_POSE.
std::vector<std::string> ControlModeRuleNames() {
  std::vector<std::string> names;
  for (const tasks::ControlMode m : tasks::AllControlModes()) {
    names.push_back(tasks::ControlModeName(m));
  }
  names.push_back("OSC_POSE");
  return names;
}

}  // namespace

const std::vector<MetadataRule>& MetadataRules() {
  static const std::vector<MetadataRule> rules = {
      {"replan_steps", MetadataRule::Type::kInt, 1, scenes::kEpisodeSteps, {}, 20},
      {"needs_wrist_camera", MetadataRule::Type::kBool, 0, 0, {}, true},
      {"wiser/episode_events", MetadataRule::Type::kBool, 0, 0, {}, false},
      {"wiser/observations",
       MetadataRule::Type::kNames,
       0,
       0,
       {"first_image", "depth", "segmentation", "point_cloud", "tcp_pose", "wrist_image"},
       nlohmann::json::array()},
      {"control_mode", MetadataRule::Type::kName, 0, 0, ControlModeRuleNames(), "pd_joint_pos"},
      {"wiser/adapter", MetadataRule::Type::kName, 0, 0, AdapterPresetNames(), "wiser"},
      {"wiser/image_size", MetadataRule::Type::kInt, 0, kMaxAdapterImageSize, {}, nullptr},
      {"wiser/gripper", MetadataRule::Type::kName, 0, 0, GripperConventionNames(), nullptr},
  };
  return rules;
}

std::optional<std::string> MetadataRule::Problem(const Value& value) const {
  switch (type) {
    case Type::kInt: {
      bool in_range = false;
      if (value.type() == Value::Type::kInt) {
        try {
          in_range = value.as_int() >= min && value.as_int() <= max;
        } catch (const transport::DecodeError&) {
          in_range = false;  // beyond int64
        }
      }
      if (!in_range) {
        return key + " must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) +
               "], got " + CompactJson(value);
      }
      return std::nullopt;
    }
    case Type::kBool:
      if (value.type() != Value::Type::kBool) {
        return key + " must be true or false, got " + CompactJson(value);
      }
      return std::nullopt;
    case Type::kNames:
      if (value.type() != Value::Type::kArray) {
        return key + " must be a list of names, got " + CompactJson(value);
      }
      for (const Value& name : value.as_array()) {
        const bool known = name.type() == Value::Type::kStr &&
                           std::find(names.begin(), names.end(), name.as_str()) != names.end();
        if (!known) {
          return key + ": unknown name " + CompactJson(name) + "; valid: " + common::Join(names);
        }
      }
      return std::nullopt;
    case Type::kName:
      if (value.type() != Value::Type::kStr ||
          std::find(names.begin(), names.end(), value.as_str()) == names.end()) {
        return key + " must be one of " + common::Join(names) + ", got " + CompactJson(value);
      }
      return std::nullopt;
  }
  return std::nullopt;
}

nlohmann::json MetadataRulesJson() {
  nlohmann::json rules = nlohmann::json::array();
  for (const MetadataRule& r : MetadataRules()) {
    nlohmann::json j = {{"key", r.key}, {"default", r.default_value}};
    switch (r.type) {
      case MetadataRule::Type::kInt:
        j["type"] = "int";
        j["min"] = r.min;
        j["max"] = r.max;
        break;
      case MetadataRule::Type::kBool:
        j["type"] = "bool";
        break;
      case MetadataRule::Type::kNames:
        j["type"] = "names";
        j["names"] = r.names;
        break;
      case MetadataRule::Type::kName:
        j["type"] = "name";
        j["names"] = r.names;
        break;
    }
    rules.push_back(std::move(j));
  }
  return rules;
}

std::optional<std::string> MetadataProblem(const Value& metadata) {
  for (const MetadataRule& rule : MetadataRules()) {
    if (const Value* v = metadata.Find(rule.key)) {
      if (auto problem = rule.Problem(*v)) return problem;
    }
  }
  return std::nullopt;
}

}  // namespace wiser::policies
