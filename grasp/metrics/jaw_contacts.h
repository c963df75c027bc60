#pragma once
// FindJawContacts on a closing region the caller already has (ComputeQualityMetrics reuses the
// region for volume_enclosed). See FindJawContacts in quality_metrics.h for the model.

#include <cstdint>
#include <vector>

#include "grasp/metrics/quality_metrics.h"

namespace grasp {

/// `region` = PointsInClosingRegion(cloud, grasp, spec).
JawContacts JawContactsInRegion(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                                const std::vector<std::uint32_t>& region, double contact_tolerance_m);

/// How squarely and how deep the pads meet their contacts, the weaker pad of the two:
///   contact_cos     = min over pads of mean_i |n_i . b| over the pad's contact normals
///   contact_depth_m = min over pads of clamp(L/2 - min_i a.(q_i - p), 0, L): how far past the
///                     fingertip edge (z = +L/2 in G) the pad's deepest contact lies
/// Both 0 without contact. Used by the grip rule (grip_check.h) and metrics 12-13.
struct PadGrip {
  double contact_cos = 0.0;
  double contact_depth_m = 0.0;
};
PadGrip PadGripOf(const JawContacts& contacts, const Grasp& grasp, const GripperSpec& spec);

}  // namespace grasp
