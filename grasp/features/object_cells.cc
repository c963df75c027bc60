#include "grasp/features/object_cells.h"

#include <algorithm>
#include <cmath>

namespace grasp {

ObjectCells BuildObjectCells(const PreparedCloud& prepared) {
  ObjectCells cells;
  const PointCloud& cloud = prepared.cloud;
  if (cloud.empty()) return cells;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& p : cloud.points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  const double largest_side = (hi - lo).maxCoeff();
  // s = max(2 voxel, L_max / 60, 1 mm)
  cells.cell_size = std::max({2.0 * prepared.voxel_size_m, largest_side / 60.0, 1e-3});
  const double s = cells.cell_size;
  cells.origin = lo - Eigen::Vector3d::Constant(0.5 * s);
  for (int a = 0; a < 3; ++a) cells.dims[a] = static_cast<int>(std::floor((hi[a] - cells.origin[a]) / s)) + 1;
  cells.grid.assign(static_cast<std::size_t>(cells.dims.prod()), -1);

  const bool has_normals = cloud.has_normals();
  std::vector<Eigen::Vector3d> normal_sums;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - cells.origin[a]) / s)), 0, cells.dims[a] - 1);
    }
    int& id = cells.grid[(static_cast<std::size_t>(c.z()) * cells.dims.y() + c.y()) * cells.dims.x() + c.x()];
    if (id < 0) {
      id = static_cast<int>(cells.centroids.size());
      cells.coords.push_back(c);
      cells.centroids.push_back(Eigen::Vector3d::Zero());
      cells.counts.push_back(0);
      normal_sums.push_back(Eigen::Vector3d::Zero());
      if (has_normals) normal_sums.back() = cloud.normals[i].cast<double>();  // reference sign
      else normal_sums.back().setZero();
      cells.centroids[id] += p;
      cells.counts[id] = 1;
      continue;
    }
    cells.centroids[id] += p;
    cells.counts[id] += 1;
    if (has_normals) {
      const Eigen::Vector3d n = cloud.normals[i].cast<double>();
      // Flip n to agree with the running sum (thin walls carry both orientations).
      normal_sums[id] += (n.dot(normal_sums[id]) >= 0.0) ? n : Eigen::Vector3d(-n);
    }
  }
  cells.normals.resize(cells.centroids.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < cells.centroids.size(); ++k) {
    cells.centroids[k] /= static_cast<double>(cells.counts[k]);
    const double norm = normal_sums[k].norm();
    if (norm > 1e-12) cells.normals[k] = normal_sums[k] / norm;
  }
  return cells;
}

}  // namespace grasp
