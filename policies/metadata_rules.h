// The handshake metadata keys wiser reads and the values it accepts: one
// table that the handshake (ParseMetadata, openpi_messages.h) validates from,
// that `wiser_policy.py check` mirrors as METADATA_RULES, and that a test
// compares with the Python table, case by case (tests/python/
// metadata_rules_test.py). Pure functions over constant data; safe from any
// thread.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "policies/transport/msgpack_value.h"

namespace wiser::policies {

struct MetadataRule {
  enum class Type { kInt, kBool, kNames, kName };
  std::string key;
  Type type = Type::kBool;
  int min = 0, max = 0;            // kInt: the valid range, inclusive
  std::vector<std::string> names;  // kNames, kName: the valid names
  nlohmann::json default_value;    // what an absent key means

  // Why `value` breaks the rule ("replan_steps must be an integer in [1, 120],
  // got 200"), or nullopt if it is valid.
  std::optional<std::string> Problem(const transport::Value& value) const;
};

// The rules in the order the handshake checks them.
const std::vector<MetadataRule>& MetadataRules();

// The table as wiser_policy.METADATA_RULES writes it: [{"key", "type": "int" |
// "bool" | "names" (a list of names) | "name" (one name), "min", "max",
// "names", "default"}, ...]. A null default: the chosen adapter's value.
nlohmann::json MetadataRulesJson();

// The first problem of `metadata` (a map) in rule order, or nullopt.
std::optional<std::string> MetadataProblem(const transport::Value& metadata);

}  // namespace wiser::policies
