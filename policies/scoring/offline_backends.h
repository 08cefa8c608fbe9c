// Scoring backends that need no server: `oracle` (privileged: scores with
// simulator truth, the upper bound of what any scorer can do for a given set
// of proposals) and `uniform` (every candidate scores 0: the planner's
// seeded tie-break then picks at random; a sanity check that should land
// near chance).
//
// Each backend is used by one planner (one thread) at a time.
#pragma once

#include <memory>

#include "policies/scoring/scoring_backend.h"
#include "scenes/world.h"

namespace wiser::policies {

// Scores from simulator truth (ScoringRequest::episode: its task, simulator
// and world), looking only at the candidates' keyframe joint positions and
// gripper commands, never at images:
//  - pick phase: minus the smallest distance (m) over the keyframes between
//    the candidate's TCP (forward kinematics) and the target cube's current
//    centre: the motion that brings the gripper to the right cube wins;
//  - place phase: minus the distance (m) between the goal point of the target
//    picture and where the held cube would be at the last keyframe (the TCP
//    there plus the cube's current offset from the TCP), minus 1 if the
//    candidate opens the gripper at any keyframe (it would drop the cube).
// Score() throws PolicyError(kPolicyFailed) if the request carries no
// episode, simulator, world or task.
class OracleBackend : public ScoringBackend {
 public:
  OracleBackend();
  ~OracleBackend() override;
  ScoringResult Score(const ScoringRequest& request) override;
  // {"backend": "oracle", "privileged": true}
  nlohmann::json Describe() const override;
  // It scores the keyframe joints against the simulator's truth.
  bool ReadsClips() const override { return false; }

 private:
  std::shared_ptr<const scenes::World> world_;  // the world kinematics_ was made for
  std::unique_ptr<scenes::RobotKinematics> kinematics_;
};

class UniformBackend : public ScoringBackend {
 public:
  ScoringResult Score(const ScoringRequest& request) override;
  // {"backend": "uniform", "privileged": false}
  nlohmann::json Describe() const override;
};

}  // namespace wiser::policies
