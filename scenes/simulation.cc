#include "scenes/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "scenes/implicit_euler.h"
#include "scenes/world_impl.h"

namespace wiser::scenes {

std::string PhysicsLibraryVersions() {
  int major = 0, minor = 0, build = 0;
  SimTK_version_SimTKcommon(&major, &minor, &build);
  return "Simbody " + std::to_string(major) + "." + std::to_string(minor) + "." +
         std::to_string(build) + ", Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." +
         std::to_string(EIGEN_MAJOR_VERSION) + "." + std::to_string(EIGEN_MINOR_VERSION);
}

using internal::ToEigen;

namespace {
bool AllFinite(const SimTK::Vector& v) {
  for (int i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}
}  // namespace

JointVector ActionToJointTargets(const World& world, const std::vector<double>& action) {
  const RobotSpec& robot = world.robot();
  const int arm = robot.arm_joints;
  if (static_cast<int>(action.size()) != robot.action_size()) {
    throw std::invalid_argument("action: got " + std::to_string(action.size()) +
                                " numbers; valid: " + std::to_string(robot.action_size()) + " (" +
                                std::to_string(arm) + " arm joint targets in rad, then the " +
                                "gripper in [-1, 1])" +
                                (robot.name == "panda" ? "" : " for robot " + robot.name));
  }
  for (size_t i = 0; i < action.size(); ++i) {
    if (!std::isfinite(action[i])) {
      std::ostringstream value;
      value << action[i];
      throw std::invalid_argument("action: index " + std::to_string(i) + " is " + value.str() +
                                  "; valid: finite numbers");
    }
  }
  JointVector targets{};
  for (int i = 0; i < arm; ++i) targets[i] = action[i];
  const double gripper = std::clamp(action[arm], -1.0, 1.0);
  const double finger =
      robot.finger_closed + 0.5 * (gripper + 1.0) * (robot.finger_open - robot.finger_closed);
  targets[kFingerSlot] = targets[kFingerSlot + 1] = finger;
  return world.ClampToLimits(targets);
}

std::array<double, 2> ActionEntryRange(const World& world, int entry) {
  const int arm = world.robot().arm_joints;
  if (entry == arm) return {-1.0, 1.0};
  if (entry < 0 || entry > arm) {
    throw std::out_of_range("action entry " + std::to_string(entry) + " is not valid; valid: 0.." +
                            std::to_string(arm));
  }
  const JointInfo& joint = world.joints()[static_cast<size_t>(entry)];
  return {joint.lower, joint.upper};
}

std::vector<int> ClampedActionEntries(const World& world, const std::vector<double>& action) {
  std::vector<int> entries;
  const int n = std::min(static_cast<int>(action.size()), world.robot().action_size());
  for (int i = 0; i < n; ++i) {
    const std::array<double, 2> range = ActionEntryRange(world, i);
    if (action[i] < range[0] || action[i] > range[1]) entries.push_back(i);
  }
  return entries;
}

// Version 1 integrates with one of Simbody's error-controlled integrators,
// which owns the State; version 2 with ImplicitEulerStepper on a State owned
// here.
struct Simulation::Impl {
  std::shared_ptr<const World> world;
  std::unique_ptr<SimTK::Integrator> integrator;
  std::unique_ptr<internal::ImplicitEulerStepper> stepper;
  SimTK::State stepper_state;
  int steps = 0;
  // The integrator's counters at Reset (some of Simbody's run on across
  // initialize()).
  long long steps_at_reset = 0, attempts_at_reset = 0, realizations_at_reset = 0;

