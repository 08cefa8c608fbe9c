#include "policies/transport/value_json.h"

#include <cstdint>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace wiser::transport {
namespace {

// A Python policy's metadata arrives as JSON (wiser.evaluate) and must read
// as the same msgpack map a socket policy sends: each JSON type to its msgpack
// type, and back to the same JSON.
TEST(JsonToValueTest, PlainDataKeepsItsTypesAndReadsBack) {
  const auto json = nlohmann::json::parse(
      R"({"replan_steps": 10, "wiser/observations": ["depth", "tcp_pose"], "ok": true,
          "none": null, "scale": 0.5, "negative": -3, "big": 18446744073709551615,
          "nested": {"a": [1, "b"]}})");
  const Value v = JsonToValue(json);
  ASSERT_TRUE(v.is_map());
  EXPECT_EQ(v.Find("replan_steps")->as_int(), 10);
  EXPECT_TRUE(v.Find("ok")->as_bool());
  EXPECT_TRUE(v.Find("none")->is_nil());
  EXPECT_TRUE(v.Find("scale")->is_float());
  EXPECT_EQ(v.Find("negative")->as_int(), -3);
  EXPECT_TRUE(v.Find("big")->is_uint64());
  EXPECT_EQ(v.Find("big")->as_uint64(), 18446744073709551615u);
  EXPECT_EQ(v.Find("wiser/observations")->as_array().size(), 2u);
  EXPECT_EQ(v.Find("wiser/observations")->as_array()[1].as_str(), "tcp_pose");
  EXPECT_EQ(ValueToJson(v), json);
}

}  // namespace
}  // namespace wiser::transport
