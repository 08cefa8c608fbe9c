// The identity guard of an evaluation run: every policy connection of a run
// (the first, each reconnection, each resume) must be the policy the run was
// started with.
//
// The first connection pins its identity (runs::PolicyIdentity: kind, name,
// protocol, metadata, parameters, weights, sealed with a digest) in run.json.
// A later connection with another digest is refused (PolicyChanged, listing
// what differs) unless the run allows a change, which is then recorded. The
// replan_steps the first session resolved must stay the same too. Pure
// functions; the evaluation applies their verdict to run.json under its lock.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "policies/policy.h"
#include "runs/run_header.h"

namespace wiser::benchmark {

// Thrown when a policy's identity differs from the one the run pinned and
// the run does not allow a change; the message lists the differing keys.
class PolicyChanged : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The identity of `info` as the policy `kind` (config.policy): name,
// protocol, metadata, parameters and weights, sealed with its digest.
runs::PolicyIdentity IdentityOf(const std::string& kind, const policies::PolicyInfo& info);

struct IdentityVerdict {
  enum class Kind {
    kPin,     // the run has no identity yet: pin this one
    kSame,    // the pinned identity
    kChange,  // another identity, allowed: record the change and pin the new one
  };
  Kind kind = Kind::kPin;
  // kChange: runs::JsonDifferences of the pinned and the new content, under
  // "identity" (the run vs now).
  std::vector<std::string> differences;
};

// Checks `now` against the identity the run in `run_dir` pinned (`pinned`;
// none for a new run). Throws PolicyChanged, naming run_dir and listing the
// differences, if they differ and !allow_policy_change.
IdentityVerdict CheckIdentity(const std::optional<runs::PolicyIdentity>& pinned,
                              const runs::PolicyIdentity& now, bool allow_policy_change,
                              const std::string& run_dir);

// Checks the replan_steps the policy resolves to now against those the run
// recorded (none before the first session's first connection). Throws
// std::runtime_error naming both and the flags that resolve it.
void CheckReplanSteps(const std::optional<int>& recorded, int now, const std::string& run_dir);
// A resumed run keeps its control mode (runs' context.control_mode, by name):
// throws std::runtime_error "the run in RUN acts in pd_joint_pos, the policy
// now in pd_ee_delta_pose; use another --run-dir" when `now` differs.
void CheckControlMode(const std::string& recorded, const std::string& now,
                      const std::string& run_dir);

// The differences as messages list them: each on its own line, indented.
std::string ListedDifferences(const std::vector<std::string>& differences);

}  // namespace wiser::benchmark
