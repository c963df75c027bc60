// FindJawContacts: the closing model of quality_metrics.h.

#include <algorithm>
#include <cmath>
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

PadGrip PadGripOf(const JawContacts& contacts, const Grasp& grasp, const GripperSpec& spec) {
  PadGrip grip;
  if (!contacts.has_contact) return grip;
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
    *cos_out = points.empty() ? 0.0 : cos_sum / static_cast<double>(points.size());
    *depth_out = points.empty() ? 0.0 : std::clamp(half_length - z_min, 0.0, spec.finger_length_m);
  };
  double cos_l, cos_r, depth_l, depth_r;
  pad(contacts.left_points, contacts.left_normals, &cos_l, &depth_l);
  pad(contacts.right_points, contacts.right_normals, &cos_r, &depth_r);
  grip.contact_cos = std::min(cos_l, cos_r);
  grip.contact_depth_m = std::min(depth_l, depth_r);
  return grip;
}

}  // namespace grasp
