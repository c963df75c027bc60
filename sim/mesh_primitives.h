#pragma once
// Small procedural meshes and surface samplers: test objects, benchmark objects and the seed of
// the procedural object generator. Every mesh is closed and outward-oriented, centred at the
// origin; cylinders run along z.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/sim_object.h"

namespace graspd::sim {

/// A box with full side lengths `size`: 8 vertices, 12 triangles.
TriangleMesh MakeBoxMesh(const Eigen::Vector3d& size);

/// A closed cylinder: `segments` around, `rings` bands along z (>= 1), caps as fans around a
/// centre vertex. Triangles = 2 segments rings + 2 segments. @pre segments >= 3, rings >= 1.
TriangleMesh MakeCylinderMesh(double radius_m, double length_m, int segments, int rings = 1);

/// `count` points drawn uniformly (area-weighted) from the surface of `mesh`, seeded.
std::vector<Eigen::Vector3d> SampleMeshSurface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed);

}  // namespace graspd::sim
