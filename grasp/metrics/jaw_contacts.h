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

}  // namespace grasp
