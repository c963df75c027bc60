#pragma once
// A coarse, evenly spaced summary of the whole object: the cloud binned into cubic cells of a
// dense grid (axis-aligned in C). The global features (shape primitives, openings, convex hull
// for the free volume) are computed on the cell centroids, so their cost depends on the
// object's size in cells (a few thousand at most), not on the number of points.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

struct ObjectCells {
  double cell_size = 0.0;                  ///< edge of a cell [m]
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< corner of cell (0,0,0) in C [m]
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    ///< cells per axis
  std::vector<int> grid;                   ///< dense dims.prod() array: cell id or -1
  std::vector<Eigen::Vector3i> coords;     ///< per occupied cell: its grid coordinates
  std::vector<Eigen::Vector3d> centroids;  ///< per occupied cell: mean of its points in C [m]
  std::vector<Eigen::Vector3d> normals;    ///< per occupied cell: unit mean normal (sign-aligned), or zero
  std::vector<int> counts;                 ///< per occupied cell: number of points
  /// The points of cell k are point_index[point_start[k] .. point_start[k + 1]), ascending.
  std::vector<std::uint32_t> point_index;
  std::vector<std::uint32_t> point_start;

  std::size_t size() const { return centroids.size(); }
  /// Cell id at grid coordinates (x, y, z), or -1 if empty or outside the grid.
  int At(int x, int y, int z) const {
    if (x < 0 || y < 0 || z < 0 || x >= dims.x() || y >= dims.y() || z >= dims.z()) return -1;
    return grid[(static_cast<std::size_t>(z) * dims.y() + y) * dims.x() + x];
  }
};

/// Indices of the points of `cells` inside `box` (closed), ascending: visits only the occupied
/// cells overlapping the box's bounding box (cheaper than a kd-tree radius query of the box's
/// half-diagonal, which returns several times more points, sorted).
void PointsInBox(const ObjectCells& cells, const std::vector<Eigen::Vector3f>& points, const OrientedBox& box,
                 std::vector<std::uint32_t>* indices);

/// Bins `cloud` into cells of edge max(2 voxel, largest bounding-box side / 60, 1 mm), so the
/// grid has at most 61 cells per axis. Cell normals: the mean of the point normals after flipping
/// each to agree with the cell's first normal (normals are oriented toward the viewpoint, which
/// flips across thin walls). Deterministic.
ObjectCells BuildObjectCells(const PreparedCloud& cloud);

}  // namespace grasp
