#include "grasp/metrics/grasp_energy.h"

#include <algorithm>
#include <cmath>

namespace grasp {

double GraspEnergy(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec, double left_pad_m,
                   double right_pad_m, EnergyScratch* scratch) {
  const auto& points = cloud.cloud.points;
  if (points.empty() || !cloud.tree) return 0.0;
  const bool has_normals = cloud.cloud.has_normals();
  const Eigen::Vector3d b = grasp.closing(), y = grasp.axis(), a = grasp.approach();
  const double over_tol = std::max(cloud.voxel_size_m, 0.0015);
  double total = 0.0;
  int samples = 0;
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? left_pad_m : right_pad_m;
    const Eigen::Vector3d n_hand = side == 0 ? b : Eigen::Vector3d(-b);
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j) {
        // s = p + x b + (i/3) w_f y + (j/3) l_f a
        const Eigen::Vector3d s = grasp.position + x * b + (i / 3.0) * spec.finger_width_m * y +
                                  (j / 3.0) * spec.finger_length_m * a;
        cloud.tree->Knn(s.cast<float>(), 1, &scratch->idx, &scratch->d2);
        if (scratch->idx.empty()) continue;
        const std::uint32_t q_idx = scratch->idx.front();
        const Eigen::Vector3d v = points[q_idx].cast<double>() - s;
        Eigen::Vector3d d = v;
        if (has_normals) {
          const Eigen::Vector3d m = cloud.cloud.normals[q_idx].cast<double>();
          const Eigen::Vector3d along = v.dot(m) * m;
          if ((v - along).norm() <= over_tol) d = along;
        }
        const double dist_m = d.norm();
        double term = 1000.0 * dist_m;
        if (dist_m >= 1e-4) term += 50.0 * (1.0 - n_hand.dot(d) / dist_m);
        total += term;
        ++samples;
      }
  }
  return samples ? total / samples : 0.0;
}

}  // namespace grasp
