#include "benchmark/stop_rule.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>

namespace wiser::benchmark {
namespace {

using runs::Outcome;

TEST(StopRule, SuccessesAndFailuresNeverStop) {
  StopRule rule(3, /*stop_on_error=*/true);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(rule.Observe(Outcome::kSuccess, ""), std::nullopt);
    EXPECT_EQ(rule.Observe(Outcome::kFailure, ""), std::nullopt);
  }
  EXPECT_FALSE(rule.stopped());
}

TEST(StopRule, AnUnreachablePolicyStopsAtOnce) {
  for (const std::string reason : {"connect_failed", "handshake_invalid"}) {
    StopRule rule(0, false);
    EXPECT_EQ(rule.Observe(Outcome::kSuccess, ""), std::nullopt);
    EXPECT_EQ(rule.Observe(Outcome::kError, reason),
              reason + (reason == "connect_failed"
                            ? " (the policy cannot be reached)"
                            : " (wiser refused the policy's handshake: its metadata; the detail "
                              "is above)"));
    EXPECT_TRUE(rule.stopped());
  }
}

TEST(StopRule, TheFirstEpisodesSharingAProtocolErrorStop) {
  StopRule rule(3, false);
  EXPECT_EQ(rule.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_EQ(rule.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_EQ(rule.Observe(Outcome::kError, "bad_shape"),
            "the first 3 episodes all ended in bad_shape: the policy does not follow the "
            "protocol (docs/policies.md, Errors); fix it and run the same command again "
            "(--fail-fast 0 never stops)");
  EXPECT_TRUE(rule.stopped());
  // It says so once.
  EXPECT_EQ(rule.Observe(Outcome::kError, "bad_shape"), std::nullopt);
}

TEST(StopRule, APolicyThatRaisesEachTimeStops) {
  StopRule rule(2, false);
  EXPECT_EQ(rule.Observe(Outcome::kError, "server_error"), std::nullopt);
  EXPECT_EQ(rule.Observe(Outcome::kError, "server_error"),
            "the first 2 episodes all ended in server_error: the policy raised each time (its "
            "traceback is above); fix it and run the same command again (--fail-fast 0 never "
            "stops)");
}

TEST(StopRule, FailFastNeedsTheSameReasonInEveryFirstEpisode) {
  StopRule mixed(3, false);
  EXPECT_EQ(mixed.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_EQ(mixed.Observe(Outcome::kError, "bad_dtype"), std::nullopt);
  EXPECT_EQ(mixed.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_FALSE(mixed.stopped());

  StopRule one_success(3, false);
  EXPECT_EQ(one_success.Observe(Outcome::kSuccess, ""), std::nullopt);
  EXPECT_EQ(one_success.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_EQ(one_success.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  // Only the first three count: later errors never complete them.
  EXPECT_EQ(one_success.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_FALSE(one_success.stopped());
}

TEST(StopRule, FailFastIgnoresErrorsOfOneEpisode) {
  // A timeout or a NaN action is that episode's problem, not the policy's.
  for (const std::string reason : {"step_timeout", "disconnected", "non_finite_action"}) {
    StopRule rule(2, false);
    EXPECT_EQ(rule.Observe(Outcome::kError, reason), std::nullopt);
    EXPECT_EQ(rule.Observe(Outcome::kError, reason), std::nullopt);
    EXPECT_FALSE(rule.stopped()) << reason;
  }
}

TEST(StopRule, FailFastZeroNeverStops) {
  StopRule rule(0, false);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(rule.Observe(Outcome::kError, "bad_shape"), std::nullopt);
  EXPECT_FALSE(rule.stopped());
}

TEST(StopRule, OnErrorStopStopsAtTheFirstError) {
  StopRule rule(3, /*stop_on_error=*/true);
  EXPECT_EQ(rule.Observe(Outcome::kFailure, ""), std::nullopt);
  EXPECT_EQ(rule.Observe(Outcome::kError, "step_timeout"), "--on-error stop");
  EXPECT_EQ(rule.Observe(Outcome::kError, "step_timeout"), std::nullopt);
}

}  // namespace
}  // namespace wiser::benchmark
