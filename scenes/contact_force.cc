#include "scenes/contact_force.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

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

// Sums over the contact points of one pair of bodies of the force
// derivative G (3x3, force on the point-set body per unit relative velocity
// or displacement) and its moments about the ground origin: S0 = sum G,
// S1 = sum [c]x G, S2 = sum G [p]x, S3 = sum [c]x G [p]x, with c the point
// where the force acts and p the point whose velocity it sees. Eigen's
// fixed-size matrices: this runs for every contact point of every step.
Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
Eigen::Vector3d ToEigen3(const Vec3& v) { return {v[0], v[1], v[2]}; }
SimTK::Mat33 ToMat33(const Eigen::Matrix3d& m) {
  SimTK::Mat33 out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m(r, c);
  return out;
}

struct PointSums {
  Eigen::Matrix3d S0 = Eigen::Matrix3d::Zero(), S1 = Eigen::Matrix3d::Zero(),
                  S2 = Eigen::Matrix3d::Zero(), S3 = Eigen::Matrix3d::Zero();
  void Add(const Eigen::Vector3d& c, const Eigen::Matrix3d& G, const Eigen::Vector3d& p) {
    const Eigen::Matrix3d cx_G = CrossMatrix(c) * G;
    const Eigen::Matrix3d px = CrossMatrix(p);
    S0 += G;
    S1 += cx_G;
    S2 += G * px;
    S3 += cx_G * px;
  }
  // The sum over the points of T_Rᵀ G T_C, where T = [-[r]x, I] maps a
  // body's spatial velocity (at its origin o) to a point's velocity,
  // r = point - o: how the spatial force on body R depends on body C's motion.
  SimTK::SpatialMat Block(const Vec3& o_R, const Vec3& o_C) const {
    const Eigen::Matrix3d Rx = CrossMatrix(ToEigen3(o_R)), Cx = CrossMatrix(ToEigen3(o_C));
    const Eigen::Matrix3d rG = S1 - Rx * S0;  // sum [c - o_R]x G
    const Eigen::Matrix3d Gr = S2 - S0 * Cx;  // sum G [p - o_C]x
    const Eigen::Matrix3d rGr = S3 - Rx * S2 - S1 * Cx + Rx * S0 * Cx;
    return SimTK::SpatialMat(ToMat33(-rGr), ToMat33(rG), ToMat33(-Gr), ToMat33(S0));
  }
};

