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
  std::vector<int> cell_of(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - cells.origin[a]) / s)), 0, cells.dims[a] - 1);
    }
    int& id = cells.grid[(static_cast<std::size_t>(c.z()) * cells.dims.y() + c.y()) * cells.dims.x() + c.x()];
    if (id >= 0) cell_of[i] = id;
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
      cell_of[i] = id;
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
  // CSR point lists (counting sort by cell; points stay ascending within a cell).
  cells.point_start.assign(cells.centroids.size() + 1, 0);
  for (int id : cell_of) ++cells.point_start[id + 1];
  for (std::size_t k = 0; k < cells.centroids.size(); ++k) cells.point_start[k + 1] += cells.point_start[k];
  cells.point_index.resize(cloud.points.size());
  {
    std::vector<std::uint32_t> fill(cells.point_start.begin(), cells.point_start.end() - 1);
    for (std::size_t i = 0; i < cloud.points.size(); ++i) cells.point_index[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  cells.normals.resize(cells.centroids.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < cells.centroids.size(); ++k) {
    cells.centroids[k] /= static_cast<double>(cells.counts[k]);
    const double norm = normal_sums[k].norm();
    if (norm > 1e-12) cells.normals[k] = normal_sums[k] / norm;
  }
  return cells;
}

void PointsInBox(const ObjectCells& cells, const std::vector<Eigen::Vector3f>& points, const OrientedBox& box,
                 std::vector<std::uint32_t>* indices) {
  indices->clear();
  if (cells.size() == 0) return;
  const double s = cells.cell_size;
  const Eigen::Vector3d half = 0.5 * box.size;
  // Bounding box of the oriented box: half extents |R| h.
  const Eigen::Vector3d e = box.rotation.cwiseAbs() * half;
  Eigen::Vector3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, static_cast<int>(std::floor((box.center[a] - e[a] - cells.origin[a]) / s)));
    hi[a] = std::min(cells.dims[a] - 1, static_cast<int>(std::floor((box.center[a] + e[a] - cells.origin[a]) / s)));
  }
  const Eigen::Matrix3d R_BC = box.rotation.transpose();
  const Eigen::Vector3d cell_reach = half.array() + 0.5 * std::sqrt(3.0) * s;  // conservative cell test
  const Eigen::Matrix3f R_BC_f = R_BC.cast<float>();
  const Eigen::Vector3f center_f = box.center.cast<float>();
  const Eigen::Vector3f half_f = half.cast<float>();
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const int id = cells.At(x, y, z);
        if (id < 0) continue;
        // p_B of the cell centre; skip the cell if even its farthest corner cannot be inside.
        const Eigen::Vector3d c = cells.origin + (Eigen::Vector3d(x, y, z).array() + 0.5).matrix() * s;
        if (((R_BC * (c - box.center)).cwiseAbs().array() > cell_reach.array()).any()) continue;
        for (std::uint32_t k = cells.point_start[id]; k < cells.point_start[id + 1]; ++k) {
          const std::uint32_t i = cells.point_index[k];
          const Eigen::Vector3f p_B = R_BC_f * (points[i] - center_f);
          if ((p_B.array().abs() <= half_f.array()).all()) indices->push_back(i);
        }
      }
  std::sort(indices->begin(), indices->end());
}

}  // namespace grasp