  const internal::WorldImpl& w() const { return world->impl(); }
  const SimTK::State& state() const { return stepper ? stepper_state : integrator->getState(); }
};

Simulation::Simulation(std::shared_ptr<const World> world) : impl_(std::make_unique<Impl>()) {
  impl_->world = std::move(world);
  const auto& w = impl_->w();
  const PhysicsOptions& p = w.description.physics;
  if (p.integrator == "implicit-euler") {
    impl_->stepper = std::make_unique<internal::ImplicitEulerStepper>(w);
  } else if (p.integrator == "rk3") {
    impl_->integrator = std::make_unique<SimTK::RungeKutta3Integrator>(w.system);
  } else if (p.integrator == "rk2") {
    impl_->integrator = std::make_unique<SimTK::RungeKutta2Integrator>(w.system);
  } else if (p.integrator == "rk-feldberg") {
    impl_->integrator = std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(w.system);
  } else if (p.integrator == "verlet") {
    impl_->integrator = std::make_unique<SimTK::VerletIntegrator>(w.system);
  } else {
    impl_->integrator = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(w.system);
  }
  if (impl_->integrator) {
    impl_->integrator->setAccuracy(p.integrator_accuracy);
    impl_->integrator->setConstraintTolerance(1e-6);
    impl_->integrator->setMaximumStepSize(p.max_step_s);
    impl_->integrator->setMinimumStepSize(1e-8);
    impl_->integrator->setReturnEveryInternalStep(false);
  }
  Reset();
}

Simulation::~Simulation() = default;

void Simulation::Reset(const JointVector& q) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (!std::isfinite(q[i])) {
      throw std::invalid_argument("simulation: reset joint " + std::to_string(i) +
                                  " is not finite");
    }
  }
  const auto& w = impl_->w();
  const bool sleeping = w.description.physics.sleeping;
  SimTK::State state = w.default_state;
  state.setTime(0);
  w.SetJointPositions(state, q);
  state.updU() = 0;
  for (int c = 0; c < kNumCubes; ++c) {
    // Sleeping cubes start asleep, resting on the table; awake ones are put
    // at the layout's height and settle.
    const Eigen::Vector3d p = CubeRestPosition(c);
    const double z = sleeping ? w.cube_rest_z : p.z();
    const SimTK::MobilizedBody& cube = w.matter.getMobilizedBody(w.cubes[c]);
    cube.setQToFitTransform(state, SimTK::Transform(SimTK::Vec3(p.x(), p.y(), z)));
    if (sleeping) cube.lock(state, SimTK::Motion::Position);
  }
  SimTK::Vector& targets = w.controller->UpdTargets(state);
  const JointVector q_clamped = impl_->world->ClampToLimits(q);
  for (size_t i = 0; i < w.slots.size(); ++i) targets[static_cast<int>(i)] = q_clamped[w.slots[i]];
  if (impl_->stepper) {
    impl_->stepper_state = state;
    impl_->stepper->Reset(impl_->stepper_state);
  } else {
    impl_->integrator->initialize(state);
    impl_->steps_at_reset = impl_->integrator->getNumStepsTaken();
    impl_->attempts_at_reset = impl_->integrator->getNumStepsAttempted();
    impl_->realizations_at_reset = impl_->integrator->getNumRealizations();
  }
  impl_->steps = 0;
}

void Simulation::Step(const std::vector<double>& action) {
  const JointVector targets = ActionToJointTargets(*impl_->world, action);
  SimTK::State& state =
      impl_->stepper ? impl_->stepper_state : impl_->integrator->updAdvancedState();
  const std::vector<int>& slots = impl_->w().slots;
  SimTK::Vector& t = impl_->w().controller->UpdTargets(state);
  for (size_t i = 0; i < slots.size(); ++i) t[static_cast<int>(i)] = targets[slots[i]];
  if (impl_->integrator) impl_->integrator->reinitialize(SimTK::Stage::Dynamics, false);
  Advance();
}

void Simulation::StepHold() { Advance(); }

void Simulation::Advance() {
  // Control boundaries are exact multiples of 1/20 s, computed from the step
  // count so that no rounding accumulates.
  const double t_end = (impl_->steps + 1) / kControlHz;
  if (impl_->stepper) {
    SimTK::State& state = impl_->stepper_state;
    const double h = impl_->w().description.physics.fixed_step_s;
    impl_->stepper->Advance(state, static_cast<int>(std::lround(1.0 / (kControlHz * h))), t_end);
  } else {
    auto& integ = *impl_->integrator;
    while (integ.getTime() < t_end) {
      const SimTK::Integrator::SuccessfulStepStatus status = integ.stepTo(t_end, t_end);
      if (status == SimTK::Integrator::EndOfSimulation || integ.isSimulationOver()) {
        throw std::runtime_error(
            "simulation: integrator stopped at t = " + std::to_string(integ.getTime()) +
            " s: " + integ.getTerminationReasonString(integ.getTerminationReason()));
      }
    }
  }
  const SimTK::State& state = impl_->state();
  if (!AllFinite(state.getQ()) || !AllFinite(state.getU())) {
    throw std::runtime_error(
        "simulation: state became non-finite at t = " + std::to_string(state.getTime()) + " s");
  }
  ++impl_->steps;
}

