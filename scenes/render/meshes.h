// Unit triangle meshes for the renderer's primitive shapes.
//
// GL-free geometry generation: the renderer builds each mesh once, uploads it,
// and scales it per shape (see ShapeType in scenes/visual.h for what the
// dimensions mean). All meshes are closed except the plane, wind their
// triangles counter-clockwise seen from outside and carry outward unit
// normals. Plain value types, safe to use from any thread.
#pragma once

#include <cstdint>
#include <vector>

namespace wiser::scenes::render {

struct MeshVertex {
  float position[3];
  float normal[3];
  float uv[2];  // texture coordinates; used by the plane only, 0 elsewhere
};

struct Mesh {
  std::vector<MeshVertex> vertices;
  std::vector<std::uint32_t> indices;  // three per triangle
};

// Tessellation of the round shapes as drawn: smooth enough silhouettes at
// 448x224 while keeping the triangle count low (llvmpipe pays per triangle).
inline constexpr int kRoundSlices = 16;  // around the z axis
inline constexpr int kSphereStacks = 8;  // pole to pole
inline constexpr int kCapStacks = 4;     // per capsule hemisphere
// Coarser tessellation for the shadow-map pass: its cost is mostly per
// triangle, and shadow outlines need less detail.
inline constexpr int kShadowRoundSlices = 8;
inline constexpr int kShadowSphereStacks = 4;
inline constexpr int kShadowCapStacks = 2;

// Box [-1, 1]^3 with flat face normals; scale by the half extents.
Mesh UnitBox();

// Cylinder of radius 1 along z in [-1, 1] with closed flat caps; scale by
// (radius, radius, half length).
Mesh UnitCylinder(int slices = kRoundSlices);

// Sphere of radius 1; scale uniformly by the radius.
Mesh UnitSphere(int slices = kRoundSlices, int stacks = kSphereStacks);

// Capsule of radius 1 whose straight part spans z in [-half_length, half_length]
// (half_length = the shape's half length divided by its radius, >= 0); scale
// uniformly by the radius. Its shape depends on that ratio, so the renderer
// builds one per distinct ratio.
Mesh UnitCapsule(double half_length, int slices = kRoundSlices, int cap_stacks = kCapStacks);

// Square [-1, 1]^2 in z = 0 facing +z (one-sided); scale by the half extents.
// Texture coordinates s = (x + 1) / 2, t = (1 - y) / 2: with an image uploaded
// top row first (row 0 at t = 0), the image's top edge lies at y = +1 and its
// left edge at x = -1, i.e. image-up is +y and image-right is +x.
Mesh UnitPlane();

}  // namespace wiser::scenes::render
