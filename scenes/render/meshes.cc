// Unit meshes for the renderer's primitive shapes (see meshes.h).
#include "scenes/render/meshes.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace wiser::scenes::render {
namespace {

void AddVertex(Mesh& mesh, double x, double y, double z, double nx, double ny, double nz,
               double s = 0, double t = 0) {
  mesh.vertices.push_back(
      MeshVertex{{static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)},
                 {static_cast<float>(nx), static_cast<float>(ny), static_cast<float>(nz)},
                 {static_cast<float>(s), static_cast<float>(t)}});
}

void AddTriangle(Mesh& mesh, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  mesh.indices.insert(mesh.indices.end(), {a, b, c});
}

// One ring of a surface of revolution about z: `radius` and `z` of its points,
// and its outward normal expressed as (radial component, z component).
struct Ring {
  double radius;
  double z;
  double normal_radial;
  double normal_z;
};

// Revolves `rings` (ordered from low to high z) about the z axis and appends
// the band triangles between consecutive rings. Rings of radius 0 (poles) emit
// only the non-degenerate triangle of each quad.
void AddLathe(Mesh& mesh, const std::vector<Ring>& rings, int slices) {
  const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
  for (const Ring& ring : rings) {
    for (int j = 0; j < slices; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / slices;
      const double c = std::cos(phi);
      const double s = std::sin(phi);
      AddVertex(mesh, ring.radius * c, ring.radius * s, ring.z, ring.normal_radial * c,
                ring.normal_radial * s, ring.normal_z);
    }
  }
  const auto n = static_cast<std::uint32_t>(slices);
  for (std::size_t i = 0; i + 1 < rings.size(); ++i) {
    const std::uint32_t lower = first + static_cast<std::uint32_t>(i) * n;
    const std::uint32_t upper = lower + n;
    for (std::uint32_t j = 0; j < n; ++j) {
      const std::uint32_t k = (j + 1) % n;
      // Quad (lower j, lower k, upper k, upper j): counter-clockwise seen from
      // outside, because d/dphi x d/dz points outward.
      if (rings[i].radius > 0) AddTriangle(mesh, lower + j, lower + k, upper + k);
      if (rings[i + 1].radius > 0) AddTriangle(mesh, lower + j, upper + k, upper + j);
    }
  }
}

// Appends a flat disc of radius 1 at height z facing +z (up) or -z.
void AddDisc(Mesh& mesh, double z, bool up, int slices) {
  const auto centre = static_cast<std::uint32_t>(mesh.vertices.size());
  const double nz = up ? 1.0 : -1.0;
  AddVertex(mesh, 0, 0, z, 0, 0, nz);
  for (int j = 0; j < slices; ++j) {
    const double phi = 2.0 * std::numbers::pi * j / slices;
    AddVertex(mesh, std::cos(phi), std::sin(phi), z, 0, 0, nz);
  }
  const auto n = static_cast<std::uint32_t>(slices);
  for (std::uint32_t j = 0; j < n; ++j) {
    const std::uint32_t a = centre + 1 + j;
    const std::uint32_t b = centre + 1 + (j + 1) % n;
    if (up) {
      AddTriangle(mesh, centre, a, b);
    } else {
      AddTriangle(mesh, centre, b, a);
    }
  }
}

void CheckTessellation(const char* what, int slices, int stacks) {
  if (slices < 3 || stacks < 1) {
    throw std::invalid_argument(std::string("meshes: ") + what +
                                " needs slices >= 3 and stacks >= 1, got " +
                                std::to_string(slices) + " and " + std::to_string(stacks));
  }
}

}  // namespace

Mesh UnitBox() {
  Mesh mesh;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      // Face normal n = sign * e_axis with in-face axes u, v such that
      // u x v = n, so the corners below run counter-clockwise around n.
      double n[3] = {0, 0, 0};
      double u[3] = {0, 0, 0};
      double v[3] = {0, 0, 0};
      n[axis] = sign;
      u[(axis + 1) % 3] = 1;
      v[(axis + 2) % 3] = sign;
      const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
      for (const auto& [a, b] :
           {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}}) {
        AddVertex(mesh, n[0] + a * u[0] + b * v[0], n[1] + a * u[1] + b * v[1],
                  n[2] + a * u[2] + b * v[2], n[0], n[1], n[2]);
      }
      AddTriangle(mesh, base, base + 1, base + 2);
      AddTriangle(mesh, base, base + 2, base + 3);
    }
  }
  return mesh;
}

Mesh UnitCylinder(int slices) {
  CheckTessellation("cylinder", slices, 1);
  Mesh mesh;
  AddLathe(mesh, {Ring{1, -1, 1, 0}, Ring{1, 1, 1, 0}}, slices);
  AddDisc(mesh, -1, /*up=*/false, slices);
  AddDisc(mesh, 1, /*up=*/true, slices);
  return mesh;
}

Mesh UnitSphere(int slices, int stacks) {
  CheckTessellation("sphere", slices, stacks);
  std::vector<Ring> rings;
  for (int i = 0; i <= stacks; ++i) {
    const double theta = std::numbers::pi * (static_cast<double>(i) / stacks - 0.5);  // latitude
    // Exact zero radius at the poles, so AddLathe drops degenerate triangles.
    const double radius = (i == 0 || i == stacks) ? 0.0 : std::cos(theta);
    rings.push_back(Ring{radius, std::sin(theta), radius, std::sin(theta)});
  }
  Mesh mesh;
  AddLathe(mesh, rings, slices);
  return mesh;
}

Mesh UnitCapsule(double half_length, int slices, int cap_stacks) {
  CheckTessellation("capsule", slices, cap_stacks);
  if (!(half_length >= 0) || !std::isfinite(half_length)) {
    throw std::invalid_argument("meshes: capsule half length " + std::to_string(half_length) +
                                " (in radii) must be finite and >= 0");
  }
  std::vector<Ring> rings;
  // Lower hemisphere from the pole to the equator, centred at z = -half_length.
  for (int i = 0; i <= cap_stacks; ++i) {
    const double theta = 0.5 * std::numbers::pi * (static_cast<double>(i) / cap_stacks - 1.0);
    const double radius = i == 0 ? 0.0 : std::cos(theta);
    rings.push_back(Ring{radius, -half_length + std::sin(theta), radius, std::sin(theta)});
  }
  // Upper hemisphere from the equator to the pole; its equator ring closes the
  // straight part (skipped when there is none, as it would repeat the ring).
  for (int i = half_length > 0 ? 0 : 1; i <= cap_stacks; ++i) {
    const double theta = 0.5 * std::numbers::pi * i / cap_stacks;
    const double radius = i == cap_stacks ? 0.0 : std::cos(theta);
    rings.push_back(Ring{radius, half_length + std::sin(theta), radius, std::sin(theta)});
  }
  Mesh mesh;
  AddLathe(mesh, rings, slices);
  return mesh;
}

Mesh UnitPlane() {
  Mesh mesh;
  for (const auto& [x, y] :
       {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}}) {
    AddVertex(mesh, x, y, 0, 0, 0, 1, 0.5 * (x + 1), 0.5 * (1 - y));
  }
  AddTriangle(mesh, 0, 1, 2);
  AddTriangle(mesh, 0, 2, 3);
  return mesh;
}

}  // namespace wiser::scenes::render