int Simulation::step_count() const { return impl_->steps; }
double Simulation::time() const { return impl_->state().getTime(); }
const World& Simulation::world() const { return *impl_->world; }

RobotObservation Simulation::Robot() const {
  const auto& w = impl_->w();
  const SimTK::State& state = impl_->state();
  RobotObservation out;
  out.q = w.JointPositions(state);
  out.qd = w.JointVelocities(state);
  out.X_WTcp = ToEigen(w.LinkPose(state, w.tcp));
  return out;
}

JointVector Simulation::Targets() const {
  const std::vector<int>& slots = impl_->w().slots;
  const SimTK::Vector& t = impl_->w().controller->Targets(impl_->state());
  JointVector out{};
  for (size_t i = 0; i < slots.size(); ++i) out[slots[i]] = t[static_cast<int>(i)];
  return out;
}

std::vector<Eigen::Isometry3d> Simulation::CubePoses() const {
  const auto& w = impl_->w();
  std::vector<Eigen::Isometry3d> poses;
  for (const auto index : w.cubes) {
    poses.push_back(ToEigen(w.matter.getMobilizedBody(index).getBodyTransform(impl_->state())));
  }
  return poses;
}

std::vector<Eigen::Vector3d> Simulation::CubeVelocities() const {
  const auto& w = impl_->w();
  std::vector<Eigen::Vector3d> out;
  for (const auto index : w.cubes) {
    const SimTK::Vec3 v = w.matter.getMobilizedBody(index).getBodyOriginVelocity(impl_->state());
    out.emplace_back(v[0], v[1], v[2]);
  }
  return out;
}

ContactReport Simulation::Contacts() const {
  ContactReport report;
  impl_->w().contact->Report(impl_->state(), &report);
  return report;
}

std::vector<Eigen::Isometry3d> Simulation::VisualPoses() const {
  return impl_->w().VisualPoses(impl_->state());
}

Eigen::Isometry3d Simulation::WristCameraPose() const {
  const auto& w = impl_->w();
  return ToEigen(w.LinkPose(impl_->state(), w.wrist_camera));
}

std::string Simulation::StateBytes() const {
  const SimTK::State& state = impl_->state();
  std::string bytes;
  const auto append = [&bytes](const void* data, size_t n) {
    bytes.append(static_cast<const char*>(data), n);
  };
  const double t = state.getTime();
  append(&t, sizeof t);
  const auto append_vector = [&](const SimTK::Vector& v) {
    for (int i = 0; i < v.size(); ++i) {
      const double x = v[i];
      append(&x, sizeof x);
    }
  };
  append_vector(state.getQ());
  append_vector(state.getU());
  append_vector(impl_->w().controller->Targets(state));
  impl_->w().contact->AppendAnchorBytes(state, &bytes);
  if (impl_->stepper) {
    // Version 2: which cubes sleep, and how long the others have been at rest.
    for (const auto index : impl_->w().cubes) {
      bytes.push_back(impl_->w().matter.getMobilizedBody(index).isLocked(state) ? 1 : 0);
    }
    impl_->stepper->AppendStateBytes(&bytes);
  }
  return bytes;
}

std::uint64_t Simulation::StateHash() const {
  std::uint64_t hash = 1469598103934665603ull;  // FNV-1a 64
  for (const unsigned char c : StateBytes()) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

std::array<bool, kNumCubes> Simulation::SleepingCubes() const {
  std::array<bool, kNumCubes> asleep{};
  const auto& w = impl_->w();
  for (int c = 0; c < kNumCubes; ++c) {
    asleep[c] = w.matter.getMobilizedBody(w.cubes[c]).isLocked(impl_->state());
  }
  return asleep;
}

// The implicit stepper takes every step it attempts, with one realization.
long long Simulation::integrator_steps() const {
  return impl_->stepper ? impl_->stepper->steps()
                        : impl_->integrator->getNumStepsTaken() - impl_->steps_at_reset;
}
long long Simulation::integrator_attempts() const {
  return impl_->stepper ? impl_->stepper->steps()
                        : impl_->integrator->getNumStepsAttempted() - impl_->attempts_at_reset;
}
long long Simulation::integrator_realizations() const {
  return impl_->stepper ? impl_->stepper->steps()
                        : impl_->integrator->getNumRealizations() - impl_->realizations_at_reset;
}

}  // namespace wiser::scenes
