#pragma once
// TriangleBvh: a bounding-volume hierarchy over a triangle mesh for nearest-hit ray queries
// (binary tree, median split of triangle centroids along the widest axis, leaves of <= 4
// triangles; Moller-Trumbore ray/triangle test, both sides). Built once, queried from any
// number of threads (const). Copyable value.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sim/sim_object.h"

namespace graspd::sim {

struct RayHit {
  double t = 0.0;              ///< ray parameter: hit point = origin + t direction
  std::uint32_t triangle = 0;  ///< index into the mesh's triangles
};

class TriangleBvh {
 public:
  TriangleBvh() = default;
  explicit TriangleBvh(const TriangleMesh& mesh);

  /// Nearest hit with t in (t_min, t_max), or nullopt.
  std::optional<RayHit> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double t_min = 0.0, double t_max = 1e30) const;

  std::size_t num_nodes() const { return nodes_.size(); }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    std::uint32_t first = 0;  ///< leaf: first index into order_; inner: left child (right = left + 1)
    std::uint32_t count = 0;  ///< leaf: number of triangles; inner: 0
  };
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;  ///< triangle indices, grouped by leaf
  std::vector<std::array<Eigen::Vector3d, 3>> tris_;
};

/// The point of triangle (a, b, c) closest to p (Ericson, Real-Time Collision Detection §5.1.5).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

}  // namespace graspd::sim
