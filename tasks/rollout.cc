#include "tasks/rollout.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/stopwatch.h"

namespace wiser::tasks {

namespace {

// The simulator's world as the shared pointer the controller takes, owning
// nothing: the simulator holds the world and outlives the rollout.
std::shared_ptr<const scenes::World> BorrowedWorld(const scenes::Simulation& sim) {
  return std::shared_ptr<const scenes::World>(std::shared_ptr<const scenes::World>(), &sim.world());
}

}  // namespace

Rollout::Rollout(scenes::Simulation& sim, int cube_slot, int picture_slot, ControlMode mode)
    : sim_(sim), controller_(BorrowedWorld(sim), mode), metrics_(cube_slot, picture_slot) {}

Rollout::~Rollout() = default;

void Rollout::Run(const scenes::JointVector& start, int steps, ActionSource& source,
                  const std::vector<RolloutObserver*>& observers) {
  Reset(start);
  source.Begin(start, sim_);
  std::vector<std::vector<double>> pending;  // rows still to execute, the next one last
  for (int step = 0; step < steps; ++step) {
    const bool query = pending.empty();
    for (RolloutObserver* observer : observers) observer->BeforeStep(step, query, sim_);
    if (query) {
      const int max_rows = steps - step;
      pending = source.Next(step, max_rows, sim_);
      if (pending.empty() || static_cast<int>(pending.size()) > max_rows) {
        throw std::logic_error("rollout: the action source returned " +
                               std::to_string(pending.size()) + " rows at step " +
                               std::to_string(step) + "; valid: 1.." + std::to_string(max_rows));
      }
      std::reverse(pending.begin(), pending.end());
    }
    const std::vector<double> action = std::move(pending.back());
    pending.pop_back();
    const StepMetrics* step_metrics = nullptr;
    try {
      step_metrics = &Step(action);
    } catch (const std::exception& e) {
      source.OnStepFailed(step, e);
      throw;
    }
    for (RolloutObserver* observer : observers) {
      observer->AfterControlStep(step, action, executed_, sim_, *step_metrics);
    }
  }
}

void Rollout::Reset(const scenes::JointVector& start) {
  if (reset_) throw std::logic_error("rollout: Reset() called twice; use one Rollout per episode");
  sim_.Reset(start);
  reset_ = true;
}

const StepMetrics& Rollout::Step(const std::vector<double>& action) {
  if (!reset_) throw std::logic_error("rollout: Step() before Reset()");
  const common::Stopwatch physics_time;
  if (controller_.mode() == ControlMode::kPdJointPos) {
    // As before control modes: the action goes to the physics as it is.
    sim_.Step(action);
    executed_.joint_action = action;
    executed_.clipped = scenes::ClampedActionEntries(sim_.world(), action);
    executed_.ik_failed = false;
  } else {
    ConvertedAction converted = controller_.Convert(action, sim_);
    sim_.Step(converted.joint_action);
    executed_ = std::move(converted);
  }
  metrics_.Add(MetricInputFrom(sim_));
  physics_s_ += physics_time.seconds();
  return metrics_.result().per_step.back();
}

std::vector<std::vector<double>> FixedActions::Next(int step, int, const scenes::Simulation&) {
  if (handed_out_) {
    throw std::logic_error("rollout: fixed actions asked again at step " + std::to_string(step) +
                           "; run them for exactly as many steps as they have rows");
  }
  handed_out_ = true;
  return std::move(actions_);
}

}  // namespace wiser::tasks
