#pragma once
// The points of a prepared cloud inside a grasp's closing region (the box
// width x finger_width x finger_length between the pads, see GripperSpec). Shared by the feature
// extractor and the quality metrics; uses the cloud's kd-tree (one radius query per grasp).

#include <cstdint>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

/// Reusable buffers so that a batch of grasps does not allocate per grasp.
struct RegionScratch {
  std::vector<std::uint32_t> candidates;
  std::vector<float> squared_distances;
};

/// Fills `indices` with the cloud points inside the closing region of `grasp` opened to
/// grasp.width_m, ascending. Uses cloud.tree when present (a radius query of the box's
/// half-diagonal, then the exact box test), else a linear scan.
void PointsInClosingRegion(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                           std::vector<std::uint32_t>* indices, RegionScratch* scratch);

}  // namespace grasp
