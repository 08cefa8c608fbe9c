// The stop rule of an evaluation run: when the outcomes seen so far end the
// run early.
//
// A run stops at the first error episode that is one of:
//   - connect_failed or handshake_invalid: the policy cannot be reached or
//     refused the protocol, so no later episode can do better;
//   - fail-fast: the first `fail_fast` episodes of this session (0: never)
//     all ended in the same reason, and that reason is one FailsFast names (a
//     protocol error, or server_error: the policy raised each time);
//   - any error, with --on-error stop.
// Successes and failures never stop a run. A StopRule is not thread-safe:
// the evaluation feeds it under its own lock, in the order episodes end.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "runs/episode_record.h"

namespace wiser::benchmark {

class StopRule {
 public:
  // `fail_fast`: episodes that must share one reason (0: off); `stop_on_error`:
  // --on-error stop.
  StopRule(int fail_fast, bool stop_on_error);

  // Takes the next episode's outcome and, for an error, its failure reason.
  // Returns why the run stops the first time it must stop (the text shown
  // after "stopped after N episodes: "), and nothing otherwise, including for
  // every episode after that.
  std::optional<std::string> Observe(runs::Outcome outcome, const std::string& reason);

  bool stopped() const { return stopped_; }

 private:
  int fail_fast_;
  bool stop_on_error_;
  std::vector<std::string> first_reasons_;  // of the first fail_fast episodes; "" for no error
  bool stopped_ = false;
};

}  // namespace wiser::benchmark
