#include "policies/builtin/expert_policy.h"

#include "common/stopwatch.h"

namespace wiser::policies {

PolicyInfo ExpertPolicy::Start() {
  PolicyInfo info;
  info.name = "expert";
  info.protocol = "builtin";
  info.observations.wrist_image = false;
  info.parameters = {{"privileged", true},
                     {"above_m", options_.above_m},
                     {"lift_m", options_.lift_m},
                     {"place_clearance_m", options_.place_clearance_m}};
  return info;
}

void ExpertPolicy::BeginEpisode(const EpisodeContext& context) {
  const int cube = context.task->id.cube_slot();
  const scenes::Simulation& sim = *context.sim;
  try {
    plan_ = tasks::PlanExpert(context.world, cube, context.task->id.picture_slot(), sim.Robot().q,
                              sim.CubePoses()[cube].translation(), options_);
  } catch (const std::exception& e) {
    throw PolicyError(ErrorReason::kPolicyFailed, std::string("expert: ") + e.what());
  }
}

ActionChunk ExpertPolicy::Infer(const Observation& observation) {
  const common::Stopwatch t0;
  ActionChunk chunk;
  const size_t from = static_cast<size_t>(observation.step);
  if (from >= plan_.size()) {
    throw PolicyError(ErrorReason::kPolicyFailed, "expert: asked for step " + std::to_string(from) +
                                                      " of a " + std::to_string(plan_.size()) +
                                                      "-step plan");
  }
  chunk.actions.assign(plan_.begin() + from, plan_.end());
  chunk.latency_ms = t0.milliseconds();
  return chunk;
}

}  // namespace wiser::policies
