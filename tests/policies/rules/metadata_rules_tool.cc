// For tests/python/metadata_rules_test.py: the handshake's rule table and its
// verdicts, from the C++ side.
//
//   metadata_rules_tool --rules          prints MetadataRulesJson()
//   metadata_rules_tool --action-ranges  prints {mode: [[lower, upper], ...]}:
//       the bounds of every control mode's action entries
//       (tasks::ActionBounds), which `wiser_policy.py check` warns against
//   metadata_rules_tool FILE.msgpack...  prints one JSON line per file:
//       {"file": ..., "ok": true} or {"file": ..., "ok": false, "error": ...}
//     where error is what ParseMetadata throws, less its "handshake: metadata "
//     prefix (the words the rule table gives, as wiser_policy.py says them).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "policies/metadata_rules.h"
#include "policies/openpi_messages.h"
#include "policies/transport/msgpack_value.h"
#include "tasks/control_modes.h"
#include "tests/support/test_world.h"

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--rules") {
    std::cout << wiser::policies::MetadataRulesJson().dump() << "\n";
    return 0;
  }
  if (argc == 2 && std::string(argv[1]) == "--action-ranges") {
    nlohmann::json ranges = nlohmann::json::object();
    const auto world = wiser::testing::DefaultTestWorld();
    for (const wiser::tasks::ControlMode mode : wiser::tasks::AllControlModes()) {
      nlohmann::json bounds = nlohmann::json::array();
      for (const auto& b : wiser::tasks::ActionBounds(mode, *world)) bounds.push_back({b[0], b[1]});
      ranges[wiser::tasks::ControlModeName(mode)] = bounds;
    }
    std::cout << ranges.dump() << "\n";
    return 0;
  }
  for (int i = 1; i < argc; ++i) {
    std::ifstream in(argv[i], std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    nlohmann::json line = {{"file", argv[i]}, {"ok", true}};
    try {
      wiser::policies::ParseMetadata(wiser::transport::Unpack(bytes.str()));
    } catch (const wiser::policies::PolicyError& e) {
      std::string error = e.what();
      const std::string prefix = "handshake: metadata ";
      if (error.rfind(prefix, 0) == 0) error = error.substr(prefix.size());
      line["ok"] = false;
      line["error"] = error;
    }
    std::cout << line.dump() << "\n";
  }
  return 0;
}
