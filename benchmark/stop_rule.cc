#include "benchmark/stop_rule.h"

#include <algorithm>

#include "policies/policy.h"

namespace wiser::benchmark {

StopRule::StopRule(int fail_fast, bool stop_on_error)
    : fail_fast_(fail_fast), stop_on_error_(stop_on_error) {}

std::optional<std::string> StopRule::Observe(runs::Outcome outcome, const std::string& reason) {
  const bool error = outcome == runs::Outcome::kError;
  if (static_cast<int>(first_reasons_.size()) < fail_fast_) {
    first_reasons_.push_back(error ? reason : "");
  }
  if (!error || stopped_) return std::nullopt;
  const bool stops_run = reason == "connect_failed" || reason == "handshake_invalid";
  const bool fails_fast = fail_fast_ > 0 && static_cast<int>(first_reasons_.size()) == fail_fast_ &&
                          policies::FailsFast(reason) &&
                          std::all_of(first_reasons_.begin(), first_reasons_.end(),
                                      [&](const std::string& r) { return r == reason; });
  if (!stops_run && !fails_fast && !stop_on_error_) return std::nullopt;
  stopped_ = true;
  if (stops_run) {
    return reason + (reason == "connect_failed"
                         ? " (the policy cannot be reached)"
                         : " (wiser refused the policy's handshake: its metadata; the detail is "
                           "above)");
  }
  if (fails_fast) {
    const std::string policy_fault =
        policies::IsProtocolError(reason)
            ? "the policy does not follow the protocol (docs/policies.md, Errors)"
            : "the policy raised each time (its traceback is above)";
    return "the first " + std::to_string(fail_fast_) + " episodes all ended in " + reason + ": " +
           policy_fault + "; fix it and run the same command again (--fail-fast 0 never stops)";
  }
  return std::string("--on-error stop");
}

}  // namespace wiser::benchmark
