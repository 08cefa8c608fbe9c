#include "benchmark/identity_guard.h"

#include "common/text.h"
#include "runs/json_fields.h"

namespace wiser::benchmark {

runs::PolicyIdentity IdentityOf(const std::string& kind, const policies::PolicyInfo& info) {
  runs::PolicyIdentity identity;
  identity.kind = kind;
  identity.name = info.name;
  identity.protocol = info.protocol;
  identity.metadata = info.metadata;
  identity.parameters = info.parameters;
  identity.weights = info.weights;
  identity.Seal();
  return identity;
}

std::string ListedDifferences(const std::vector<std::string>& differences) {
  return "\n  " + common::Join(differences, "\n  ");
}

IdentityVerdict CheckIdentity(const std::optional<runs::PolicyIdentity>& pinned,
                              const runs::PolicyIdentity& now, bool allow_policy_change,
                              const std::string& run_dir) {
  IdentityVerdict verdict;
  if (!pinned) return verdict;
  if (pinned->digest == now.digest) {
    verdict.kind = IdentityVerdict::Kind::kSame;
    return verdict;
  }
  verdict.kind = IdentityVerdict::Kind::kChange;
  verdict.differences = runs::JsonDifferences(pinned->Content(), now.Content(), "identity");
  if (!allow_policy_change) {
    throw PolicyChanged(
        "the policy is not the one the run in " + run_dir +
        " was made with (the run vs now):" + ListedDifferences(verdict.differences) +
        "\nuse another --run-dir, or --allow-policy-change to go on and "
        "record the change in run.json");
  }
  return verdict;
}

void CheckReplanSteps(const std::optional<int>& recorded, int now, const std::string& run_dir) {
  if (!recorded || *recorded == now) return;
  const std::string used = std::to_string(*recorded);
  throw std::runtime_error("the run in " + run_dir + " used replan_steps " + used +
                           ", the policy now gives " + std::to_string(now) +
                           "; use another --run-dir, or have the policy declare replan_steps " +
                           used +
                           " again (the run follows the policy's declaration, which a "
                           "--replan-steps flag on resume cannot replace: it is part of the "
                           "run's config)");
}

void CheckControlMode(const std::string& recorded, const std::string& now,
                      const std::string& run_dir) {
  if (recorded == now) return;
  throw std::runtime_error("the run in " + run_dir + " acts in control mode " + recorded +
                           ", the policy now in " + now + "; use another --run-dir (or " +
                           "--control-mode " + recorded + " for a policy that declares none)");
}

}  // namespace wiser::benchmark
