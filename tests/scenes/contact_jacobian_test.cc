// The force derivatives that physics version 2's implicit integrator relies
// on, against central finite differences of the contact forces themselves,
// for a cube squeezed between the finger pads and resting on the table, with
// the friction springs sticking and sliding. Uses the Simbody internals of
// the world (world_impl.h), hence its own C++17 binary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "scenes/simulation.h"
#include "scenes/world_impl.h"
#include "tasks/grasp_check.h"
#include "tests/support/test_world.h"

namespace wiser::scenes::internal {
namespace {

const ContactJacobianBlock* FindBlock(const std::vector<ContactJacobianBlock>& blocks,
                                      SimTK::MobilizedBodyIndex row,
                                      SimTK::MobilizedBodyIndex col) {
  for (const auto& b : blocks) {
    if (b.row == row && b.col == col) return &b;
  }
  return nullptr;
}

// Column k of a spatial matrix, as a spatial vector.
SimTK::SpatialVec Column(const SimTK::SpatialMat& m, int k) {
  const int block = k / 3, axis = k % 3;
  return SimTK::SpatialVec(m(0, block).col(axis), m(1, block).col(axis));
}

double MaxAbs(const SimTK::SpatialVec& v) {
  double m = 0;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k) m = std::max(m, std::abs(v[i][k]));
  return m;
}

class ContactJacobian : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    world_ = testing::DefaultTestWorld();
    const WorldImpl& w = world_->impl();
    ASSERT_EQ(w.description.physics.integrator, "implicit-euler");
    // The arm where the grasp check closes on cube 1, the fingers 1.2 mm
    // into the cube's sides, cube 1 awake on the table, the others asleep.
    const std::vector<tasks::GraspCheckStep> plan = tasks::PlanGraspCheck(world_);
    std::vector<double> at_cube;
    for (const auto& step : plan) {
      if (step.phase == tasks::GraspPhase::kDown) at_cube = step.action;
    }
    JointVector q{};
    for (int i = 0; i < kNumArmJoints; ++i) q[i] = at_cube[i];
    q[7] = q[8] = 0.0188;
    state_ = w.default_state;
    w.SetJointPositions(state_, q);
    state_.updU() = 0;
    for (int c = 0; c < kNumCubes; ++c) {
      const Eigen::Vector3d p = CubeRestPosition(c);
      const SimTK::MobilizedBody& cube = w.matter.getMobilizedBody(w.cubes[c]);
      cube.setQToFitTransform(state_,
                              SimTK::Transform(SimTK::Vec3(p.x(), p.y(), w.cube_rest_z - 2e-5)));
      if (c != 1) cube.lock(state_, SimTK::Motion::Position);
    }
    // Anchors where the points touch now: every spring starts relaxed.
    w.system.realize(state_, SimTK::Stage::Dynamics);
    state_.autoUpdateDiscreteVariables();
    const SimTK::MobilizedBody& cube = w.matter.getMobilizedBody(w.cubes[1]);
    if (GetParam()) {
      // Sliding: lift the cube 3 mm between the pads, which stretches their
      // springs beyond mu fn / kt (and takes it off the table).
      cube.setQToFitTransform(
          state_, SimTK::Transform(cube.getBodyOriginLocation(state_) + SimTK::Vec3(0, 0, 0.003)));
    }
    // Some motion, so that the dampers act too.
    cube.setUToFitVelocity(
        state_, SimTK::SpatialVec(SimTK::Vec3(0.3, -0.2, 0.1), SimTK::Vec3(0.01, -0.02, -0.005)));
    for (int f = 0; f < 2; ++f) {
      w.matter.getMobilizedBody(w.robot.coordinates[w.actuated[7 + f]].body)
          .setOneU(state_, 0, f == 0 ? -0.01 : 0.02);
    }
  }

  // Total rigid-body forces at `state` (only contact forces depend on the
  // cube's velocity or, besides its constant weight, its position).
  SimTK::Vector_<SimTK::SpatialVec> Forces(const SimTK::State& state) const {
    world_->impl().system.realize(state, SimTK::Stage::Dynamics);
    return world_->impl().system.getRigidBodyForces(state, SimTK::Stage::Dynamics);
  }

  std::shared_ptr<const World> world_;
  SimTK::State state_;
};

