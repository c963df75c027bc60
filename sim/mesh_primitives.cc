#include "sim/mesh_primitives.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace graspd::sim {

TriangleMesh MakeBoxMesh(const Eigen::Vector3d& size) {
  TriangleMesh m;
  const Eigen::Vector3d h = 0.5 * size;
  // Vertex i has coordinate signs from its bits: bit0 -> x, bit1 -> y, bit2 -> z.
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3},   // z-
                 {4, 5, 6}, {5, 7, 6},   // z+
                 {0, 1, 4}, {1, 5, 4},   // y-
                 {2, 6, 3}, {3, 6, 7},   // y+
                 {0, 4, 2}, {2, 4, 6},   // x-
                 {1, 3, 5}, {3, 7, 5}};  // x+
  return m;
}

TriangleMesh MakeCylinderMesh(double radius_m, double length_m, int segments, int rings) {
  segments = std::max(segments, 3);
  rings = std::max(rings, 1);
  TriangleMesh m;
  // Ring r (0..rings) at z = -L/2 + r L / rings; vertex (r, s) at index r * segments + s.
  for (int r = 0; r <= rings; ++r) {
    const double z = -0.5 * length_m + length_m * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      m.vertices.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a), z);
    }
  }
  auto idx = [segments](int r, int s) { return static_cast<std::uint32_t>(r * segments + (s % segments)); };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      // Quad (r,s) (r,s+1) (r+1,s+1) (r+1,s); outward = counter-clockwise seen from outside.
      m.triangles.push_back({idx(r, s), idx(r, s + 1), idx(r + 1, s + 1)});
      m.triangles.push_back({idx(r, s), idx(r + 1, s + 1), idx(r + 1, s)});
    }
  }
  const auto bottom = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.emplace_back(0.0, 0.0, -0.5 * length_m);
  const auto top = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.emplace_back(0.0, 0.0, 0.5 * length_m);
  for (int s = 0; s < segments; ++s) {
    m.triangles.push_back({bottom, idx(0, s + 1), idx(0, s)});          // normal -z
    m.triangles.push_back({top, idx(rings, s), idx(rings, s + 1)});     // normal +z
  }
  return m;
}

std::vector<Eigen::Vector3d> SampleMeshSurface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed) {
  std::vector<double> cumulative_area;
  cumulative_area.reserve(mesh.triangles.size());
  double total = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    total += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    cumulative_area.push_back(total);
  }
  std::vector<Eigen::Vector3d> points;
  if (total <= 0.0) return points;
  points.reserve(count);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (std::size_t i = 0; i < count; ++i) {
    const double pick = uni(rng) * total;
    const std::size_t k = std::min<std::size_t>(
        std::lower_bound(cumulative_area.begin(), cumulative_area.end(), pick) - cumulative_area.begin(),
        mesh.triangles.size() - 1);
    const auto& t = mesh.triangles[k];
    // Uniform point in a triangle: fold (u, v) back into the simplex.
    double u = uni(rng), v = uni(rng);
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    points.push_back(a + u * (mesh.vertices[t[1]] - a) + v * (mesh.vertices[t[2]] - a));
  }
  return points;
}

}  // namespace graspd::sim
