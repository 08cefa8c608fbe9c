#include "scenes/contact_force.h"

#include <algorithm>
#include <cmath>

#include "scenes/simulation.h"

namespace wiser::scenes::internal {
namespace {

using SimTK::Vec3;

// Points on the surface of a box with `n` points per edge (n >= 2): the
// corners, edges and faces of an n x n x n lattice, interior excluded.
std::vector<Vec3> BoxSurfacePoints(const Vec3& half, int n) {
  std::vector<Vec3> points;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        if (i != 0 && i != n - 1 && j != 0 && j != n - 1 && k != 0 && k != n - 1) continue;
        const auto coord = [n](int a, double h) { return h * (2.0 * a / (n - 1) - 1.0); };
        points.emplace_back(coord(i, half[0]), coord(j, half[1]), coord(k, half[2]));
      }
  return points;
}

std::vector<Vec3> BoxCorners(const ContactBox& box) {
  std::vector<Vec3> points;
  for (int i = 0; i < 8; ++i) {
    const Vec3 local((i & 1 ? 1 : -1) * box.half[0], (i & 2 ? 1 : -1) * box.half[1],
                     (i & 4 ? 1 : -1) * box.half[2]);
    points.push_back(box.X_BBox * local);
  }
  return points;
}

int BodySlot(std::vector<SimTK::MobilizedBodyIndex>& bodies, SimTK::MobilizedBodyIndex body) {
  const auto it = std::find(bodies.begin(), bodies.end(), body);
  if (it != bodies.end()) return static_cast<int>(it - bodies.begin());
  bodies.push_back(body);
  return static_cast<int>(bodies.size()) - 1;
}

}  // namespace

PenaltyContact::PenaltyContact(const SimTK::SimbodyMatterSubsystem& matter,
                               const SimTK::GeneralForceSubsystem& forces,
                               const ContactScene& scene, const PhysicsOptions& options)
    : matter_(matter), forces_(forces), options_(options), pad_closing_B_(scene.pad_closing_B) {
  const auto add_points = [&](ContactPointSet set) {
    Vec3 centre(0);
    for (const auto& p : set.points) centre += p;
    centre /= static_cast<double>(set.points.size());
    double radius = 0;
    for (const auto& p : set.points) radius = std::max(radius, (p - centre).norm());
    point_set_body_.push_back(BodySlot(bodies_, set.body));
    point_set_centre_.push_back(centre);
    point_set_radius_.push_back(radius);
    point_sets_.push_back(std::move(set));
    return static_cast<int>(point_sets_.size()) - 1;
  };
  const auto add_target = [&](const ContactBox& box) {
    target_body_.push_back(BodySlot(bodies_, box.body));
    targets_.push_back(box);
    return static_cast<int>(targets_.size()) - 1;
  };
  const auto add_pair = [&](int set, int target, double mu) {
    const bool robot_cube = (point_sets_[set].role == ContactRole::kCube && target >= 0 &&
                             targets_[target].role != ContactRole::kCube) ||
                            (point_sets_[set].role == ContactRole::kFinger && target >= 0);
    const double kn = robot_cube ? options.finger_stiffness : options.contact_stiffness;
    pairs_.push_back(Pair{set, target, mu, kn, num_slots_});
    num_slots_ += static_cast<int>(point_sets_[set].points.size());
  };

  std::vector<int> cube_targets, robot_targets;
  for (const auto& cube : scene.cubes) cube_targets.push_back(add_target(cube));
  for (const auto& box : scene.robot_boxes) robot_targets.push_back(add_target(box));

  for (size_t c = 0; c < scene.cubes.size(); ++c) {
    const ContactBox& cube = scene.cubes[c];
    ContactPointSet surface{cube.body, {}, ContactRole::kCube, cube.index};
    for (const auto& p : BoxSurfacePoints(cube.half, options.cube_face_grid)) {
      surface.points.push_back(cube.X_BBox * p);
    }
    const int set = add_points(surface);
    add_pair(set, -1, options.mu_cube_table);
    for (size_t other = 0; other < scene.cubes.size(); ++other) {
      if (other != c) add_pair(set, cube_targets[other], options.mu_cube_cube);
    }
    // Cube points meet the hand's boxes but not the finger pads: a cube
    // point entering a pad box from its top would take the pad's top face as
    // the nearest one and hold a slipping cube up like a shelf. Pads meet
    // cubes through their own points below.
    for (size_t r = 0; r < scene.robot_boxes.size(); ++r) {
      if (scene.robot_boxes[r].role == ContactRole::kFinger) continue;
      add_pair(set, robot_targets[r], options.mu_finger_cube);
    }
  }
  for (ContactPointSet pad : scene.pads) {
    // The pad's corners too, so a finger landing on a cube's top is stopped.
    for (const auto& box : scene.robot_boxes) {
      if (box.role == ContactRole::kFinger && box.index == pad.index && box.body == pad.body) {
        for (const auto& corner : BoxCorners(box)) pad.points.push_back(corner);
      }
    }
    const int set = add_points(pad);
    pad_body_.push_back(point_set_body_[set]);
    for (int target : cube_targets) add_pair(set, target, options.mu_finger_cube);
  }
  for (const auto& box : scene.robot_boxes) {
    ContactPointSet corners{box.body, BoxCorners(box), box.role, box.index};
    add_pair(add_points(corners), -1, options.mu_robot_table);
  }
  for (size_t s = 0; s < point_sets_.size(); ++s) point_sets_[s].body = bodies_[point_set_body_[s]];
}

