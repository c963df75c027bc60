#include "grasp/features/free_volume.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>

#include "grasp/metrics/convex_hull.h"

namespace grasp {

ObjectHull ObjectHull::Build(const ObjectCells& cells) {
  ObjectHull hull;
  if (cells.size() < 4) return hull;
  // Hull input: the mean of the cell centroids in each 2 x 2 x 2 block of cells (qhull's cost is
  // about linear in its input; this quarters it for surfaces and moves the hull inward by at
  // most one cell).
  std::vector<std::pair<std::int64_t, int>> keyed(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Eigen::Vector3i b = cells.coords[i] / 2;
    keyed[i] = {(static_cast<std::int64_t>(b.z()) * 64 + b.y()) * 64 + b.x(), static_cast<int>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3d> blocks;
  for (std::size_t a = 0; a < keyed.size();) {
    std::size_t e = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (; e < keyed.size() && keyed[e].first == keyed[a].first; ++e) sum += cells.centroids[keyed[e].second];
    blocks.push_back(sum / static_cast<double>(e - a));
    a = e;
  }
  if (blocks.size() < 4) return hull;
  Eigen::MatrixXd pts(3, static_cast<Eigen::Index>(blocks.size()));
  for (std::size_t i = 0; i < blocks.size(); ++i) pts.col(static_cast<Eigen::Index>(i)) = blocks[i];
  const ConvexHull h = ComputeConvexHull(pts, /*with_facets=*/true, /*qhull_options=*/"");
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

bool ObjectHull::SeparatedByAFacet(const std::array<Eigen::Vector3d, 8>& corners) const {
  for (Eigen::Index k = 0; k < offsets_.size(); ++k) {
    bool all_out = true;
    for (const auto& c : corners) {
      if (normals_.col(k).dot(c) + offsets_[k] <= 0.0) {
        all_out = false;
        break;
      }
    }
    if (all_out) return true;
  }
  return false;
}

double RelativeFreeVolume(const ObjectHull& hull, const Grasp& grasp, const GripperSpec& spec) {
  if (!hull.valid()) return 0.0;
  constexpr int kNx = 6, kNy = 3, kNz = 5;
  const Eigen::Vector3d size(grasp.width_m, spec.finger_width_m, spec.finger_length_m);
  const double box_volume = size.prod();
  if (!(box_volume > 0.0)) return 0.0;
  // Convexity shortcuts: all 8 corners inside -> every lattice point inside; all corners on the
  // outer side of one facet plane -> none inside.
  const Eigen::Vector3d h = 0.5 * size;
  int corners_inside = 0;
  std::array<Eigen::Vector3d, 8> corners;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p_G((c & 1) ? h.x() : -h.x(), (c & 2) ? h.y() : -h.y(), (c & 4) ? h.z() : -h.z());
    corners[c] = grasp.position + grasp.rotation * p_G;
    if (hull.Contains(corners[c])) ++corners_inside;
  }
  if (corners_inside == 8) return std::clamp(box_volume / hull.volume(), 0.0, 1.0);
  if (corners_inside == 0 && hull.SeparatedByAFacet(corners)) return 0.0;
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
