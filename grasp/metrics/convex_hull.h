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

/// Hull of the columns of `points` (dim x n, dim in {2..8}) with the given qhull options, e.g.
/// "Qt" (simplicial facets; the notes' wrench-space setting), "Qt Q0" (no pre-merging of
/// coplanar facets: ~3x faster in 6-D, may fail on nearly degenerate input, so retry with "Qt"),
/// "" (qhull's defaults: merged facets, the fewest hyperplanes for point-in-hull tests).
/// `with_facets` = false skips copying the hyperplanes.
ConvexHull ComputeConvexHull(const Eigen::MatrixXd& points, bool with_facets = true, const char* qhull_options = "Qt");

}  // namespace grasp