void PenaltyContact::realizeTopology(SimTK::State& state) const {
  anchors_index_ = forces_.allocateAutoUpdateDiscreteVariable(
      state, SimTK::Stage::Dynamics,
      new SimTK::Value<std::vector<Anchor>>(std::vector<Anchor>(num_slots_)),
      SimTK::Stage::Dynamics);
}

void PenaltyContact::calcForce(const SimTK::State& state,
                               SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                               SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const {
  auto& next = SimTK::Value<std::vector<Anchor>>::updDowncast(
                   forces_.updDiscreteVarUpdateValue(state, anchors_index_))
                   .upd();
  Evaluate(state, &next, &body_forces, nullptr);
  forces_.markDiscreteVarUpdateValueRealized(state, anchors_index_);
}

void PenaltyContact::Report(const SimTK::State& state, ContactReport* report) const {
  *report = ContactReport{};
  for (auto& finger : report->finger_cube_force_W) {
    for (auto& force : finger) force.setZero();
  }
  for (auto& d : report->finger_closing_W) d.setZero();
  Evaluate(state, nullptr, nullptr, report);
  for (size_t f = 0; f < pad_body_.size() && f < 2; ++f) {
    const auto& mobod = matter_.getMobilizedBody(bodies_[pad_body_[f]]);
    const Vec3 d = mobod.getBodyRotation(state) * pad_closing_B_[f];
    report->finger_closing_W[f] = Eigen::Vector3d(d[0], d[1], d[2]);
  }
}

int PenaltyContact::ActiveContacts(const SimTK::State& state) const {
  const auto& anchors = SimTK::Value<std::vector<Anchor>>::downcast(
                            forces_.getDiscreteVariable(state, anchors_index_))
                            .get();
  return static_cast<int>(
      std::count_if(anchors.begin(), anchors.end(), [](const Anchor& a) { return a.active; }));
}

void PenaltyContact::AppendAnchorBytes(const SimTK::State& state, std::string* bytes) const {
  const auto& anchors = SimTK::Value<std::vector<Anchor>>::downcast(
                            forces_.getDiscreteVariable(state, anchors_index_))
                            .get();
  for (const Anchor& a : anchors) {
    const char active = a.active ? 1 : 0;
    bytes->push_back(active);
    if (a.active) bytes->append(reinterpret_cast<const char*>(&a.p_T[0]), 3 * sizeof(double));
  }
}

void PenaltyContact::Evaluate(const SimTK::State& state, std::vector<Anchor>* next_anchors,
                              SimTK::Vector_<SimTK::SpatialVec>* body_forces,
                              ContactReport* report) const {
  const auto& anchors = SimTK::Value<std::vector<Anchor>>::downcast(
                            forces_.getDiscreteVariable(state, anchors_index_))
                            .get();
  if (next_anchors != nullptr) next_anchors->assign(num_slots_, Anchor{});

  // Fetch every body's pose and velocity once per evaluation.
  std::vector<BodyKinematics> kin(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) {
    const auto& mobod = matter_.getMobilizedBody(bodies_[b]);
    kin[b].X_GB = mobod.getBodyTransform(state);
    kin[b].V_GB = mobod.getBodyVelocity(state);
  }
  const double cn = options_.contact_dissipation;
  const double kt = options_.friction_stiffness, ct = options_.friction_damping;

  for (const Pair& pair : pairs_) {
    const ContactPointSet& set = point_sets_[pair.point_set];
    const double kn = pair.kn;
    const BodyKinematics& A = kin[point_set_body_[pair.point_set]];
    const bool table = pair.target < 0;
    const ContactBox* box = table ? nullptr : &targets_[pair.target];
    const BodyKinematics* T = table ? nullptr : &kin[target_body_[pair.target]];
    SimTK::Transform X_GBox;
    if (!table) {
      X_GBox = T->X_GB * box->X_BBox;
      // Broad phase: bounding spheres of the point set and the box.
      const Vec3 centre_G = A.X_GB * point_set_centre_[pair.point_set];
      if ((centre_G - X_GBox.p()).norm() > point_set_radius_[pair.point_set] + box->half.norm()) {
        continue;
      }
    } else {
      // The lowest possible point of the set is above the table: no contact.
      const Vec3 centre_G = A.X_GB * point_set_centre_[pair.point_set];
      if (centre_G[2] > point_set_radius_[pair.point_set]) continue;
    }
    for (size_t i = 0; i < set.points.size(); ++i) {
      const Vec3 p_G = A.X_GB * set.points[i];
      double depth = 0;
      Vec3 n_G;
      if (table) {
        depth = -p_G[2];
        n_G = Vec3(0, 0, 1);
      } else {
        const Vec3 p_Box = ~X_GBox * p_G;
        int axis = -1;
        depth = SimTK::Infinity;
        for (int k = 0; k < 3; ++k) {
          const double gap = box->half[k] - std::abs(p_Box[k]);
          if (gap <= 0) {
            axis = -1;
            break;
          }
          if (gap < depth) {
            depth = gap;
            axis = k;
          }
        }
        if (axis < 0) continue;
        Vec3 n_Box(0);
        n_Box[axis] = p_Box[axis] >= 0 ? 1.0 : -1.0;
        n_G = X_GBox.R() * n_Box;
      }
      if (depth <= 0) continue;
      const int slot = pair.first_slot + static_cast<int>(i);
      // Contact point on the target surface, and relative velocity of the
      // point (fixed in A) with respect to the coincident point fixed in T.
      const Vec3 c_G = p_G + depth * n_G;
      Vec3 v_rel = A.V_GB[1] + A.V_GB[0] % (p_G - A.X_GB.p());
      if (!table) v_rel -= T->V_GB[1] + T->V_GB[0] % (p_G - T->X_GB.p());
      const double v_n = ~v_rel * n_G;
      const double fn = std::max(0.0, kn * depth * (1.0 - cn * v_n));
      const Vec3 v_t = v_rel - v_n * n_G;

      // Friction: spring to the anchor (stored in the target's frame).
      const Anchor& anchor = anchors[slot];
      Vec3 anchor_G = c_G;
      if (anchor.active) anchor_G = table ? anchor.p_T : T->X_GB * anchor.p_T;
      Vec3 s = c_G - anchor_G;
      s -= (~s * n_G) * n_G;
      Vec3 f_t = -kt * s - ct * v_t;
      const double f_t_norm = f_t.norm();
      const double f_max = pair.mu * fn;
      bool sliding = false;
      if (f_t_norm > f_max) {
        f_t *= f_max / f_t_norm;
        sliding = true;
      }
      if (next_anchors != nullptr) {
        // Sliding: move the anchor so the spring alone carries the capped force.
        const Vec3 new_anchor_G = sliding ? Vec3(c_G + f_t / kt) : anchor_G;
        Anchor& out = (*next_anchors)[slot];
        out.active = true;
        out.p_T = table ? new_anchor_G : ~T->X_GB * new_anchor_G;
      }
      const Vec3 F_G = fn * n_G + f_t;  // force on A at c_G
      if (body_forces != nullptr) {
        // Spatial force at each body origin, in ground (what Simbody's
        // applyForceToBodyPoint computes, without its per-call lookups).
        (*body_forces)[set.body] += SimTK::SpatialVec((c_G - A.X_GB.p()) % F_G, F_G);
        if (!table) {
          (*body_forces)[box->body] -= SimTK::SpatialVec((c_G - T->X_GB.p()) % F_G, F_G);
        }
      }
      if (report != nullptr) {
        const ContactRole target_role = table ? ContactRole::kTable : box->role;
        const Eigen::Vector3d F(F_G[0], F_G[1], F_G[2]);
        if (set.role == ContactRole::kCube && target_role == ContactRole::kTable) {
          report->cube_table_normal_N[set.index] += fn;
        } else if (set.role == ContactRole::kFinger && target_role == ContactRole::kTable) {
          report->finger_table_normal_N[set.index] += fn;
        } else if (set.role == ContactRole::kCube && target_role == ContactRole::kFinger) {
          // F acts on the cube (A), from the finger.
          report->finger_cube_normal_N[box->index][set.index] += fn;
          report->finger_cube_force_W[box->index][set.index] += F;
        } else if (set.role == ContactRole::kFinger && target_role == ContactRole::kCube) {
          // F acts on the finger (A); the cube gets -F.
          report->finger_cube_normal_N[set.index][box->index] += fn;
          report->finger_cube_force_W[set.index][box->index] -= F;
        }
      }
    }
  }
}

}  // namespace wiser::scenes::internal
