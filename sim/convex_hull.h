#pragma once
// 3-D convex hull of a point set (qhull, reentrant libqhull_r: no global state, thread-safe).
// Copyable value output.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::sim {

/// A triangulated convex hull. Triangles are oriented outward (counter-clockwise seen from
/// outside); planes[i] = (n, d) of triangle i with unit outward n and n.x = d on the face.
struct ConvexHull {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Eigen::Vector4d> planes;
};

/// qhull "Qt" on `points`. INVALID_ARGUMENT when fewer than 4 points or the points are coplanar
/// or collinear (qhull cannot build a 3-D hull), INTERNAL on other qhull failures.
absl::StatusOr<ConvexHull> ComputeConvexHull(const std::vector<Eigen::Vector3d>& points);

}  // namespace graspd::sim
