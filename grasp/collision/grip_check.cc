// AnalyzeGrip (grip_check.h): the pads' contacts from JawContactsInRegion, reduced to the two
// numbers the collision checker's grip rule reads.

#include "grasp/collision/grip_check.h"

#include <algorithm>
#include <cmath>
#include <limits>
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
  const Eigen::Vector3d b = grasp.closing(), a = grasp.approach();
  const double half_length = 0.5 * spec.finger_length_m;
  // Per pad: cos = mean_i |n_i . b| (the normals are already flipped inward, so n_i . (+-b) >= 0
  // up to sign; |.| keeps a normal that the flip left grazing from counting negative), and
  // depth = L/2 - min_i z_i with z_i = a.(q_i - p).
  auto pad = [&](const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                 double* cos_out, double* depth_out) {
    double cos_sum = 0.0, z_min = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < points.size(); ++i) {
      cos_sum += std::abs(normals[i].normalized().dot(b));
      z_min = std::min(z_min, a.dot(points[i] - grasp.position));
    }
    *cos_out = cos_sum / static_cast<double>(points.size());
    *depth_out = std::clamp(half_length - z_min, 0.0, spec.finger_length_m);
  };
  double cos_l, cos_r, depth_l, depth_r;
  pad(contacts.left_points, contacts.left_normals, &cos_l, &depth_l);
  pad(contacts.right_points, contacts.right_normals, &cos_r, &depth_r);
  grip.contact_cos = std::min(cos_l, cos_r);
  grip.contact_depth_m = std::min(depth_l, depth_r);
  return grip;
}

}  // namespace grasp
