// The fixed-step, linearly implicit Euler integrator of physics version 2,
// with sleeping cubes.
//
// One step of length h from (q0, u0): Simbody's forward dynamics gives the
// accelerations a0 at (q0, u0) (one force realization per step); the contact
// force element gives the derivatives of its forces with respect to the
// bodies' velocities and displacements, the joint drives their PD gains. With
// M the mass matrix, D = -df/du and K = -df/dq (both in generalized-speed
// coordinates) the step solves
//
//   (M + h D + h^2 K) du = h M a0 - h^2 K u0,   u1 = u0 + du,
//   q1 = q0 + h N(q0) u1,
//
// which is backward Euler on the velocities with the forces linearized about
// (q0, u0) (the "large steps" scheme of Baraff and Witkin, SIGGRAPH 1998).
// The drives' damping (time constants of about 2 ms at the wrist) and the
// contact springs (about 1.3 ms periods) then no longer bound the step as
// they bound an explicit integrator's. Friction anchors are updated after each
// step from the evaluation at its start. M is formed from the bodies' spatial
// inertias and Jacobians (M = sum J^T Phi J: exact for a tree without
// constraints, which is why this integrator refuses a mimic constraint).
//
// Sleeping cubes: before each step a cube that has been at rest (speed and
// spin below thresholds) for sleep_after_s, with no robot collision box or
// moving cube near it, is locked (Simbody's MobilizedBody::lock: its
// mobilities drop out of the dynamics and its contacts with the table are not
// evaluated); a locked cube is unlocked, at rest, as soon as something comes
// within the margin. In an episode of the benchmark three of the four cubes
// are never touched.
//
// The stepper holds the episode's sleep counters; the State (owned by the
// caller, Simulation) holds everything else. Not thread-safe.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Simbody.h>

namespace wiser::scenes::internal {

struct WorldImpl;

class ImplicitEulerStepper {
 public:
  explicit ImplicitEulerStepper(const WorldImpl& world);

  // Starts an episode on `state` (time, q, u and targets set; sleeping cubes
  // already locked by the caller). Clears the sleep counters and statistics.
  void Reset(SimTK::State& state);

  // Advances `state` by `steps` steps of the options' fixed_step_s to time
  // `t_end` (given exactly, so that rounding does not accumulate), ending
  // realized to Velocity. Throws std::runtime_error if the linear system is
  // singular.
  void Advance(SimTK::State& state, int steps, double t_end);

  long long steps() const { return steps_; }

  // Appends the sleep counters' exact bytes (for state hashes).
  void AppendStateBytes(std::string* bytes) const;

 private:
  // The moving part of the system: the free generalized speeds (mobilizers
  // not locked) and, per body, the free speeds that move it (its own and its
  // ancestors'). Changes only when a cube falls asleep or wakes.
  struct ActiveSet {
    std::vector<int> u;                            // free generalized speed indices
    std::vector<SimTK::MobilizedBodyIndex> owner;  // per free speed: its mobilizer
    std::vector<int> local;                        // per free speed: index within it
    std::vector<std::vector<int>> columns;         // per body: indices into `u`
    std::vector<int> column_of;                    // per generalized speed: index or -1
  };
  ActiveSet FindActive(const SimTK::State& state) const;
  void BodyJacobians(const SimTK::State& state);  // fills jacobian_
  void UpdateSleep(SimTK::State& state);
  void Step(SimTK::State& state, double t1);

  const WorldImpl& world_;
  double h_ = 0;
  int sleep_steps_ = 0;       // steps at rest before a cube sleeps
  std::vector<int> at_rest_;  // per cube: consecutive steps at rest
  long long steps_ = 0;
  // Scratch, rebuilt every step (kept to avoid reallocation).
  ActiveSet active_;
  bool active_stale_ = true;
  std::vector<std::vector<SimTK::SpatialVec>> jacobian_;  // [body][free speed]
  std::vector<std::pair<SimTK::SpatialVec, SimTK::Vec3>> hinge_;
};

}  // namespace wiser::scenes::internal
