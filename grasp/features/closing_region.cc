#include "grasp/features/closing_region.h"

#include <algorithm>
#include <cmath>

#include "grasp/gripper.h"

namespace grasp {

void PointsInClosingRegion(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                           std::vector<std::uint32_t>* indices, RegionScratch* scratch, const ObjectCells* cells) {
  indices->clear();
  if (cells != nullptr) {
    PointsInBox(*cells, cloud.cloud.points, MakeGripperBoxes(grasp, spec).closing_region, indices);
    return;
  }
  const auto& points = cloud.cloud.points;
  // Box B = closing region: centre p_CG, rotation R_CG, half sizes h_B.
  const Eigen::Matrix3f R_GC = grasp.rotation.transpose().cast<float>();
  const Eigen::Vector3f p_CG = grasp.position.cast<float>();
  // Same arithmetic as PointsInBox, so both paths agree to the last bit.
  const Eigen::Vector3f half = (0.5 * Eigen::Vector3d(grasp.width_m, spec.finger_width_m, spec.finger_length_m)).cast<float>();
  auto inside = [&](const Eigen::Vector3f& p_C) {
    // p_G = R_GC (p_C - p_CG); inside iff |p_G| <= h_B component-wise.
    const Eigen::Vector3f p_G = R_GC * (p_C - p_CG);
    return (p_G.array().abs() <= half.array()).all();
  };
  if (cloud.tree) {
    const float radius = half.norm() * 1.0001f;
    // Unsorted: the hits are sorted by index below, so sorting them by distance first is wasted
    // (it was 9 % of PlanGrasps on a 20k-point cloud, bench/README "ScoreGrasps").
    cloud.tree->Radius(p_CG, radius, &scratch->candidates, &scratch->squared_distances, /*sorted=*/false);
    for (std::uint32_t i : scratch->candidates) {
      if (inside(points[i])) indices->push_back(i);
    }
    std::sort(indices->begin(), indices->end());
  } else {
    for (std::uint32_t i = 0; i < points.size(); ++i) {
      if (inside(points[i])) indices->push_back(i);
    }
  }
}

}  // namespace grasp
