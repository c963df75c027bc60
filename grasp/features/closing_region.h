#pragma once
// The points of a prepared cloud inside a grasp's closing region (the box
// width x finger_width x finger_length between the pads, see GripperSpec). Shared by the feature
// extractor and the quality metrics; uses the cloud's kd-tree (one radius query per grasp).

#include <cstdint>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/object_cells.h"
#include "grasp/types.h"

namespace grasp {

/// Reusable buffers so that a batch of grasps does not allocate per grasp.
struct RegionScratch {
  std::vector<std::uint32_t> candidates;
  std::vector<float> squared_distances;
};

/// Fills `indices` with the cloud points inside the closing region of `grasp` opened to
/// grasp.width_m, ascending. With `cells` (BuildObjectCells(cloud)) it visits only the cells
/// the box overlaps (fastest, for batches); else a kd-tree radius query of the box's
/// half-diagonal then the exact box test; else (no tree) a linear scan. Same result either way.
void PointsInClosingRegion(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                           std::vector<std::uint32_t>* indices, RegionScratch* scratch,
                           const ObjectCells* cells = nullptr);

}  // namespace grasp