TEST_P(ContactJacobian, MatchesFiniteDifferences) {
  const WorldImpl& w = world_->impl();
  const SimTK::MobilizedBodyIndex cube = w.cubes[1];
  const std::vector<ContactJacobianBlock> blocks = [&] {
    Forces(state_);
    return w.contact->Jacobian(state_);
  }();
  std::vector<SimTK::MobilizedBodyIndex> rows = {cube};
  for (int f = 0; f < 2; ++f) rows.push_back(w.robot.coordinates[w.actuated[7 + f]].body);
  for (const auto row : rows) {
    ASSERT_NE(FindBlock(blocks, row, cube), nullptr) << "no block for body " << row;
  }
  const SimTK::MobilizedBody& cube_body = w.matter.getMobilizedBody(cube);
  // The contact forces at the state itself, less the bodies' weights.
  auto f0 = Forces(state_);
  for (const auto row : rows) {
    const SimTK::MobilizedBody& b = w.matter.getMobilizedBody(row);
    f0[row][1] -= b.getBodyMass(state_) * SimTK::Vec3(0, 0, -9.81);
  }
  const int u0 = cube_body.getFirstUIndex(state_);
  const double eps_v = 1e-6, eps_x = 1e-8;
  for (int k = 0; k < 6; ++k) {
    // Velocity: the cube's u are (angular, linear) velocity in G.
    SimTK::State plus = state_, minus = state_;
    plus.updU()[u0 + k] += eps_v;
    minus.updU()[u0 + k] -= eps_v;
    const auto f_plus = Forces(plus), f_minus = Forces(minus);
    for (const auto row : rows) {
      const SimTK::SpatialVec fd = (f_plus[row] - f_minus[row]) / (2 * eps_v);
      const SimTK::SpatialVec analytic = Column(FindBlock(blocks, row, cube)->dF_dV, k);
      EXPECT_LE(MaxAbs(analytic - fd), 1e-4 * std::max(1.0, MaxAbs(fd)))
          << "dF/dV, body " << row << ", column " << k << ": analytic " << analytic << " vs " << fd;
    }
    // Displacement: translations only. Rotations of a box also turn its
    // face normals (geometric stiffness, fn per radian), which the
    // linearization leaves out; so does it the motion of the point where
    // each force acts (c = p + depth n moves with the face), which changes
    // moments by up to the force itself per metre of displacement.
    if (k < 3) continue;
    SimTK::Vec3 shift(0);
    shift[k - 3] = eps_x;
    SimTK::State x_plus = state_, x_minus = state_;
    const SimTK::Transform X = cube_body.getBodyTransform(state_);
    cube_body.setQToFitTransform(x_plus, SimTK::Transform(X.R(), X.p() + shift));
    cube_body.setQToFitTransform(x_minus, SimTK::Transform(X.R(), X.p() - shift));
    const auto g_plus = Forces(x_plus), g_minus = Forces(x_minus);
    double force_scale = 0;  // N: the pads' contact forces
    for (const auto row : rows) force_scale = std::max(force_scale, f0[row][1].norm());
    for (const auto row : rows) {
      const SimTK::SpatialVec fd = (g_plus[row] - g_minus[row]) / (2 * eps_x);
      const SimTK::SpatialVec analytic = Column(FindBlock(blocks, row, cube)->dF_dX, k);
      const double tolerance = 1e-3 * std::max(1.0, MaxAbs(fd));
      if (GetParam()) {
        // Sliding: the cap and the points nearest the pads' edges leave the
        // force's derivatives right only to within 0.1 % of the contact's
        // stiffness (kn per point, thousands of N/m), e.g. 10 N/m along the
        // sliding direction.
        const double stiffness = FindBlock(blocks, row, cube)->dF_dX(1, 1).norm();
        EXPECT_LE((analytic[1] - fd[1]).norm(), 1e-3 * stiffness)
            << "dF/dX, body " << row << ", column " << k << ": analytic " << analytic << " vs "
            << fd;
        continue;
      }
      EXPECT_LE((analytic[1] - fd[1]).norm(), tolerance)
          << "dF/dX force, body " << row << ", column " << k << ": analytic " << analytic << " vs "
          << fd;
      EXPECT_LE((analytic[0] - fd[0]).norm(), tolerance + 2 * force_scale)
          << "dF/dX moment, body " << row << ", column " << k << ": analytic " << analytic << " vs "
          << fd;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Friction, ContactJacobian, ::testing::Values(false, true),
                         [](const auto& info) {
                           return std::string(info.param ? "Sliding" : "Sticking");
                         });

}  // namespace
}  // namespace wiser::scenes::internal
