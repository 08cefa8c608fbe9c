// The rollout: the one control loop every simulated episode goes through
// (eval's episode runner, the expert, demonstration recording, the
// demonstration library, replay).
//
// Run() resets the simulator to a start state and takes `steps` control
// steps. At each step it first calls every observer's BeforeStep (the state
// the step's action is applied to), then, when no action is pending, asks the
// ActionSource for the next rows (all of which it executes before asking
// again), applies one action to the physics, updates the task metrics, and
// calls every observer's AfterStep. What differs between commands (rendering
// observations, recording actions, writing demonstrations) is the action
// source and the observers passed in; the order of physics, metrics and
// observers is fixed here, so every command reproduces the others' states
// bitwise.
//
// A Rollout borrows the simulator (which must outlive it) and owns the
// metrics of the episode it runs; if Run() throws, metrics() holds the steps
// taken before the failure. One Rollout per thread; it is not thread-safe.
//
// Run() is the closed loop. Where the caller owns the loop (the Python
// environment steps on the user's call), Reset() and Step() are its two
// halves: Run() is Reset(), then per step the observers, the source and
// Step(); a caller that calls Reset() and Step() with the same actions gets
// the same states and metrics bitwise.
//
// Actions are in the rollout's control mode (tasks/control_modes.h): in
// pd_joint_pos, the default, they go to the physics as they are (the states
// of every run made before control modes, bitwise); in another mode each one
// is converted, against the state it is applied to, to the 8-number
// pd_joint_pos action the physics executes, which the observers see beside
// the mode's action.
#pragma once

#include <exception>
#include <memory>
#include <utility>
#include <vector>

#include "scenes/simulation.h"
#include "tasks/control_modes.h"
#include "tasks/metrics.h"

namespace wiser::tasks {

// Where a rollout's actions come from: a policy, a planned expert
// trajectory, a recorded episode.
class ActionSource {
 public:
  virtual ~ActionSource() = default;
  // Called once per Run(), after the reset to `start` and before step 0.
  virtual void Begin(const scenes::JointVector& start, const scenes::Simulation& sim) {}
  // The actions to execute from `step` on: between 1 and `max_rows` rows (the
  // steps left in the episode), every one of which is executed before the
  // next call. Called at step 0 and whenever the previous rows are used up,
  // after the observers' BeforeStep.
  virtual std::vector<std::vector<double>> Next(int step, int max_rows,
                                                const scenes::Simulation& sim) = 0;
  // Called when the physics throws at `step`; may throw an exception of its
  // own instead. If it returns, the physics' exception propagates.
  virtual void OnStepFailed(int step, const std::exception& error) {}
};

// Sees every step of a rollout; must not change the simulator.
class RolloutObserver {
 public:
  virtual ~RolloutObserver() = default;
  // Before the action of `step`: `sim` holds the state it is applied to;
  // `query` is true when the action source is asked for actions at this step.
  virtual void BeforeStep(int step, bool query, const scenes::Simulation& sim) {}
  // After `action` was applied at `step` and the metrics were updated;
  // `metrics` is the newest entry of the episode's per-step metrics.
  virtual void AfterStep(int step, const std::vector<double>& action, const scenes::Simulation& sim,
                         const StepMetrics& metrics) {}
  // The same moment with the control mode's view: `mode_action` as the
  // source gave it, `executed` its conversion (the joint action, the input
  // entries clipped, whether IK failed). The rollout calls this one; by
  // default it calls AfterStep with the executed joint action, so observers
  // that need only that override AfterStep.
  virtual void AfterControlStep(int step, const std::vector<double>& mode_action,
                                const ConvertedAction& executed, const scenes::Simulation& sim,
                                const StepMetrics& metrics) {
    AfterStep(step, executed.joint_action, sim, metrics);
  }
};

class Rollout {
 public:
  // Metrics for moving the cube in `cube_slot` onto picture `picture_slot`;
  // actions in `mode`.
  Rollout(scenes::Simulation& sim, int cube_slot, int picture_slot,
          ControlMode mode = ControlMode::kPdJointPos);
  ~Rollout();

  // Resets the simulator to `start` and runs `steps` control steps as the
  // header describes. Throws std::logic_error if the source returns no rows
  // or more than asked for, and whatever the source, the observers or the
  // physics throw. Call once per Rollout.
  void Run(const scenes::JointVector& start, int steps, ActionSource& source,
           const std::vector<RolloutObserver*>& observers = {});

  // The loop's halves, for a caller that owns the loop. Reset() resets the
  // simulator to `start` (call once, before the first Step()). Step()
  // applies one action to the physics and updates the metrics, returning the
  // step's metrics; `action` is in the rollout's control mode. Throws what
  // the conversion and the physics throw (std::invalid_argument for a bad
  // action, with the state unchanged; std::runtime_error if the integrator
  // fails) and std::logic_error before Reset().
  void Reset(const scenes::JointVector& start);
  const StepMetrics& Step(const std::vector<double>& action);
  // The conversion of the last Step()'s action: the joint action executed,
  // the clipped input entries, IK failure.
  const ConvertedAction& last_executed() const { return executed_; }
  ControlMode control_mode() const { return controller_.mode(); }
  // Control steps taken since Reset().
  int steps() const { return static_cast<int>(metrics_.result().per_step.size()); }

  // The metrics of the steps taken so far.
  const EpisodeMetrics& metrics() const { return metrics_.result(); }
  // Wall time spent in the physics and the metric updates (s).
  double physics_seconds() const { return physics_s_; }

 private:
  scenes::Simulation& sim_;
  ActionController controller_;
  ConvertedAction executed_;
  EpisodeMetricsAccumulator metrics_;
  double physics_s_ = 0;
  bool reset_ = false;
};

// A source of a fixed list of actions (a recorded episode), handed out all
// at once at step 0: run it for exactly as many steps as it has rows. Next()
// throws std::logic_error when asked a second time.
class FixedActions : public ActionSource {
 public:
  explicit FixedActions(std::vector<std::vector<double>> actions) : actions_(std::move(actions)) {}
  std::vector<std::vector<double>> Next(int step, int max_rows,
                                        const scenes::Simulation& sim) override;

 private:
  std::vector<std::vector<double>> actions_;
  bool handed_out_ = false;
};

}  // namespace wiser::tasks
