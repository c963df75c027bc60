// FindJawContacts: the closing model of quality_metrics.h.

#include <algorithm>
#include <limits>

#include "grasp/metrics/jaw_contacts.h"

#include "grasp/features/closing_region.h"

namespace grasp {

JawContacts JawContactsInRegion(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                                const std::vector<std::uint32_t>& region, double contact_tolerance_m) {
  JawContacts contacts;
  contacts.left_pad_m = -0.5 * spec.min_width_m;
  contacts.right_pad_m = 0.5 * spec.min_width_m;
  contacts.contact_width_m = spec.min_width_m;
  if (region.empty()) return contacts;

  const Eigen::Vector3d b = grasp.closing();
  const auto& points = cloud.cloud.points;
  // x_i = (p_i - p).b: the coordinate along closing; the left pad stops at min x, the right at max x.
  double x_left = std::numeric_limits<double>::max(), x_right = -x_left;
  for (std::uint32_t i : region) {
    const double x = (points[i].cast<double>() - grasp.position).dot(b);
    x_left = std::min(x_left, x);
    x_right = std::max(x_right, x);
  }
  // The jaws cannot close past w_min: if the object is thinner, they stop around it at w_min.
  if (x_right - x_left < spec.min_width_m) {
    const double mid = 0.5 * (x_left + x_right);
    x_left = mid - 0.5 * spec.min_width_m;
    x_right = mid + 0.5 * spec.min_width_m;
  }
  contacts.left_pad_m = x_left;
  contacts.right_pad_m = x_right;
  contacts.contact_width_m = x_right - x_left;
  const double tol = contact_tolerance_m;
  const bool has_normals = cloud.cloud.has_normals();
  for (std::uint32_t i : region) {
    const Eigen::Vector3d p = points[i].cast<double>();
    const double x = (p - grasp.position).dot(b);
    const Eigen::Vector3d n = has_normals ? Eigen::Vector3d(cloud.cloud.normals[i].cast<double>()) : b;
    if (x <= x_left + tol) {
      contacts.left_points.push_back(p);
      // Inward at a left contact: pushed by the left pad, so along +b.
      contacts.left_normals.push_back(n.dot(b) >= 0.0 ? n : Eigen::Vector3d(-n));
    }
    if (x >= x_right - tol) {
      contacts.right_points.push_back(p);
      contacts.right_normals.push_back(n.dot(b) <= 0.0 ? n : Eigen::Vector3d(-n));
    }
  }
  contacts.has_contact = !contacts.left_points.empty() && !contacts.right_points.empty();
  return contacts;
}

JawContacts FindJawContacts(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                            double contact_tolerance_m) {
  std::vector<std::uint32_t> region;
  RegionScratch scratch;
  PointsInClosingRegion(cloud, grasp, spec, &region, &scratch);
  return JawContactsInRegion(cloud, grasp, spec, region, contact_tolerance_m);
}

JawContacts FindJawContacts(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec) {
  return FindJawContacts(cloud, grasp, spec, std::max(cloud.voxel_size_m, 0.002));
}

}  // namespace grasp
