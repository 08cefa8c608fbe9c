// Penalty contact with elastic-anchor friction between cubes, table and robot.
//
// One Force::Custom element evaluates every contact in the scene as sample
// points against boxes or the table plane:
//   - 26 points on each cube's surface vs the table plane, vs the other cubes'
//     boxes, and vs the hand's collision boxes (not the finger pads, whose
//     nearest-face normals would hold a slipping cube up like a shelf);
//   - a grid on each finger pad's inner face, plus the pad's corners, vs each
//     cube's box;
//   - the corners of the robot's collision boxes vs the table plane.
// Normal force per point: fn = kn d (1 + cn d') >= 0 (linear spring with
// Hunt-Crossley damping). Friction per point: a tangential spring of stiffness
// kt (plus damping ct) to an anchor on the other surface, capped at mu fn;
// when capped the anchor slides. Anchors live in an auto-update discrete
// variable of the State, refreshed after every accepted integrator step, which
// gives true stiction with smooth, non-stiff equations. Why this model and
// these numbers: docs/simulation.md.
//
// For the implicit integrator (physics version 2) each evaluation also
// records the derivatives of the contact forces with respect to the bodies'
// velocities and displacements (ContactJacobian), and contacts between two
// things that cannot move (the table, sleeping cubes) are skipped.
#pragma once

#include <string>
#include <vector>

#include <Simbody.h>

#include "scenes/world.h"

namespace wiser::scenes {

struct ContactReport;

namespace internal {

enum class ContactRole { kTable, kCube, kFinger, kRobot };

struct ContactBox {
  SimTK::MobilizedBodyIndex body;
  SimTK::Transform X_BBox;  // box frame in body frame
  SimTK::Vec3 half;         // half extents
  ContactRole role = ContactRole::kRobot;
  int index = 0;  // cube slot, finger index (0 left, 1 right)
};

struct ContactPointSet {
  SimTK::MobilizedBodyIndex body;
  std::vector<SimTK::Vec3> points;  // in body frame
  ContactRole role = ContactRole::kRobot;
  int index = 0;
};

struct ContactScene {
  std::vector<ContactBox> cubes;        // one per cube slot
  std::vector<ContactBox> robot_boxes;  // hand and pads (pads have role kFinger)
  std::vector<ContactPointSet> pads;    // inner-face grids, role kFinger
  // Closing direction of each pad in its body frame (unit).
  std::vector<SimTK::Vec3> pad_closing_B;
};

// Derivatives of the spatial contact force on body `row` (at its origin, in
// G) with respect to the spatial velocity (dF_dV) and a small spatial
// displacement (dF_dX: rotation, then translation, in G) of body `col`, summed
// over every contact point between them. Rows and columns are Simbody's
// SpatialVec order (angular, linear).
struct ContactJacobianBlock {
  SimTK::MobilizedBodyIndex row, col;
  SimTK::SpatialMat dF_dV, dF_dX;
};

class PenaltyContact : public SimTK::Force::Custom::Implementation {
 public:
  PenaltyContact(const SimTK::SimbodyMatterSubsystem& matter,
                 const SimTK::GeneralForceSubsystem& forces, const ContactScene& scene,
                 const PhysicsOptions& options);

  void realizeTopology(SimTK::State& state) const override;
  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>& particle_forces,
                 SimTK::Vector& mobility_forces) const override;
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

  // The report of the contacts at `state` (realized to Velocity).
  void Report(const SimTK::State& state, ContactReport* report) const;

  // Number of points currently stuck or sliding, for diagnostics.
  int ActiveContacts(const SimTK::State& state) const;

  // Appends the exact bytes of the anchors (for state hashes).
  void AppendAnchorBytes(const SimTK::State& state, std::string* bytes) const;

  // The force derivatives of the last evaluation at `state` (realized to
  // Dynamics); empty unless the options' integrator is "implicit-euler".
  const std::vector<ContactJacobianBlock>& Jacobian(const SimTK::State& state) const;

  // Bit c set: cube c has a robot collision box, or a cube whose bit is set
  // in `from_cubes`, within `margin` of its bounding sphere, after widening
  // the gap by twice the distance each of the two covers in `dt` at its
  // current speed (`state` realized to Velocity).
  unsigned CubesNear(const SimTK::State& state, double margin, double dt,
                     unsigned from_cubes) const;

  struct Anchor {
    SimTK::Vec3 p_T{0};  // anchor in the target body's frame
    bool active = false;
  };

 private:
  struct Pair {
    int point_set = 0;  // index into point_sets_
    int target = -1;    // index into targets_, -1 = table plane
    double mu = 0;
    double kn = 0;       // normal stiffness per point
    int first_slot = 0;  // anchors [first_slot, first_slot + points)
  };
  struct BodyKinematics {
    SimTK::Transform X_GB;
    SimTK::SpatialVec V_GB;
  };

  void Evaluate(const SimTK::State& state, std::vector<Anchor>* next_anchors,
                SimTK::Vector_<SimTK::SpatialVec>* body_forces, ContactReport* report,
                std::vector<ContactJacobianBlock>* jacobian) const;

  const SimTK::SimbodyMatterSubsystem& matter_;
  const SimTK::GeneralForceSubsystem& forces_;
  PhysicsOptions options_;
  std::vector<SimTK::MobilizedBodyIndex> bodies_;  // bodies whose kinematics we need
  std::vector<ContactPointSet> point_sets_;        // body field re-mapped to bodies_ slot
  std::vector<int> point_set_body_;                // slot in bodies_
  std::vector<SimTK::Vec3> point_set_centre_;      // bounding sphere centre (body frame)
  std::vector<double> point_set_radius_;
  std::vector<ContactBox> targets_;
  std::vector<int> target_body_;
  std::vector<Pair> pairs_;
  std::vector<SimTK::Vec3> pad_closing_B_;
  std::vector<int> pad_body_;
  int num_slots_ = 0;
  bool linearize_ = false;    // record ContactJacobian (implicit-euler)
  bool skip_static_ = false;  // skip pairs of locked bodies and the table (sleeping)
  mutable SimTK::DiscreteVariableIndex anchors_index_;
  mutable SimTK::CacheEntryIndex jacobian_index_;
};

}  // namespace internal
}  // namespace wiser::scenes
