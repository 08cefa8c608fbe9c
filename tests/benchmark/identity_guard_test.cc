#include "benchmark/identity_guard.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <optional>
#include <string>

namespace wiser::benchmark {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StrEq;
using ::testing::ThrowsMessage;

policies::PolicyInfo Info(const std::string& policy_name) {
  policies::PolicyInfo info;
  info.name = "remote";
  info.protocol = "openpi-websocket/1";
  info.metadata = {{"policy", policy_name}};
  return info;
}

TEST(IdentityOf, SealsWhatThePolicyDeclared) {
  const runs::PolicyIdentity a = IdentityOf("socket", Info("A"));
  EXPECT_EQ(a.kind, "socket");
  EXPECT_EQ(a.name, "remote");
  EXPECT_EQ(a.protocol, "openpi-websocket/1");
  EXPECT_EQ(a.metadata, nlohmann::json({{"policy", "A"}}));
  EXPECT_FALSE(a.digest.empty());
  EXPECT_EQ(IdentityOf("socket", Info("A")).digest, a.digest);
  EXPECT_NE(IdentityOf("socket", Info("B")).digest, a.digest);
  EXPECT_NE(IdentityOf("dial-in", Info("A")).digest, a.digest);
}

TEST(CheckIdentity, ANewRunPinsTheFirstIdentity) {
  const IdentityVerdict v =
      CheckIdentity(std::nullopt, IdentityOf("socket", Info("A")), false, "R");
  EXPECT_EQ(v.kind, IdentityVerdict::Kind::kPin);
  EXPECT_TRUE(v.differences.empty());
}

TEST(CheckIdentity, ThePinnedPolicyPasses) {
  const runs::PolicyIdentity pinned = IdentityOf("socket", Info("A"));
  const IdentityVerdict v = CheckIdentity(pinned, IdentityOf("socket", Info("A")), false, "R");
  EXPECT_EQ(v.kind, IdentityVerdict::Kind::kSame);
  EXPECT_TRUE(v.differences.empty());
}

TEST(CheckIdentity, AnotherPolicyIsRefusedWithWhatDiffers) {
  const runs::PolicyIdentity pinned = IdentityOf("socket", Info("A"));
  EXPECT_THAT(
      [&] { CheckIdentity(pinned, IdentityOf("socket", Info("B")), false, "runs/x"); },
      ThrowsMessage<PolicyChanged>(AllOf(
          HasSubstr("the policy is not the one the run in runs/x was made with (the run vs "
                    "now):\n  identity.metadata.policy: "),
          HasSubstr("\"A\" vs \"B\""),
          HasSubstr("\nuse another --run-dir, or --allow-policy-change to go on and record the "
                    "change in run.json"))));
}

TEST(CheckIdentity, AnAllowedChangeListsTheDifferences) {
  const runs::PolicyIdentity pinned = IdentityOf("socket", Info("A"));
  const IdentityVerdict v = CheckIdentity(pinned, IdentityOf("socket", Info("B")), true, "R");
  EXPECT_EQ(v.kind, IdentityVerdict::Kind::kChange);
  ASSERT_EQ(v.differences.size(), 1u);
  EXPECT_THAT(v.differences[0], HasSubstr("identity.metadata.policy: "));
  EXPECT_EQ(ListedDifferences(v.differences), "\n  " + v.differences[0]);
}

TEST(CheckReplanSteps, TheRecordedIntervalMustStay) {
  EXPECT_NO_THROW(CheckReplanSteps(std::nullopt, 10, "R"));
  EXPECT_NO_THROW(CheckReplanSteps(10, 10, "R"));
  EXPECT_THAT([] { CheckReplanSteps(10, 20, "runs/x"); },
              ThrowsMessage<std::runtime_error>(
                  StrEq("the run in runs/x used replan_steps 10, the policy now gives 20; use "
                        "another --run-dir, or have the policy declare replan_steps 10 again (the "
                        "run follows the policy's declaration, which a --replan-steps flag on "
                        "resume cannot replace: it is part of the run's config)")));
}

TEST(CheckControlMode, TheRecordedModeMustStay) {
  EXPECT_NO_THROW(CheckControlMode("pd_joint_pos", "pd_joint_pos", "R"));
  EXPECT_THAT([] { CheckControlMode("pd_ee_delta_pose", "osc_pose", "runs/x"); },
              ThrowsMessage<std::runtime_error>(StrEq(
                  "the run in runs/x acts in control mode pd_ee_delta_pose, the policy now in "
                  "osc_pose; use another --run-dir (or --control-mode pd_ee_delta_pose for a "
                  "policy that declares none)")));
}

TEST(ListedDifferences, OneIndentedLineEach) {
  EXPECT_EQ(ListedDifferences({"a: 1 vs 2", "b: x vs y"}), "\n  a: 1 vs 2\n  b: x vs y");
}

}  // namespace
}  // namespace wiser::benchmark
