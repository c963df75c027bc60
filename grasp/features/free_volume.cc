#include "grasp/features/free_volume.h"

#include <algorithm>

#include "grasp/metrics/convex_hull.h"

namespace grasp {

ObjectHull ObjectHull::Build(const ObjectCells& cells) {
  ObjectHull hull;
  if (cells.size() < 4) return hull;
  Eigen::MatrixXd pts(3, static_cast<Eigen::Index>(cells.size()));
  for (std::size_t i = 0; i < cells.size(); ++i) pts.col(static_cast<Eigen::Index>(i)) = cells.centroids[i];
  const ConvexHull h = ComputeConvexHull(pts, /*with_facets=*/true);
  if (!h.ok || !(h.volume > 0.0)) return hull;
  hull.normals_ = h.normals;
  hull.offsets_ = h.offsets;
  hull.volume_ = h.volume;
  return hull;
}

bool ObjectHull::Contains(const Eigen::Vector3d& p, double margin) const {
  if (!valid()) return false;
  for (Eigen::Index k = 0; k < offsets_.size(); ++k) {
    if (normals_.col(k).dot(p) + offsets_[k] > margin) return false;
  }
  return true;
}

double RelativeFreeVolume(const ObjectHull& hull, const Grasp& grasp, const GripperSpec& spec) {
  if (!hull.valid()) return 0.0;
  constexpr int kNx = 6, kNy = 3, kNz = 5;
  const Eigen::Vector3d size(grasp.width_m, spec.finger_width_m, spec.finger_length_m);
  const double box_volume = size.prod();
  if (!(box_volume > 0.0)) return 0.0;
  int inside = 0;
  for (int i = 0; i < kNx; ++i)
    for (int j = 0; j < kNy; ++j)
      for (int k = 0; k < kNz; ++k) {
        // Lattice point at the centre of sub-box (i, j, k): p_G = ((i + 1/2)/n - 1/2) * size.
        const Eigen::Vector3d p_G(((i + 0.5) / kNx - 0.5) * size.x(), ((j + 0.5) / kNy - 0.5) * size.y(),
                                  ((k + 0.5) / kNz - 0.5) * size.z());
        if (hull.Contains(grasp.position + grasp.rotation * p_G)) ++inside;
      }
  const double fraction = static_cast<double>(inside) / (kNx * kNy * kNz);
  return std::clamp(fraction * box_volume / hull.volume(), 0.0, 1.0);
}

}  // namespace grasp
