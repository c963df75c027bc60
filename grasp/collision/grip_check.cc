// AnalyzeGrip (grip_check.h): the pads' contacts from JawContactsInRegion, reduced to the two
// numbers the collision checker's grip rule reads (PadGripOf).

#include "grasp/collision/grip_check.h"

#include <algorithm>
#include <vector>

#include "grasp/features/closing_region.h"
#include "grasp/metrics/jaw_contacts.h"

namespace grasp {

GripContacts AnalyzeGrip(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec) {
  GripContacts grip;
  thread_local std::vector<std::uint32_t> region;
  thread_local RegionScratch scratch;
  PointsInClosingRegion(cloud, grasp, spec, &region, &scratch);
  const JawContacts contacts =
      JawContactsInRegion(cloud, grasp, spec, region, std::max(cloud.voxel_size_m, 0.002));
  grip.left_contacts = contacts.left_points.size();
  grip.right_contacts = contacts.right_points.size();
  if (!contacts.has_contact) return grip;
  grip.has_contact = true;
  const PadGrip pads = PadGripOf(contacts, grasp, spec);
  grip.contact_cos = pads.contact_cos;
  grip.contact_depth_m = pads.contact_depth_m;
  return grip;
}

}  // namespace grasp
