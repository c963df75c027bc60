#pragma once
// Convex hull of a point set in 3-D or 6-D through reentrant qhull (libqhull_r: no global state,
// safe to call from several threads at once). qhull's own text output is discarded.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace grasp {

struct ConvexHull {
  bool ok = false;           ///< false: qhull failed (flat / degenerate input); see `error`
  double volume = 0.0;       ///< hull volume (dim-dimensional)
  /// Facet hyperplanes n.x + offset = 0 with unit outward n; x is inside iff n.x + offset <= 0
  /// for every facet. Column k of `normals` belongs to offsets[k].
  Eigen::MatrixXd normals;   ///< dim x num_facets
  Eigen::VectorXd offsets;   ///< num_facets
  std::string error;
};

/// Hull of the columns of `points` (dim x n, dim in {2..8}). `triangulate` = true runs qhull with
/// "Qt" (simplicial facets; the wrench-space convention of the notes), false with qhull's default
/// facet merging (fewer, larger facets: cheaper point-in-hull tests). `with_facets` = false skips
/// copying the hyperplanes.
ConvexHull ComputeConvexHull(const Eigen::MatrixXd& points, bool with_facets = true, bool triangulate = true);

}  // namespace grasp
