#include "policies/scoring/offline_backends.h"

#include <algorithm>
#include <limits>

#include "scenes/simulation.h"

namespace wiser::policies {

OracleBackend::OracleBackend() = default;
OracleBackend::~OracleBackend() = default;

ScoringResult OracleBackend::Score(const ScoringRequest& request) {
  const EpisodeContext* episode = request.episode;
  if (episode == nullptr || episode->sim == nullptr || episode->world == nullptr ||
      episode->task == nullptr) {
    throw PolicyError(ErrorReason::kPolicyFailed,
                      "oracle backend: the request carries no simulator truth (episode, sim, "
                      "world, task); the oracle scores only inside the episode runner");
  }
  if (world_ != episode->world) {
    world_ = episode->world;
    kinematics_ = std::make_unique<scenes::RobotKinematics>(world_);
  }
  const tasks::TaskId& id = episode->task->id;
  const scenes::Simulation& sim = *episode->sim;
  const Eigen::Vector3d p_WCube = sim.CubePoses()[id.cube_slot()].translation();
  const Eigen::Vector3d p_WGoal = scenes::GoalPoint(id.picture_slot());
  // Where the cube sits relative to the TCP now: if it is held, it moves with
  // the TCP (the grasp is top-down, so translation alone is a good model).
  const Eigen::Vector3d p_TcpCube_W = p_WCube - sim.Robot().X_WTcp.translation();

  ScoringResult result;
  for (const ScoringCandidate& c : request.candidates) {
    if (c.keyframe_joints.empty()) {
      throw PolicyError(ErrorReason::kPolicyFailed, "oracle backend: a candidate has no keyframes");
    }
    double score = 0;
    if (request.phase == Phase::kPick) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const scenes::JointVector& q : c.keyframe_joints) {
        kinematics_->SetJoints(q);
        nearest = std::min(nearest, (kinematics_->TcpPose().translation() - p_WCube).norm());
      }
      score = -nearest;
    } else {
      kinematics_->SetJoints(c.keyframe_joints.back());
      const Eigen::Vector3d p_WCubeEnd = kinematics_->TcpPose().translation() + p_TcpCube_W;
      score = -(p_WCubeEnd - p_WGoal).norm();
      const bool opens = std::any_of(c.keyframe_gripper.begin(), c.keyframe_gripper.end(),
                                     [](double g) { return g > 0; });
      if (opens) score -= 1.0;
    }
    result.scores.push_back(score);
  }
  return result;
}

nlohmann::json OracleBackend::Describe() const {
  return {{"backend", "oracle"}, {"privileged", true}};
}

ScoringResult UniformBackend::Score(const ScoringRequest& request) {
  ScoringResult result;
  result.scores.assign(request.candidates.size(), 0.0);
  return result;
}

nlohmann::json UniformBackend::Describe() const {
  return {{"backend", "uniform"}, {"privileged", false}};
}

}  // namespace wiser::policies