void AddBlock(std::vector<ContactJacobianBlock>* blocks, SimTK::MobilizedBodyIndex row,
              SimTK::MobilizedBodyIndex col, const SimTK::SpatialMat& dF_dV,
              const SimTK::SpatialMat& dF_dX) {
  for (ContactJacobianBlock& b : *blocks) {
    if (b.row == row && b.col == col) {
      b.dF_dV += dF_dV;
      b.dF_dX += dF_dX;
      return;
    }
  }
  blocks->push_back(ContactJacobianBlock{row, col, dF_dV, dF_dX});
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
    : matter_(matter),
      forces_(forces),
      options_(options),
      pad_closing_B_(scene.pad_closing_B),
      linearize_(options.integrator == "implicit-euler"),
      skip_static_(options.integrator == "implicit-euler" && options.sleeping) {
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
  if (linearize_) {
    jacobian_index_ = forces_.allocateCacheEntry(
        state, SimTK::Stage::Dynamics,
        new SimTK::Value<std::vector<ContactJacobianBlock>>(std::vector<ContactJacobianBlock>()));
  }
}

void PenaltyContact::calcForce(const SimTK::State& state,
                               SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                               SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const {
  auto& next = SimTK::Value<std::vector<Anchor>>::updDowncast(
                   forces_.updDiscreteVarUpdateValue(state, anchors_index_))
                   .upd();
  std::vector<ContactJacobianBlock>* jacobian = nullptr;
  if (linearize_) {
    jacobian = &SimTK::Value<std::vector<ContactJacobianBlock>>::updDowncast(
                    forces_.updCacheEntry(state, jacobian_index_))
                    .upd();
    jacobian->clear();
  }
  Evaluate(state, &next, &body_forces, nullptr, jacobian);
  forces_.markDiscreteVarUpdateValueRealized(state, anchors_index_);
  if (linearize_) forces_.markCacheValueRealized(state, jacobian_index_);
}

const std::vector<ContactJacobianBlock>& PenaltyContact::Jacobian(const SimTK::State& state) const {
  static const std::vector<ContactJacobianBlock> kNone;
  if (!linearize_) return kNone;
  return SimTK::Value<std::vector<ContactJacobianBlock>>::downcast(
             forces_.getCacheEntry(state, jacobian_index_))
      .get();
}

unsigned PenaltyContact::CubesNear(const SimTK::State& state, double margin, double dt,
                                   unsigned from_cubes) const {
  // Each cube is taken as its bounding sphere, robot boxes as boxes (their
  // distance to the sphere's centre), the cubes in `from_cubes` as spheres.
  // Anything moving widens the gap it needs by twice the distance it covers
  // in dt.
  struct Placed {
    SimTK::Transform X_GBox;
    double reach = 0;  // 2 * speed * dt
  };
  std::vector<Placed> placed(targets_.size());
  for (size_t t = 0; t < targets_.size(); ++t) {
    const ContactBox& box = targets_[t];
    const auto& mobod = matter_.getMobilizedBody(box.body);
    placed[t].X_GBox = mobod.getBodyTransform(state) * box.X_BBox;
    placed[t].reach = 2 * dt * mobod.findStationVelocityInGround(state, box.X_BBox.p()).norm();
  }
  unsigned near = 0;
  for (size_t c = 0; c < targets_.size(); ++c) {
    if (targets_[c].role != ContactRole::kCube) continue;
    const Vec3& centre = placed[c].X_GBox.p();
    const double radius = targets_[c].half.norm();
    for (size_t t = 0; t < targets_.size(); ++t) {
      if (t == c) continue;
      double distance = 0;
      if (targets_[t].role == ContactRole::kCube) {
        if (!((from_cubes >> targets_[t].index) & 1u)) continue;
        distance = (placed[t].X_GBox.p() - centre).norm() - targets_[t].half.norm();
      } else {
        const Vec3 p_Box = ~placed[t].X_GBox * centre;
        Vec3 outside(0);
        for (int k = 0; k < 3; ++k) {
          outside[k] = std::max(0.0, std::abs(p_Box[k]) - targets_[t].half[k]);
        }
        distance = outside.norm();
      }
      if (distance - radius - placed[t].reach - placed[c].reach < margin) {
        near |= 1u << targets_[c].index;
      }
    }
  }
  return near;
}

void PenaltyContact::Report(const SimTK::State& state, ContactReport* report) const {
  *report = ContactReport{};
  for (auto& finger : report->finger_cube_force_W) {
    for (auto& force : finger) force.setZero();
  }
  for (auto& d : report->finger_closing_W) d.setZero();
  Evaluate(state, nullptr, nullptr, report, nullptr);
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
                              SimTK::Vector_<SimTK::SpatialVec>* body_forces, ContactReport* report,
                              std::vector<ContactJacobianBlock>* jacobian) const {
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
  // Bodies that cannot move (locked sleeping cubes): their contacts with
  // each other and with the table exert nothing on anything that moves, so
  // the dynamics skips them (the report still includes them: a sleeping cube
  // rests on the table with its weight).
  const bool skip_static = skip_static_ && body_forces != nullptr;
  std::vector<char> is_static;
  if (skip_static) {
    is_static.resize(bodies_.size());
    for (size_t b = 0; b < bodies_.size(); ++b) {
      is_static[b] = matter_.getMobilizedBody(bodies_[b]).isLocked(state) ? 1 : 0;
    }
  }
  const double cn = options_.contact_dissipation;
  const double kt = options_.friction_stiffness, ct = options_.friction_damping;

  for (const Pair& pair : pairs_) {
    const ContactPointSet& set = point_sets_[pair.point_set];
    if (skip_static && is_static[point_set_body_[pair.point_set]] &&
        (pair.target < 0 || is_static[target_body_[pair.target]])) {
      continue;
    }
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
    PointSums sums_v, sums_x;  // force derivatives of this pair (implicit-euler)
    bool any_contact = false;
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
      if (jacobian != nullptr) {
        // dF/dv_rel and dF/dx_rel of the force on A, from the expressions
        // above: the normal spring-damper while it pushes, the friction
        // spring-damper in the tangent plane, scaled and turned by the cap
        // while sliding.
        const Eigen::Vector3d n = ToEigen3(n_G);
        const Eigen::Matrix3d tangent = Eigen::Matrix3d::Identity() - n * n.transpose();
        const bool pushing = fn > 0;
        const Eigen::Vector3d dfn_dv =
            pushing ? Eigen::Vector3d(-kn * depth * cn * n) : Eigen::Vector3d::Zero();
        const Eigen::Vector3d dfn_dx =
            pushing ? Eigen::Vector3d(-kn * (1.0 - cn * v_n) * n) : Eigen::Vector3d::Zero();
        Eigen::Matrix3d dft_dv = -ct * tangent, dft_dx = -kt * tangent;
        if (sliding) {
          const Eigen::Vector3d uncapped = ToEigen3(-kt * s - ct * v_t);
          const double norm = uncapped.norm();
          if (norm > 0 && f_max > 0) {
            const Eigen::Vector3d dir = uncapped / norm;
            const Eigen::Matrix3d turn =
                (f_max / norm) * (Eigen::Matrix3d::Identity() - dir * dir.transpose());
            dft_dv = turn * dft_dv + pair.mu * dir * dfn_dv.transpose();
            dft_dx = turn * dft_dx + pair.mu * dir * dfn_dx.transpose();
          } else {
            dft_dv.setZero();
            dft_dx.setZero();
          }
        }
        // Force applied at c_G; relative velocity measured at p_G.
        const Eigen::Vector3d c = ToEigen3(c_G), p = ToEigen3(p_G);
        sums_v.Add(c, n * dfn_dv.transpose() + dft_dv, p);
        sums_x.Add(c, n * dfn_dx.transpose() + dft_dx, p);
        any_contact = true;
      }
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
    if (any_contact) {
      // Force on A is +F, on the target -F; the relative velocity is A's
      // minus the target's: the cross blocks change sign.
      const Vec3& o_A = A.X_GB.p();
      AddBlock(jacobian, set.body, set.body, sums_v.Block(o_A, o_A), sums_x.Block(o_A, o_A));
      if (!table) {
        const Vec3& o_T = T->X_GB.p();
        AddBlock(jacobian, set.body, box->body, -sums_v.Block(o_A, o_T), -sums_x.Block(o_A, o_T));
        AddBlock(jacobian, box->body, set.body, -sums_v.Block(o_T, o_A), -sums_x.Block(o_T, o_A));
        AddBlock(jacobian, box->body, box->body, sums_v.Block(o_T, o_T), sums_x.Block(o_T, o_T));
      }
    }
  }
}

}  // namespace wiser::scenes::internal
