// The privileged expert: solves every WISER task from its start state.
//
// It knows the target cube's pose and the goal point (simulator truth) and
// plans, with IK on the robot model and smooth joint-space trajectories, the
// phases of the original expert: reach 5 cm above the cube (open), descend to
// the cube centre (open), close for 6 steps, lift 8 cm (closed), move so the
// cube centre reaches the goal point (closed), and keep holding until the
// episode ends. It emits ordinary 8-number pd_joint_pos actions at 20 Hz,
// the same as any policy. Stateless functions; thread-safe given separate
// worlds or kinematics objects.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "scenes/simulation.h"
#include "tasks/metrics.h"
#include "tasks/rollout.h"

namespace wiser::tasks {

struct ExpertOptions {
  double above_m = 0.05;  // pre-grasp height above the cube centre
  double lift_m = 0.08;
  double place_clearance_m = 0.002;  // TCP above the goal point when placing
  int reach_steps = 25;
  int descend_steps = 15;
  int close_steps = 6;
  int lift_steps = 14;
  int carry_steps = 30;  // to above the goal, at lift height
  int lower_steps = 15;  // then down onto the picture; hold for the rest
  int episode_steps = scenes::kEpisodeSteps;
};

// The expert's actions for moving the cube in `cube_slot` (at p_WCube) onto
// picture `picture_slot`, starting from joint configuration `start`; exactly
// options.episode_steps actions. Throws std::invalid_argument for bad slots or
// a schedule longer than the episode, std::runtime_error if IK fails.
std::vector<std::vector<double>> PlanExpert(std::shared_ptr<const scenes::World> world,
                                            int cube_slot, int picture_slot,
                                            const scenes::JointVector& start,
                                            const Eigen::Vector3d& p_WCube,
                                            const ExpertOptions& options = {});

// The expert as a rollout's action source: Begin() plans the whole episode
// (PlanExpert) from the start state and the cube's pose after the reset, and
// Next() hands the plan out at step 0. Run it for options.episode_steps
// steps. Begin() throws what PlanExpert throws; Next() throws
// std::logic_error before Begin() or when asked a second time.
class ExpertActions : public ActionSource {
 public:
  ExpertActions(std::shared_ptr<const scenes::World> world, int cube_slot, int picture_slot,
                const ExpertOptions& options = {});
  void Begin(const scenes::JointVector& start, const scenes::Simulation& sim) override;
  std::vector<std::vector<double>> Next(int step, int max_rows,
                                        const scenes::Simulation& sim) override;
  // The plan of the last Begin().
  const std::vector<std::vector<double>>& plan() const { return plan_; }

 private:
  std::shared_ptr<const scenes::World> world_;
  int cube_slot_, picture_slot_;
  ExpertOptions options_;
  std::vector<std::vector<double>> plan_;
  bool planned_ = false, handed_out_ = false;
};

// The expert as a scripted controller in another control mode: Begin()
// plans as ExpertActions does; Next() hands out one row per step, the mode's
// action that aims, from the state the step starts in, at the plan's joint
// target for that step (ActionController::ActionTowards: in
// pd_ee_delta_pose, the TCP pose of the planned target minus the current TCP
// pose, normalised and clipped). Run it for options.episode_steps steps in a
// Rollout of the same mode. Begin() throws what PlanExpert throws; Next()
// throws std::logic_error before Begin().
class ExpertInMode : public ActionSource {
 public:
  ExpertInMode(std::shared_ptr<const scenes::World> world, int cube_slot, int picture_slot,
               ControlMode mode, const ExpertOptions& options = {});
  void Begin(const scenes::JointVector& start, const scenes::Simulation& sim) override;
  std::vector<std::vector<double>> Next(int step, int max_rows,
                                        const scenes::Simulation& sim) override;
  // The rows handed out since Begin(), in the mode.
  const std::vector<std::vector<double>>& handed_out() const { return handed_out_; }

 private:
  ExpertActions planned_;
  ActionController controller_;
  std::vector<std::vector<double>> handed_out_;
  bool begun_ = false;
};

struct ExpertEpisode {
  std::vector<std::vector<double>> actions;  // in the episode's control mode
  EpisodeMetrics metrics;
  int ik_failures = 0;  // steps whose IK did not converge (end-effector modes)
};

// Resets `sim` to `start`, plans the expert for the task and runs it (a
// Rollout with ExpertActions; in another control mode, ExpertInMode through
// a Rollout of that mode), computing the metrics at every step.
ExpertEpisode RunExpertEpisode(scenes::Simulation& sim, std::shared_ptr<const scenes::World> world,
                               int cube_slot, int picture_slot, const scenes::JointVector& start,
                               const ExpertOptions& options = {},
                               ControlMode mode = ControlMode::kPdJointPos);

}  // namespace wiser::tasks
