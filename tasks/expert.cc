#include "tasks/expert.h"

#include <stdexcept>
#include <string>
#include <utility>

#include "tasks/waypoint_planner.h"

namespace wiser::tasks {

std::vector<std::vector<double>> PlanExpert(std::shared_ptr<const scenes::World> world,
                                            int cube_slot, int picture_slot,
                                            const scenes::JointVector& start,
                                            const Eigen::Vector3d& p_WCube,
                                            const ExpertOptions& o) {
  if (cube_slot < 0 || cube_slot >= scenes::kNumCubes || picture_slot < 0 ||
      picture_slot >= scenes::kNumPictures) {
    throw std::invalid_argument("expert: cube slot " + std::to_string(cube_slot) +
                                " / picture slot " + std::to_string(picture_slot) +
                                " is invalid; valid: 0..3 / 0..2");
  }
  const int motion_steps = o.reach_steps + o.descend_steps + o.close_steps + o.lift_steps +
                           o.carry_steps + o.lower_steps;
  if (motion_steps >= o.episode_steps) {
    throw std::invalid_argument("expert: the schedule takes " + std::to_string(motion_steps) +
                                " steps; valid: fewer than the episode's " +
                                std::to_string(o.episode_steps));
  }
  scenes::RobotKinematics kinematics(world);
  const Eigen::Matrix3d R_down = TopDownGraspRotation(kinematics, start);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d goal = scenes::GoalPoint(picture_slot) + o.place_clearance_m * up;
  const std::vector<TcpWaypoint> waypoints = {
      {p_WCube + o.above_m * up, 1, o.reach_steps},
      {p_WCube, 1, o.descend_steps},
      {p_WCube, -1, o.close_steps},
      {p_WCube + o.lift_m * up, -1, o.lift_steps},
      {goal + (p_WCube.z() + o.lift_m - goal.z()) * up, -1, o.carry_steps},
      {goal, -1, o.lower_steps},
      {goal, -1, o.episode_steps - motion_steps},  // keep holding
  };
  std::vector<std::vector<double>> actions;
  for (PlannedStep& step :
       PlanThroughWaypoints(kinematics, world->joints(), start, R_down, waypoints)) {
    actions.push_back(std::move(step.action));
  }
  return actions;
}

ExpertActions::ExpertActions(std::shared_ptr<const scenes::World> world, int cube_slot,
                             int picture_slot, const ExpertOptions& options)
    : world_(std::move(world)),
      cube_slot_(cube_slot),
      picture_slot_(picture_slot),
      options_(options) {}

void ExpertActions::Begin(const scenes::JointVector& start, const scenes::Simulation& sim) {
  plan_ = PlanExpert(world_, cube_slot_, picture_slot_, start,
                     sim.CubePoses()[cube_slot_].translation(), options_);
  planned_ = true;
  handed_out_ = false;
}

std::vector<std::vector<double>> ExpertActions::Next(int step, int, const scenes::Simulation&) {
  if (!planned_ || handed_out_) {
    throw std::logic_error("expert: actions asked at step " + std::to_string(step) +
                           (planned_ ? " after the whole plan was handed out" : " before Begin()"));
  }
  handed_out_ = true;
  return plan_;
}

ExpertInMode::ExpertInMode(std::shared_ptr<const scenes::World> world, int cube_slot,
                           int picture_slot, ControlMode mode, const ExpertOptions& options)
    : planned_(world, cube_slot, picture_slot, options), controller_(world, mode) {}

void ExpertInMode::Begin(const scenes::JointVector& start, const scenes::Simulation& sim) {
  planned_.Begin(start, sim);
  handed_out_.clear();
  begun_ = true;
}

std::vector<std::vector<double>> ExpertInMode::Next(int step, int, const scenes::Simulation& sim) {
  const std::vector<std::vector<double>>& plan = planned_.plan();
  if (!begun_ || step < 0 || step >= static_cast<int>(plan.size())) {
    throw std::logic_error("expert: mode actions asked at step " + std::to_string(step) +
                           (begun_ ? " beyond the plan's " + std::to_string(plan.size()) + " steps"
                                   : " before Begin()"));
  }
  std::vector<double> row = controller_.ActionTowards(plan[static_cast<size_t>(step)], sim);
  handed_out_.push_back(row);
  return {std::move(row)};
}

namespace {

// Counts the steps whose IK failed.
class IkFailureCounter : public RolloutObserver {
 public:
  void AfterControlStep(int, const std::vector<double>&, const ConvertedAction& executed,
                        const scenes::Simulation&, const StepMetrics&) override {
    failures += executed.ik_failed ? 1 : 0;
  }
  int failures = 0;
};

}  // namespace

ExpertEpisode RunExpertEpisode(scenes::Simulation& sim, std::shared_ptr<const scenes::World> world,
                               int cube_slot, int picture_slot, const scenes::JointVector& start,
                               const ExpertOptions& options, ControlMode mode) {
  if (mode == ControlMode::kPdJointPos) {
    ExpertActions expert(std::move(world), cube_slot, picture_slot, options);
    Rollout rollout(sim, cube_slot, picture_slot);
    rollout.Run(start, options.episode_steps, expert);
    return {expert.plan(), rollout.metrics()};
  }
  ExpertInMode expert(std::move(world), cube_slot, picture_slot, mode, options);
  Rollout rollout(sim, cube_slot, picture_slot, mode);
  IkFailureCounter counter;
  rollout.Run(start, options.episode_steps, expert, {&counter});
  return {expert.handed_out(), rollout.metrics(), counter.failures};
}

}  // namespace wiser::tasks
