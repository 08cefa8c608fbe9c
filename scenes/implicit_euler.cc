#include "scenes/implicit_euler.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <Eigen/LU>

#include "scenes/world_impl.h"

namespace wiser::scenes::internal {
namespace {

double Dot(const SimTK::SpatialVec& a, const SimTK::SpatialVec& b) {
  return SimTK::dot(a[0], b[0]) + SimTK::dot(a[1], b[1]);
}

// The 6x6 matrix of a spatial inertia about the body origin, in G, for
// (angular, linear) velocities: [[I_o, m [c]x], [-m [c]x, m 1]]. (Written
// out rather than SpatialInertia::toSpatialMat, which trips GCC 12's
// -Warray-bounds inside Simbody's headers.)
SimTK::SpatialMat SpatialInertiaMatrix(const SimTK::SpatialInertia& inertia) {
  const double m = inertia.getMass();
  const SimTK::Mat33 mcx = SimTK::crossMat(m * inertia.getMassCenter());
  const SimTK::Mat33 m_identity(m, 0, 0, 0, m, 0, 0, 0, m);
  return SimTK::SpatialMat(m * inertia.getUnitInertia().toMat33(), mcx, -mcx, m_identity);
}

}  // namespace

ImplicitEulerStepper::ActiveSet ImplicitEulerStepper::FindActive(const SimTK::State& state) const {
  const SimTK::SimbodyMatterSubsystem& matter = world_.matter;
  ActiveSet active;
  const int nb = matter.getNumBodies();
  std::vector<std::vector<int>> own(nb);
  for (SimTK::MobilizedBodyIndex b(1); b < nb; ++b) {
    const SimTK::MobilizedBody& mobod = matter.getMobilizedBody(b);
    if (mobod.isLocked(state)) continue;
    for (int k = 0; k < mobod.getNumU(state); ++k) {
      own[b].push_back(static_cast<int>(active.u.size()));
      active.u.push_back(mobod.getFirstUIndex(state) + k);
      active.owner.push_back(b);
      active.local.push_back(k);
    }
  }
  active.columns.resize(nb);
  for (SimTK::MobilizedBodyIndex b(1); b < nb; ++b) {
    for (SimTK::MobilizedBodyIndex a = b; a != SimTK::GroundIndex;
         a = matter.getMobilizedBody(a).getParentMobilizedBody().getMobilizedBodyIndex()) {
      active.columns[b].insert(active.columns[b].end(), own[a].begin(), own[a].end());
    }
  }
  active.column_of.assign(state.getNU(), -1);
  for (size_t j = 0; j < active.u.size(); ++j) active.column_of[active.u[j]] = static_cast<int>(j);
  return active;
}

void ImplicitEulerStepper::BodyJacobians(const SimTK::State& state) {
  // Each free u moves its own body by the mobilizer's hinge column (the
  // cross-body velocity per unit u, at the body origin, in G) and every
  // descendant by the same spatial velocity shifted to its origin.
  const SimTK::SimbodyMatterSubsystem& matter = world_.matter;
  const int nb = matter.getNumBodies();
  const int n = static_cast<int>(active_.u.size());
  jacobian_.resize(nb);
  hinge_.resize(n);
  for (int j = 0; j < n; ++j) {
    const SimTK::MobilizedBody& owner = matter.getMobilizedBody(active_.owner[j]);
    hinge_[j].first = owner.getHCol(state, SimTK::MobilizerUIndex(active_.local[j]));
    hinge_[j].second = owner.getBodyOriginLocation(state);
  }
  for (SimTK::MobilizedBodyIndex b(1); b < nb; ++b) {
    jacobian_[b].resize(n);
    const SimTK::Vec3 o_b = matter.getMobilizedBody(b).getBodyOriginLocation(state);
    for (const int j : active_.columns[b]) {
      const SimTK::SpatialVec& H = hinge_[j].first;
      jacobian_[b][j] = SimTK::SpatialVec(H[0], H[1] + H[0] % (o_b - hinge_[j].second));
    }
  }
}

ImplicitEulerStepper::ImplicitEulerStepper(const WorldImpl& world)
    : world_(world), at_rest_(world.cubes.size(), 0) {
  const PhysicsOptions& p = world.description.physics;
  h_ = p.fixed_step_s;
  sleep_steps_ = static_cast<int>(std::ceil(p.sleep_after_s / h_ - 1e-9));
}

void ImplicitEulerStepper::Reset(SimTK::State& state) {
  std::fill(at_rest_.begin(), at_rest_.end(), 0);
  active_stale_ = true;
  steps_ = 0;
  world_.system.realize(state, SimTK::Stage::Velocity);
}

void ImplicitEulerStepper::Advance(SimTK::State& state, int steps, double t_end) {
  const double t0 = state.getTime();
  for (int i = 0; i < steps; ++i) {
    if (world_.description.physics.sleeping) UpdateSleep(state);
    Step(state, i + 1 == steps ? t_end : t0 + (i + 1) * h_);
  }
  world_.system.realize(state, SimTK::Stage::Velocity);
}

void ImplicitEulerStepper::UpdateSleep(SimTK::State& state) {
  const PhysicsOptions& p = world_.description.physics;
  const SimTK::SimbodyMatterSubsystem& matter = world_.matter;
  const PenaltyContact& contact = *world_.contact;
  world_.system.realize(state, SimTK::Stage::Velocity);
  // What can disturb a cube: the robot, and awake cubes that move or that
  // the robot is near. Two cubes at rest side by side may both sleep.
  const unsigned near_robot = contact.CubesNear(state, p.sleep_margin_m, h_, 0);
  unsigned asleep = 0, moving = 0;
  for (size_t c = 0; c < world_.cubes.size(); ++c) {
    const SimTK::MobilizedBody& cube = matter.getMobilizedBody(world_.cubes[c]);
    if (cube.isLocked(state)) {
      asleep |= 1u << c;
    } else if (cube.getBodyOriginVelocity(state).norm() >= p.sleep_speed_m_s ||
               cube.getBodyAngularVelocity(state).norm() >= p.sleep_spin_rad_s) {
      moving |= 1u << c;
    }
  }
  const unsigned disturbing = ~asleep & (moving | near_robot);
  const unsigned near = contact.CubesNear(state, p.sleep_margin_m, h_, disturbing);
  // Decide from the state as it is, then lock and unlock (either lowers the
  // state's stage to Model).
  std::vector<int> wake, sleep;
  for (size_t c = 0; c < world_.cubes.size(); ++c) {
    const unsigned bit = 1u << c;
    if (asleep & bit) {
      if (near & bit) wake.push_back(static_cast<int>(c));
      continue;
    }
    at_rest_[c] = (moving | near) & bit ? 0 : at_rest_[c] + 1;
    if (at_rest_[c] > sleep_steps_) sleep.push_back(static_cast<int>(c));
  }
  if (!wake.empty() || !sleep.empty()) active_stale_ = true;
  for (const int c : wake) {
    matter.getMobilizedBody(world_.cubes[c]).unlock(state);  // wakes at rest (u = 0)
    at_rest_[c] = 0;
  }
  for (const int c : sleep) {
    matter.getMobilizedBody(world_.cubes[c]).lock(state, SimTK::Motion::Position);
    at_rest_[c] = 0;
  }
}

void ImplicitEulerStepper::Step(SimTK::State& state, double t1) {
  const SimTK::SimbodyMatterSubsystem& matter = world_.matter;
  world_.system.realize(state, SimTK::Stage::Acceleration);
  if (active_stale_) {
    active_ = FindActive(state);
    active_stale_ = false;
  }
  const ActiveSet& active = active_;
  const int n = static_cast<int>(active.u.size());
  const int nb = matter.getNumBodies();
  BodyJacobians(state);
  const auto& J = jacobian_;

  // M = sum_b J_b^T Phi_b J_b over the columns that move each body.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (SimTK::MobilizedBodyIndex b(1); b < nb; ++b) {
    const std::vector<int>& cols = active.columns[b];
    if (cols.empty()) continue;
    const SimTK::SpatialMat Phi =
        SpatialInertiaMatrix(matter.getMobilizedBody(b).getBodySpatialInertiaInGround(state));
    for (const int j : cols) {
      const SimTK::SpatialVec PhiJ = Phi * J[b][j];
      for (const int i : cols) M(i, j) += Dot(J[b][i], PhiJ);
    }
  }
  // D = -df/du and K = -df/dq: the drives' and limit stops' gains, then the
  // contact blocks.
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n, n), K = Eigen::MatrixXd::Zero(n, n);
  for (const auto& gains : {world_.controller->Gains(state), world_.StopGains(state)}) {
    for (const JointGains& g : gains) {
      const int j = active.column_of[g.u];
      if (j < 0) continue;
      D(j, j) += g.damping;
      K(j, j) += g.stiffness;
    }
  }
  for (const ContactJacobianBlock& block : world_.contact->Jacobian(state)) {
    const std::vector<int>& rows = active.columns[block.row];
    const std::vector<int>& cols = active.columns[block.col];
    for (const int j : cols) {
      const SimTK::SpatialVec dV = block.dF_dV * J[block.col][j];
      const SimTK::SpatialVec dX = block.dF_dX * J[block.col][j];
      for (const int i : rows) {
        D(i, j) -= Dot(J[block.row][i], dV);
        K(i, j) -= Dot(J[block.row][i], dX);
      }
    }
  }

  const SimTK::Vector& u0 = state.getU();
  const SimTK::Vector& udot = state.getUDot();
  Eigen::VectorXd a0(n), u0_active(n);
  for (int j = 0; j < n; ++j) {
    a0[j] = udot[active.u[j]];
    u0_active[j] = u0[active.u[j]];
  }
  const double h = h_;
  const Eigen::MatrixXd A = M + h * D + (h * h) * K;
  const Eigen::VectorXd rhs = h * (M * a0) - (h * h) * (K * u0_active);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
  const Eigen::VectorXd du = lu.solve(rhs);
  if (!du.allFinite()) {
    throw std::runtime_error("simulation: implicit step failed (singular system) at t = " +
                             std::to_string(state.getTime()) + " s");
  }

  SimTK::Vector u1 = u0;
  for (int j = 0; j < n; ++j) u1[active.u[j]] += du[j];
  SimTK::Vector qdot;
  matter.multiplyByN(state, false, u1, qdot);
  SimTK::Vector q1 = state.getQ();
  q1 += h * qdot;

  state.autoUpdateDiscreteVariables();  // friction anchors from this evaluation
  state.updU() = u1;
  state.updQ() = q1;
  state.setTime(t1);
  world_.system.projectQ(state, 1e-10);  // unit quaternions; realizes Position
  ++steps_;
}

void ImplicitEulerStepper::AppendStateBytes(std::string* bytes) const {
  for (const int n : at_rest_) {
    const std::int32_t v = n;
    bytes->append(reinterpret_cast<const char*>(&v), sizeof v);
  }
}

}  // namespace wiser::scenes::internal
